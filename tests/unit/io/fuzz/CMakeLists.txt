# libFuzzer targets for the aecal::io parsers (clang, -DAECAL_BUILD_FUZZERS=ON). The io sources
# are compiled into the fuzzers themselves so they get their coverage instrumentation (linking the
# uninstrumented aecal::io would leave libFuzzer blind).
get_target_property(io_dir aecal_io SOURCE_DIR)
get_target_property(io_sources aecal_io SOURCES)
list(TRANSFORM io_sources PREPEND ${io_dir}/)
# Inputs up to 1 MiB: a hostile file's damage may need size (JSON nested 200 000 deep is
# 400 kB; the committed seed crash_json_deep_nesting is one).
aecal_fuzzer(NAME fuzz_io_parsers SOURCES fuzz_io_parsers.cpp ${io_sources}
  LIBS aecal::core nlohmann_json::nlohmann_json fmt::fmt
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus MAX_LEN 1048576)
# The teach file (aecal teach -> aecal collect --teach).
aecal_fuzzer(NAME fuzz_teach_parser SOURCES fuzz_teach_parser.cpp ${io_sources}
  LIBS aecal::core nlohmann_json::nlohmann_json fmt::fmt
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus_teach MAX_LEN 1048576)
foreach(fuzzer fuzz_io_parsers fuzz_teach_parser)
  if(TARGET ${fuzzer})
    target_include_directories(${fuzzer} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
      ${io_dir}/include ${io_dir}/src)
  endif()
endforeach()
