# aecal::ceres: refinement, RANSAC, the pipeline, resampling uncertainty. One executable.
file(GLOB ceres_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ceres_tests AND TARGET aecal::ceres)
  aecal_test(NAME ceres_tests SOURCES ${ceres_tests} LIBS aecal::ceres)
endif()
if(TARGET ceres_tests)
  # test_refine_engines.cpp checks the dense engine's private normal equations (dense_lm.hpp).
  target_include_directories(ceres_tests PRIVATE ${PROJECT_SOURCE_DIR}/libaecal/ceres/src)
endif()
