# libFuzzer target for the AE line parser (built with -DAECAL_BUILD_FUZZERS=ON and clang; see
# aecal_fuzzer in cmake/AecalModule.cmake). The parser source is compiled into the fuzzer rather
# than linked from aecal::serial_ae, so the code under test is coverage-instrumented.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "AECAL_BUILD_FUZZERS needs clang++ (-DCMAKE_CXX_COMPILER=clang++); "
                  "skipping ae_line_parser_fuzzer")
  return()
endif()
aecal_fuzzer(NAME ae_line_parser_fuzzer
  SOURCES fuzz_ae_line_parser.cpp ${PROJECT_SOURCE_DIR}/libaecal/serial_ae/src/line_parser.cpp
  LIBS aecal::core fmt::fmt aecal_warnings
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(TARGET ae_line_parser_fuzzer)
  target_include_directories(ae_line_parser_fuzzer PRIVATE
    $<TARGET_PROPERTY:aecal_serial_ae,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_features(ae_line_parser_fuzzer PRIVATE cxx_std_20)
endif()
