# aecal::io tests: exact round trips, every parse error's location, SHA-256 test vectors.
file(GLOB io_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(io_tests)
  aecal_test(NAME io_tests SOURCES ${io_tests} LIBS aecal::io nlohmann_json::nlohmann_json)
  # Same GCC 12 false -Wrestrict as in libaecal/io (ParseError's message formatting, inlined).
  target_compile_options(io_tests PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
endif()
if(TARGET io_tests)
  target_compile_definitions(io_tests PRIVATE
    AECAL_EXAMPLE_DATA_DIR="${PROJECT_SOURCE_DIR}/examples/data")
endif()
if(TARGET io_tests)
  target_include_directories(io_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(io_tests PRIVATE
    AECAL_IO_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus"
    AECAL_IO_TEACH_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus_teach")
endif()
if(AECAL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
