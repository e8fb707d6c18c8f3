add_library(bdem_io STATIC
  scene/scene.cpp
  scene/toml_reader.cpp
  scene/keys.cpp
  scene/model.cpp
  scene/types.cpp
  scene/particles.cpp
  scene/particles_csv.cpp
  scene/walls.cpp
  scene/run.cpp
  scene/stages.cpp
  scene/describe.cpp
  scene/compare.cpp
  output.cpp
  h5.cpp
  checkpoint.cpp
  snapshot.cpp)
target_link_libraries(bdem_io PUBLIC bdem_core bdem_parallel HDF5::HDF5 PRIVATE toml11::toml11 fmt::fmt)
