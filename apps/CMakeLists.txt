add_subdirectory(aecal)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/aecal-sim/CMakeLists.txt)
  add_subdirectory(aecal-sim)
endif()
