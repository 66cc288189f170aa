# Benchmarks are programs, not tests: they measure, and their numbers go to docs/benchmarks.md.
file(GLOB aecal_bench_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${aecal_bench_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
