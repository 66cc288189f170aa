# aecal::collect: the automatic collection engine (mid-plane search strategies, planner, safety,
# journal/resume, online re-estimation). Knows devices only through core/devices.hpp.
aecal_module(NAME collect
  SOURCES src/search.cpp src/journal.cpp src/safety.cpp src/planner.cpp src/engine.cpp
    src/engine_devices.cpp src/engine_approach.cpp src/engine_axis.cpp src/engine_gap.cpp
    src/engine_progress.cpp src/estimates.cpp src/options.cpp src/manual.cpp src/session.cpp
    src/adaptive.cpp src/check.cpp src/sensitivity.cpp src/engine_sensitivity.cpp
    src/tracker.cpp src/tour.cpp
  PUBLIC_DEPS aecal::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS aecal::io fmt::fmt)  # the journal's encodings are io's codecs (aecal/io/codecs.hpp)
# The online estimate uses the refinement (covariance, predicted corner sigma) when aecal::solve
# is part of the build (AECAL_HAVE_SOLVE); otherwise the closed form alone.
if(TARGET aecal::solve)
  target_link_libraries(aecal_collect PRIVATE aecal::solve)
endif()
# GCC 12 reports a false -Wrestrict inside std::string concatenation inlined from
# aecal::ParseError (GCC bug 105329); the code is correct, so silence it for this file only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  set_source_files_properties(src/journal.cpp PROPERTIES COMPILE_OPTIONS "-Wno-restrict")
endif()
