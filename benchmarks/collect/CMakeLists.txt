# Collection-efficiency benchmark (docs/benchmarks.md "## Collection"): a plain program, since it
# reports simulated time and search costs rather than wall time of a micro-operation.
if(TARGET aecal::collect AND TARGET aecal::sim)
  add_executable(bench_collect bench_collect.cpp)
  target_link_libraries(bench_collect PRIVATE aecal::collect aecal::sim fmt::fmt aecal_warnings)
endif()
