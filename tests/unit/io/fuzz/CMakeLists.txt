# libFuzzer target for the aecal::io parsers (clang, -DAECAL_BUILD_FUZZERS=ON).
aecal_fuzzer(NAME fuzz_io_parsers SOURCES fuzz_io_parsers.cpp LIBS aecal::io
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(TARGET fuzz_io_parsers)
  target_include_directories(fuzz_io_parsers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()
