# aecal::ceres: refinement, RANSAC, the pipeline, resampling uncertainty. One executable.
file(GLOB ceres_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ceres_tests AND TARGET aecal::ceres)
  aecal_test(NAME ceres_tests SOURCES ${ceres_tests} LIBS aecal::ceres)
endif()
