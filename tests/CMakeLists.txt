find_package(Catch2 2 REQUIRED)
include(Catch)

# Serial tests: one Catch2 executable, each TEST_CASE registered with ctest.
add_executable(bdem_tests
  test_main.cpp
  test_contact_law.cpp
  test_exact_sum.cpp
  test_cell_list.cpp)
target_link_libraries(bdem_tests PRIVATE bdem_drivers Catch2::Catch2 fmt::fmt)
target_compile_definitions(bdem_tests PRIVATE
  BDEM_EXE="$<TARGET_FILE:bdem>"
  BDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BDEM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(bdem_tests bdem)
catch_discover_tests(bdem_tests)

# Source formatting is part of the test suite.
find_program(CLANG_FORMAT NAMES clang-format clang-format-14)
if(CLANG_FORMAT)
  add_test(NAME clang_format COMMAND ${PROJECT_SOURCE_DIR}/tools/check-format ${CLANG_FORMAT})
endif()
