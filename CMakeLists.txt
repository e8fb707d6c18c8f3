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

find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "bdem needs parallel HDF5 (Debian: libhdf5-openmpi-dev); found a serial HDF5 at ${HDF5_INCLUDE_DIRS}")
endif()
find_package(METIS REQUIRED)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/bdem/version.hpp @ONLY)

add_subdirectory(core)
add_subdirectory(parallel)
add_subdirectory(io)
add_subdirectory(drivers)

if(BDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BDEM_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
