# Unit tests of the core alone: one Catch2 executable that links bdem_core and nothing else of
# bdem (Eigen, header-only, gives a reference eigenvalue solver to test_network_dt.cpp), so that
# the core's independence of MPI, files and the protocol is a link-time fact. It builds in the
# core-only configuration (-DBDEM_CORE_ONLY=ON), without MPI, HDF5, METIS, TOML or CLI11. Its
# sources are these tests of tests/, beside the others; tests/check_layering.py holds them, and
# the headers of tests/ they include (support.hpp), to the core tests' rules.
find_package(Catch2 2 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(BdemCatchTests)

add_executable(bdem_core_tests
  ../test_main.cpp
  ../test_contact_law.cpp
  ../test_exact_sum.cpp
  ../test_cell_list.cpp
  ../test_particle_fields.cpp
  ../test_rebuild.cpp
  ../test_pair_simd.cpp
  ../test_network_dt.cpp
  ../test_types.cpp
  ../test_wall_friction.cpp
  ../test_rolling.cpp)
target_link_libraries(bdem_core_tests PRIVATE bdem_core Catch2::Catch2 Eigen3::Eigen)
# Eigen's AVX-512 reductions trip a false -Wmaybe-uninitialized inside GCC 12's own intrinsics
# header when compiled for a CPU that has them (BDEM_NATIVE).
set_source_files_properties(../test_network_dt.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
bdem_catch_tests(bdem_core_tests GROUPS physics law cells exact)
