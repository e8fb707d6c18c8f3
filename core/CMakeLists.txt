add_library(bdem_core STATIC
  particle_store.cpp
  cell_list.cpp
  contact_store.cpp
  bond_store.cpp
  engine.cpp
  integrator.cpp
  pair_forces.cpp
  network_bound.cpp
  bonding.cpp)
add_library(bdem::core ALIAS bdem_core)
# The headers include each other as "core/<name>.hpp": from the core's layer folder in the build
# (bdem_export_layer, top-level CMakeLists.txt), and from <prefix>/include/bdem once installed, so
# a program includes "core/engine.hpp" either way.
target_include_directories(bdem_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/bdem>)
target_compile_features(bdem_core PUBLIC cxx_std_20)
# The contact laws (core/laws/), the pair kinematics, the half kick and the measures are inline in
# the headers: a program that includes them compiles them as bdem does, without fused
# multiply-adds or value-changing optimisation (docs/determinism.md, point 2).
target_compile_options(bdem_core INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fno-fast-math>)
set_target_properties(bdem_core PROPERTIES EXPORT_NAME core)

install(TARGETS bdem_core EXPORT bdemTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bdem/core
  FILES_MATCHING PATTERN "*.hpp")
