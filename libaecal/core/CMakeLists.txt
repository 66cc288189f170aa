# aecal::core: header-only, Eigen only.
aecal_module(NAME core HEADER_ONLY PUBLIC_DEPS Eigen3::Eigen)
