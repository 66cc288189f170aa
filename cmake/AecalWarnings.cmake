# Warnings live on a private INTERFACE target linked into our own compiled targets and tests
# (BUILD_INTERFACE only), never in CMAKE_CXX_FLAGS and never exported to users.
add_library(aecal_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(aecal_warnings INTERFACE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wnon-virtual-dtor)
  if(AECAL_WERROR)
    target_compile_options(aecal_warnings INTERFACE -Werror)
  endif()
endif()
