# Run as: cmake -DSOURCE_DIR=... -DWORK_DIR=... -DCLANGXX=... -DSECONDS=10 -P RunFuzzers.cmake
# Builds the libFuzzer targets in a separate clang build tree (they need -fsanitize=fuzzer, which
# g++ does not have) and runs each for SECONDS through ctest's "fuzz" label.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}")
  endif()
endfunction()
run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR} -DCMAKE_BUILD_TYPE=RelWithDebInfo
    -DCMAKE_CXX_COMPILER=${CLANGXX} -DAECAL_BUILD_FUZZERS=ON -DAECAL_FUZZ_SECONDS=${SECONDS}
    -DAECAL_BUILD_APPS=OFF -DAECAL_BUILD_BENCHMARKS=OFF -DAECAL_BUILD_TOOLS=OFF
    "-DAECAL_MODULES=core;io;serial_ae;ur")
run(${CMAKE_COMMAND} --build ${WORK_DIR} --target aecal_fuzzers -j2)
run(${CMAKE_COMMAND} -E chdir ${WORK_DIR} ${CMAKE_CTEST_COMMAND} -L fuzz --output-on-failure)
