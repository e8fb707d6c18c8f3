# bdem_catch_tests(TARGET GROUPS TAG...): registers each TEST_CASE of the Catch2 executable TARGET
# with ctest once, its ctest name followed by the first of its tags among the groups in this order
# ("... [stability]", "... [physics]"), so that `ctest -R stability` selects a group; GROUPS names
# those of the groups that TARGET's tests have (a group without a test would be a discovery with
# no test). A test in none of the groups named is registered by its name alone.
include(Catch)
set(BDEM_TEST_GROUPS stability physics stages scene law cells exact)
function(bdem_catch_tests target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "GROUPS")
  set(before "")
  foreach(tag ${BDEM_TEST_GROUPS})
    if(tag IN_LIST arg_GROUPS)
      catch_discover_tests(${target} TEST_SPEC "[${tag}]${before}" TEST_SUFFIX " [${tag}]")
      string(APPEND before "~[${tag}]")
    endif()
  endforeach()
  foreach(tag ${arg_GROUPS})
    if(NOT tag IN_LIST BDEM_TEST_GROUPS)
      message(FATAL_ERROR "bdem_catch_tests(${target}): ${tag} is not one of ${BDEM_TEST_GROUPS}")
    endif()
  endforeach()
  catch_discover_tests(${target} TEST_SPEC "${before}")
endfunction()
