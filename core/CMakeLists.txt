add_library(bdem_core STATIC
  particle_store.cpp
  cell_list.cpp
  contact_store.cpp
  bond_store.cpp
  engine.cpp)
target_include_directories(bdem_core PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(bdem_core PUBLIC Eigen3::Eigen)
