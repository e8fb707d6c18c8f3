add_library(bdem_drivers STATIC simulation.cpp boundary.cpp progress.cpp specimen.cpp restart.cpp memory.cpp servo.cpp stepper.cpp run_state.cpp
  stages/protocol.cpp stages/equilibrate.cpp stages/consolidate.cpp stages/bond.cpp stages/isotropic.cpp
  stages/biaxial.cpp stages/run.cpp)
target_link_libraries(bdem_drivers PUBLIC bdem_core bdem_io bdem_parallel PRIVATE fmt::fmt nlohmann_json::nlohmann_json)

add_executable(bdem main.cpp)
target_link_libraries(bdem PRIVATE bdem_drivers CLI11::CLI11 fmt::fmt)
install(TARGETS bdem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
