# Examples build against the *installed* package, as a user's project would:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.22)
project(aecal_examples LANGUAGES CXX)
find_package(aecal CONFIG REQUIRED)

add_custom_target(run_examples)
# aecal_example(<name> <source> <libs...>): build it and run it as part of run_examples.
function(aecal_example name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  add_custom_target(run_${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    DEPENDS ${name} COMMENT "running example ${name}")
  add_dependencies(run_examples run_${name})
endfunction()

aecal_example(probe_corners probe_corners.cpp aecal::core)
