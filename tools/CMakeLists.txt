# Developer tools, not installed. make_example_data regenerates examples/data/ (see its
# README.md for the command).
if(TARGET aecal::io)
  add_executable(make_example_data make_example_data.cpp)
  target_link_libraries(make_example_data PRIVATE aecal::io aecal_warnings)
endif()
