# aecal::core: Eigen only. Most of it is header-only (SE(3), localisation, the data model,
# devices); the solvers' bodies that instantiate Eigen's decompositions (closed form,
# observability, gradient descent, RANSAC, metrics, the gate) are compiled here once instead of
# in every file that includes their headers (docs/benchmarks.md "Build time").
aecal_module(NAME core
  SOURCES src/closed_form.cpp src/directivity.cpp src/evaluation.cpp src/gate.cpp src/gradient_descent.cpp
          src/metrics.cpp src/observability.cpp src/pose_source.cpp src/ransac.cpp
  PUBLIC_DEPS Eigen3::Eigen)
