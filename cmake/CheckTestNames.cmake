# Run as: cmake -DTEST_EXECUTABLE=<catch2 binary> -P CheckTestNames.cmake (a POST_BUILD step of
# every aecal_test, cmake/AecalModule.cmake). Fails the build when a TEST_CASE name would not
# survive catch_discover_tests + ctest as one entry that runs that one test case:
#   ;        ctest splits the name into two entries; neither matches, both "pass" running nothing
#   \ $ "    mangled by the CMake/ctest argument quoting or by Catch2's test-spec parser
#   [ ]      Catch2 reads them as a tag in the test spec
#   *        a wildcard in the test spec: the entry may run more than one test case
#   ~ # at the start, or a leading/trailing space: exclusion, quoting, trimming in the spec
# docs/testing.md "Test discovery" says what to write instead (",", "and", "-").
if(NOT EXISTS "${TEST_EXECUTABLE}")
  message(FATAL_ERROR "CheckTestNames: '${TEST_EXECUTABLE}' does not exist")
endif()
execute_process(COMMAND "${TEST_EXECUTABLE}" --list-test-names-only
  OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(rc LESS 0 OR NOT rc MATCHES "^[0-9]+$")
  message(FATAL_ERROR "CheckTestNames: '${TEST_EXECUTABLE}' --list-test-names-only failed: ${rc}")
endif()
# A CMake list is ';'-separated: protect the character we look for before splitting into lines.
string(REPLACE ";" "<SEMICOLON>" out "${out}")
string(REPLACE "\\" "<BACKSLASH>" out "${out}")
string(REGEX REPLACE "\r?\n$" "" out "${out}")
string(REPLACE "\n" ";" lines "${out}")
set(bad "")
foreach(name IN LISTS lines)
  if(name STREQUAL "")
    continue()
  endif()
  if(name MATCHES "<SEMICOLON>|<BACKSLASH>|[$\"*]|\\[|\\]|^[~# -]| $")
    string(REPLACE "<SEMICOLON>" ";" shown "${name}")
    string(REPLACE "<BACKSLASH>" "\\" shown "${shown}")
    string(APPEND bad "\n  \"${shown}\"")
  endif()
endforeach()
if(bad)
  get_filename_component(exe "${TEST_EXECUTABLE}" NAME)
  message(FATAL_ERROR
    "${exe}: TEST_CASE names that ctest would split or Catch2 would misread (a ';' makes two "
    "ctest entries that run nothing and pass):${bad}\n"
    "Rename them without ; \\ $ \" [ ] * (tags go in the second argument), e.g. write ', ' or "
    "' and ' for ';', and not beginning with '-' (Catch2 reads that as an option and the "
    "ctest entry runs nothing) (docs/testing.md).")
endif()
