# aecal::ceres: the Ceres refinement, the default pipeline (`calibrate`: closed form -> RANSAC
# -> Ceres) and resampling uncertainty. Only src/refine.cpp includes Ceres headers, so a change
# elsewhere recompiles no Ceres code.
aecal_module(NAME ceres
  SOURCES src/refine.cpp src/dense_lm.cpp src/pipeline.cpp src/bootstrap.cpp src/solve_options.cpp
  PUBLIC_DEPS aecal::core Ceres::ceres)
