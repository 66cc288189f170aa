# Collection-efficiency benchmark (docs/benchmarks.md "## Collection"): a plain program, since it
# reports simulated time and search costs rather than wall time of a micro-operation.
if(TARGET aecal::collect AND TARGET aecal::sim)
  add_executable(bench_collect bench_collect.cpp)
  target_include_directories(bench_collect PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(bench_collect PRIVATE aecal::collect aecal::sim aecal::solve fmt::fmt
    aecal_warnings)
endif()
# The same collection through the UR adapter and the serial AE adapter on the simulator's
# servers (docs/benchmarks.md "Through the UR adapter"): stop and go against the sweep.
if(TARGET aecal::collect AND TARGET aecal::sim_servers AND TARGET aecal::serial_ae
   AND TARGET aecal::ur)
  add_executable(bench_collect_ur bench_collect_ur.cpp)
  target_link_libraries(bench_collect_ur PRIVATE aecal::collect aecal::sim_servers aecal::ur
    aecal::serial_ae fmt::fmt aecal_warnings)
endif()
