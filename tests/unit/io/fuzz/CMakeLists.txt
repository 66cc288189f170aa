# libFuzzer target for the aecal::io parsers (clang, -DAECAL_BUILD_FUZZERS=ON). The io sources
# are compiled into the fuzzer itself so they get its coverage instrumentation (linking the
# uninstrumented aecal::io would leave libFuzzer blind).
get_target_property(io_dir aecal_io SOURCE_DIR)
get_target_property(io_sources aecal_io SOURCES)
list(TRANSFORM io_sources PREPEND ${io_dir}/)
aecal_fuzzer(NAME fuzz_io_parsers SOURCES fuzz_io_parsers.cpp ${io_sources}
  LIBS aecal::core nlohmann_json::nlohmann_json fmt::fmt
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(TARGET fuzz_io_parsers)
  target_include_directories(fuzz_io_parsers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
    ${io_dir}/include ${io_dir}/src)
endif()
