find_package(Catch2 2 REQUIRED)
include(BdemCatchTests)

# The core's unit tests: their own executable, linking bdem_core alone (tests/core/CMakeLists.txt).
add_subdirectory(core)

# Serial tests of the other layers and of the bdem command: one Catch2 executable, each TEST_CASE
# registered with ctest.
add_executable(bdem_tests
  test_main.cpp
  test_scene.cpp
  support.cpp
  test_physics.cpp
  test_physics_energy.cpp
  test_physics_dt.cpp
  test_stages.cpp
  test_stability.cpp
  test_stability_limits.cpp
  test_servo.cpp
  test_quasistatic.cpp
  test_outputs.cpp)
target_link_libraries(bdem_tests PRIVATE bdem_drivers Catch2::Catch2 fmt::fmt nlohmann_json::nlohmann_json)
# "tests/support.hpp", from the source root (the layers export their own folders alone).
target_include_directories(bdem_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bdem_tests PRIVATE
  BDEM_EXE="$<TARGET_FILE:bdem>"
  BDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BDEM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(bdem_tests bdem)
bdem_catch_tests(bdem_tests GROUPS stability physics stages scene)

# Every shipped scene must pass `bdem check` (scenes/*.toml and any subfolder).
file(GLOB_RECURSE BDEM_SHIPPED_SCENES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/*.toml)
foreach(scene ${BDEM_SHIPPED_SCENES})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/scenes ${scene})
  string(REGEX REPLACE "\\.toml$" "" name ${rel})
  string(REPLACE "/" "_" name ${name})
  add_test(NAME check_${name} COMMAND bdem check ${scene})
  # Open MPI's singleton start-up is slow by default and one rank needs none of it; isolated
  # singletons share a session folder name, so each test gets its own base folder.
  set_tests_properties(check_${name} PROPERTIES ENVIRONMENT
    "OMPI_MCA_ess_singleton_isolated=1;OMPI_MCA_btl=self;OMPI_MCA_pml=ob1;OMPI_MCA_mtl=^all;OMPI_MCA_osc=^all;OMPI_MCA_orte_tmpdir_base=${CMAKE_CURRENT_BINARY_DIR}/tmp/check_${name}")
endforeach()

# Source formatting is part of the test suite.
find_program(CLANG_FORMAT NAMES clang-format clang-format-14)
if(CLANG_FORMAT)
  add_test(NAME clang_format COMMAND ${PROJECT_SOURCE_DIR}/tools/check-format ${CLANG_FORMAT})
endif()

# MPI tests: one executable, run at 1, 2, 3 and 4 ranks (oversubscribed on small machines);
# its main reduces the result over ranks, so a failure on any rank fails the test.
add_executable(bdem_mpi_tests mpi/mpi_main.cpp mpi/test_mpi_domain.cpp mpi/test_mpi_io.cpp)
target_link_libraries(bdem_mpi_tests PRIVATE bdem_drivers Catch2::Catch2)
target_compile_definitions(bdem_mpi_tests PRIVATE BDEM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
set(BDEM_MPI_ENV
  "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMPI_MCA_pml=ob1;OMPI_MCA_btl=self,vader;OMPI_MCA_mpi_yield_when_idle=1")
foreach(np 1 2 3 4)
  add_test(NAME mpi_domain_np${np} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np}
    $<TARGET_FILE:bdem_mpi_tests>)
  set_tests_properties(mpi_domain_np${np} PROPERTIES ENVIRONMENT "${BDEM_MPI_ENV}" TIMEOUT 300 PROCESSORS ${np})
endforeach()

# Rank-count independence through the command line: every output byte-identical to one rank,
# with re-partitioning on (default), off, and forced at every rebuild.
foreach(scene bonded_chain bonded2000 ucm_biaxial corners expansion_biaxial two_types rough_walls rolling_disks
    rolling_heap rolling_resistance)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/tmp/ranks_${scene})
  set(cmd ${CMAKE_CURRENT_SOURCE_DIR}/compare_ranks.sh $<TARGET_FILE:bdem> ${MPIEXEC_EXECUTABLE}
      ${CMAKE_CURRENT_SOURCE_DIR}/scenes/${scene}.toml ${work})
  add_test(NAME ranks_${scene}_ref COMMAND ${cmd} 1 ref)
  set_tests_properties(ranks_${scene}_ref PROPERTIES FIXTURES_SETUP ranks_${scene} ENVIRONMENT "${BDEM_MPI_ENV}")
  foreach(np 2 3 4)
    add_test(NAME ranks_${scene}_np${np} COMMAND ${cmd} ${np} np${np})
  endforeach()
  add_test(NAME ranks_${scene}_np4_no_repartition COMMAND ${cmd} 4 np4_fixed --set parallel.repartition=false)
  add_test(NAME ranks_${scene}_np3_repartition_always COMMAND ${cmd} 3 np3_always --set parallel.imbalance=1.0)
  set_tests_properties(ranks_${scene}_np2 ranks_${scene}_np3 ranks_${scene}_np4 ranks_${scene}_np4_no_repartition
    ranks_${scene}_np3_repartition_always PROPERTIES FIXTURES_REQUIRED ranks_${scene}
    ENVIRONMENT "${BDEM_MPI_ENV}" TIMEOUT 600 PROCESSORS 2)
endforeach()

# tools/figures.py on the miniature study programme (tools/dev installs numpy and matplotlib).
add_test(NAME figures COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_figures.sh $<TARGET_FILE:bdem> ${CMAKE_CURRENT_BINARY_DIR}/tmp/figures)
set_tests_properties(figures PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# Checkpoints and exact restart (tests/test_restart.sh): rank counts, signals, refusals, snapshots.
foreach(mode ranks signals refusals snapshots batch start)
  add_test(NAME restart_${mode} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_restart.sh $<TARGET_FILE:bdem>
    ${MPIEXEC_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/tmp/restart_${mode} ${mode})
  set_tests_properties(restart_${mode} PROPERTIES ENVIRONMENT "${BDEM_MPI_ENV}" TIMEOUT 600 PROCESSORS 2)
endforeach()

# tools/run_study.sh on a miniature programme: the scenes of a preparation share one run of it
# ([start]) and give the outputs they give from their beginnings; resumed as begun.
add_test(NAME run_study COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_run_study.sh $<TARGET_FILE:bdem>
  ${MPIEXEC_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/tmp/run_study)
set_tests_properties(run_study PROPERTIES ENVIRONMENT "${BDEM_MPI_ENV}" TIMEOUT 300 PROCESSORS 2)

# The Python side of snapshots (tools/check_snapshots.py, tools/figures.py) on synthetic files.
add_test(NAME snapshots_py COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_snapshots_py.sh ${CMAKE_CURRENT_BINARY_DIR}/tmp/snapshots_py)
set_tests_properties(snapshots_py PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# Snapshots in ParaView: its own XDMF readers (pvpython under xvfb-run) and tools/paraview_view.py.
add_test(NAME paraview COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_paraview.sh $<TARGET_FILE:bdem> ${CMAKE_CURRENT_BINARY_DIR}/tmp/paraview)
set_tests_properties(paraview PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# The bdem commands of README.md and docs/*.md run as written (checks, and the specimens of their
# --set overrides generated).
add_test(NAME doc_commands COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_doc_commands.py
  $<TARGET_FILE:bdem> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tmp/doc_commands)
set_tests_properties(doc_commands PROPERTIES TIMEOUT 300)

# history.csv's kinetic energies about the affine field against the snapshots of the same steps.
add_test(NAME quasistatic_energies COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_quasistatic.py
  $<TARGET_FILE:bdem> ${CMAKE_CURRENT_BINARY_DIR}/tmp/quasistatic)
set_tests_properties(quasistatic_energies PROPERTIES TIMEOUT 300)

# tools/analysis.py (the measures of tools/figures.py) on synthetic data with known answers.
add_test(NAME analysis_py COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_analysis.py)
set_tests_properties(analysis_py PROPERTIES TIMEOUT 60)

# tools/bands.py (band void ratios inside and along the walls) on a square lattice.
add_test(NAME bands_py COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_bands.py)
set_tests_properties(bands_py PROPERTIES TIMEOUT 60)

# tools/local_fields.py (local strain, void ratio, rotation and breakage fields, the shear band) on
# synthetic fields with known answers, and its command line on tests/make_fake_snapshots.py's files.
add_test(NAME local_fields_py COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_local_fields.py
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/local_fields)
set_tests_properties(local_fields_py PROPERTIES TIMEOUT 120)

# The progress line: on a terminal, not in files, not under mpirun unless --progress.
add_test(NAME progress_line COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_progress.sh $<TARGET_FILE:bdem>
  ${MPIEXEC_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/tmp/progress)
set_tests_properties(progress_line PROPERTIES ENVIRONMENT "${BDEM_MPI_ENV}" TIMEOUT 300)

# The documentation stands alone: every docs/<name>.md named anywhere, and every relative link of
# README.md and docs/*.md, resolves to a file of the repository; nothing names another tree's docs.
add_test(NAME doc_references COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_references.py
  ${PROJECT_SOURCE_DIR})
set_tests_properties(doc_references PROPERTIES TIMEOUT 60)

# The core alone: configured with -DBDEM_CORE_ONLY=ON where MPI, HDF5, METIS, toml11, CLI11, fmt
# and nlohmann_json cannot be found, built, and its tests run there (tests/test_core_only.sh).
add_test(NAME core_only_build COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_core_only.sh ${CMAKE_COMMAND}
  ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tmp/core_only ${CMAKE_CXX_COMPILER} ${CMAKE_BUILD_TYPE} ${BDEM_NATIVE})
set_tests_properties(core_only_build PROPERTIES TIMEOUT 900 PROCESSORS 2)

# The layers (tests/check_layering.py): no include and no link against the arrows core <- parallel
# <- io <- drivers, benchmarks and the core's tests on core alone, no third-party header where its
# layer does not use the library, no library exported that no header of the layer includes; and
# the check itself reports a made-up violation of each rule.
add_test(NAME layering COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py ${PROJECT_SOURCE_DIR}
  ${PROJECT_BINARY_DIR}/link_graph.tsv)
add_test(NAME layering_self_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py --self-test)
set_tests_properties(layering layering_self_test PROPERTIES TIMEOUT 60)

# The benchmark scripts' shared preamble (benchmarks/lib.sh): --help and bad arguments, no benchmark run.
add_test(NAME benchmark_scripts COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_benchmark_scripts.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(benchmark_scripts PROPERTIES TIMEOUT 60)

# CITATION.cff gives the version of project() in the top-level CMakeLists.txt.
add_test(NAME citation_version COMMAND grep -qx "version: ${PROJECT_VERSION}" ${PROJECT_SOURCE_DIR}/CITATION.cff)

# `cmake --install` into a fresh prefix: bin/bdem checks the installed scenes, the installed tools
# run from there, and tests/consumer builds against the CMake package (bdem::core) and passes.
add_test(NAME install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/install ${CMAKE_CXX_COMPILER})
set_tests_properties(install PROPERTIES TIMEOUT 180 ENVIRONMENT
  "OMPI_MCA_ess_singleton_isolated=1;OMPI_MCA_btl=self;OMPI_MCA_pml=ob1;OMPI_MCA_mtl=^all;OMPI_MCA_osc=^all;OMPI_MCA_orte_tmpdir_base=${CMAKE_CURRENT_BINARY_DIR}/tmp/install_mpi")

# `tools/dev run` refuses to replace an earlier run in out/<scene> unless asked to.
add_test(NAME dev_run_keeps_earlier_run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_dev_run.sh
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/dev_run)
set_tests_properties(dev_run_keeps_earlier_run PROPERTIES TIMEOUT 60)
