# AE sensitivity under program control (docs/benchmarks.md "## AE sensitivity"): simulated
# collections at +-30 and +-45 deg with and without the control.
if(TARGET aecal::collect AND TARGET aecal::sim)
  add_executable(bench_sensitivity bench_sensitivity.cpp)
  target_include_directories(bench_sensitivity PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(bench_sensitivity PRIVATE aecal::collect aecal::sim fmt::fmt
    aecal_warnings)
endif()
