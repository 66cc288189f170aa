# bench_input_checksum: what the input checksum (result input_sha256) costs when a data set of
# 10^6 observations is read, hashed after parsing versus on a second thread while parsing.
# Numbers and the command: docs/benchmarks.md ("Input checksum").
if(TARGET aecal::io)
  add_executable(bench_input_checksum bench_input_checksum.cpp)
  target_include_directories(bench_input_checksum PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(bench_input_checksum PRIVATE aecal::io fmt::fmt aecal_warnings)
endif()
