# aecal::ur unit tests: the pure parsers and formatters on byte buffers and strings, and the
# clients against minimal scripted peers on 127.0.0.1 (no simulator needed).
file(GLOB ur_unit_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ur_unit_tests)
  aecal_test(NAME ur_tests SOURCES ${ur_unit_tests} LIBS aecal::ur)
  target_compile_definitions(ur_tests PRIVATE ASIO_STANDALONE ASIO_NO_DEPRECATED)
endif()

# libFuzzer targets (only with -DAECAL_BUILD_FUZZERS=ON and clang): ctest label "fuzz".
if(AECAL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
