cmake_minimum_required(VERSION 3.25)
project(bdem VERSION 0.1.0 DESCRIPTION "Distinct element code for bonded, cemented sands" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BDEM_BUILD_TESTS "Build the test suite" ON)
option(BDEM_BUILD_BENCHMARKS "Build the benchmarks" ON)

# Results must be bitwise reproducible across rank counts and builds of the same compiler:
# no value-changing optimisation, no fused multiply-add contraction (docs/determinism.md).
# -fno-math-errno changes no value: std::sqrt of a negative number is NaN either way, only errno
# is no longer set (bdem never reads it), which lets sqrt compile to one instruction without a
# test and a library call around it.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off -fno-fast-math -fno-math-errno)

# Compiled for the build machine's CPU by default: where it has AVX-512 the pair loop evaluates
# eight rows at a time and the kicks take eight disks at a time (core/engine.hpp,
# BDEM_PAIR_SIMD). Every operation stays a correctly rounded IEEE one in the scalar code's order
# and nothing is contracted, so the results are the same bits with the option on or off
# (tests/test_pair_simd.cpp; whole runs compared in benchmarks/RESULTS.md). Turn it off to build
# a binary for other CPUs than the build machine's.
option(BDEM_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
if(BDEM_NATIVE)
  add_compile_options(-march=native)
endif()

# -DBDEM_CORE_ONLY=ON builds the core library and its unit tests (tests/core) and nothing else: it
# looks for none of MPI, HDF5, METIS, toml11, CLI11, fmt and nlohmann_json, so that the core's
# independence of them is proved by a build where they are absent (README.md, "Build by hand").
option(BDEM_CORE_ONLY "Build only the core library and its unit tests (no MPI, HDF5, METIS, TOML, CLI11)" OFF)

if(NOT BDEM_CORE_ONLY)
  find_package(MPI REQUIRED COMPONENTS C CXX)
  set(HDF5_PREFER_PARALLEL TRUE)
  find_package(HDF5 REQUIRED COMPONENTS C)
  if(NOT HDF5_IS_PARALLEL)
    message(FATAL_ERROR "bdem needs parallel HDF5 (Debian: libhdf5-openmpi-dev); found a serial HDF5 at ${HDF5_INCLUDE_DIRS}")
  endif()
  find_package(METIS REQUIRED)
  find_package(toml11 REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(fmt REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
endif()

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/bdem/version.hpp @ONLY)
include(GNUInstallDirs)

# The layers, each a library that knows the ones before it: core <- parallel <- io <- drivers.
# Each exports its own folder of headers alone (cmake/BdemLayers.cmake), so that an include of a
# higher layer does not compile; tests/check_layering.py checks the includes and the links.
include(BdemLayers)
set(BDEM_LAYERS core)
if(NOT BDEM_CORE_ONLY)
  list(APPEND BDEM_LAYERS parallel io drivers)
endif()
foreach(layer ${BDEM_LAYERS})
  add_subdirectory(${layer})
  bdem_export_layer(bdem_${layer} ${layer})
endforeach()

# Installation (README.md, "Install"): the bdem command in bin/; the core library, its headers
# (include/bdem/core/*.hpp, included as "core/<name>.hpp") and the CMake package bdem with the
# target bdem::core in lib/; the scenes and the user tools in share/bdem/, beside each other as in
# the source tree; the documentation in share/doc/bdem/. The core-only build installs the core
# library and its package alone.
include(CMakePackageConfigHelpers)
set(BDEM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/bdem)
install(EXPORT bdemTargets NAMESPACE bdem:: DESTINATION ${BDEM_CMAKE_DIR})
configure_package_config_file(cmake/bdemConfig.cmake.in ${PROJECT_BINARY_DIR}/bdemConfig.cmake
  INSTALL_DESTINATION ${BDEM_CMAKE_DIR})
# Before 1.0 a minor version may change the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/bdemConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/bdemConfig.cmake ${PROJECT_BINARY_DIR}/bdemConfigVersion.cmake
  DESTINATION ${BDEM_CMAKE_DIR})
if(BDEM_CORE_ONLY)
  if(BDEM_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests/core)
  endif()
  return()
endif()
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bdem/scenes)
install(PROGRAMS tools/figures.py tools/bands.py tools/local_fields.py tools/check_snapshots.py tools/compare_h5.py tools/make_lattice.py
  tools/make_study_scenes.py tools/run_study.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/bdem/tools)
# The modules figures.py, local_fields.py and check_snapshots.py import from beside them.
install(FILES tools/bdem_data.py tools/analysis.py DESTINATION ${CMAKE_INSTALL_DATADIR}/bdem/tools)
install(DIRECTORY tools/plots DESTINATION ${CMAKE_INSTALL_DATADIR}/bdem/tools FILES_MATCHING PATTERN "*.py"
  PATTERN "__pycache__" EXCLUDE)
install(FILES README.md LICENSE CITATION.cff DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)

if(BDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BDEM_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

include(BdemLinkGraph)
bdem_write_link_graph(${PROJECT_BINARY_DIR}/link_graph.tsv)
