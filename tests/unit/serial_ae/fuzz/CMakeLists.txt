# libFuzzer target for the AE line parser. Needs clang (-fsanitize=fuzzer); the parser source is
# compiled into the fuzzer so it is coverage-instrumented (the library itself is not).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "AECAL_BUILD_FUZZERS needs clang++ (-DCMAKE_CXX_COMPILER=clang++); "
                  "skipping fuzz_ae_line_parser")
  return()
endif()
set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
add_executable(fuzz_ae_line_parser
  fuzz_ae_line_parser.cpp ${PROJECT_SOURCE_DIR}/libaecal/serial_ae/src/line_parser.cpp)
target_include_directories(fuzz_ae_line_parser PRIVATE
  $<TARGET_PROPERTY:aecal::serial_ae,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_features(fuzz_ae_line_parser PRIVATE cxx_std_20)
target_compile_options(fuzz_ae_line_parser PRIVATE ${sanitizers} -g)
target_link_options(fuzz_ae_line_parser PRIVATE ${sanitizers})
target_link_libraries(fuzz_ae_line_parser PRIVATE aecal::core fmt::fmt aecal_warnings)

# A short run on the committed seeds; new inputs go to a scratch dir in the build tree (the
# first corpus dir is the one libFuzzer writes to), never into the source tree.
set(work_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus_work)
file(MAKE_DIRECTORY ${work_corpus})
add_test(NAME serial_ae.fuzz_line_parser
  COMMAND fuzz_ae_line_parser -max_total_time=10 -timeout=5 -rss_limit_mb=1024
    -max_len=512 -print_final_stats=1 ${work_corpus} ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(serial_ae.fuzz_line_parser PROPERTIES LABELS fuzz TIMEOUT 120)
