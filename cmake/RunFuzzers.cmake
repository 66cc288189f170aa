# Run as: cmake -DSOURCE_DIR=... -DWORK_DIR=... -DCLANGXX=... -DSECONDS=10 -P RunFuzzers.cmake
# Builds the libFuzzer targets in a separate clang build tree (they need -fsanitize=fuzzer, which
# g++ does not have) and runs each for SECONDS through ctest's "fuzz" label.
function(check rc what)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "fuzz: ${what} failed (${rc})")
  endif()
endfunction()
# The module list is passed with '|' and turned into ';' inside the fuzz tree: a ';' here would
# split the argument when the command line is built.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=${CLANGXX} -DAECAL_BUILD_FUZZERS=ON
    -DAECAL_FUZZ_SECONDS=${SECONDS} -DAECAL_BUILD_APPS=OFF -DAECAL_BUILD_BENCHMARKS=OFF
    -DAECAL_BUILD_TOOLS=OFF "-DAECAL_MODULES=core|io|collect|serial_ae|ur"
  RESULT_VARIABLE rc)
check("${rc}" "configure")
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR} --target aecal_fuzzers -j2
  RESULT_VARIABLE rc)
check("${rc}" "build")
# --no-tests=error: a tree that configured no fuzzer must fail, not pass with zero tests.
execute_process(COMMAND ${CMAKE_CTEST_COMMAND} --test-dir ${WORK_DIR} -L fuzz --output-on-failure
    --no-tests=error
  RESULT_VARIABLE rc)
check("${rc}" "fuzz run")
