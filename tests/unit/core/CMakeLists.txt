# Two executables so the math and the solver tests build independently:
# math/ (SE(3), UR poses, localisation, motion) and solvers/ (closed form, GD, metrics).
# The math tests include ceres/jet.h (header only) to check the templates work with Jets.
file(GLOB core_math_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/math/*.cpp)
if(core_math_tests)
  aecal_test(NAME core_math_tests SOURCES ${core_math_tests} LIBS aecal::core Ceres::ceres)
endif()
file(GLOB core_solver_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/solvers/*.cpp)
if(core_solver_tests)
  aecal_test(NAME core_solver_tests SOURCES ${core_solver_tests} LIBS aecal::core)
endif()
