# bench_solvers: closed form, GD, Ceres and the auto pipeline on 14 .. 100 000 observations, and
# the bootstrap. Numbers and the command that made them: docs/benchmarks.md ("Solvers").
if(TARGET aecal::ceres)
  add_executable(bench_solvers bench_solvers.cpp)
  target_include_directories(bench_solvers PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(bench_solvers PRIVATE aecal::ceres benchmark::benchmark aecal_warnings)
endif()
