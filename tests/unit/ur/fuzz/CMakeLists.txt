# libFuzzer targets for the UR adapter's parsers (built with -DAECAL_BUILD_FUZZERS=ON and clang;
# see aecal_fuzzer in cmake/AecalModule.cmake). The parser sources are compiled into each fuzzer
# rather than linked from aecal::ur, so the code under test is coverage-instrumented.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "AECAL_BUILD_FUZZERS needs clang++ (-DCMAKE_CXX_COMPILER=clang++); "
                  "skipping the aecal::ur fuzzers")
  return()
endif()
set(ur_src ${PROJECT_SOURCE_DIR}/libaecal/ur/src)
aecal_fuzzer(NAME fuzz_rtde_package
  SOURCES fuzz_rtde_package.cpp ${ur_src}/rtde_protocol.cpp
  LIBS aecal::core aecal_warnings
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/rtde_package)
aecal_fuzzer(NAME fuzz_dashboard_reply
  SOURCES fuzz_dashboard_reply.cpp ${ur_src}/dashboard.cpp ${ur_src}/tcp.cpp
  LIBS aecal::core Threads::Threads aecal_warnings
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/dashboard_reply)
foreach(t fuzz_rtde_package fuzz_dashboard_reply)
  if(TARGET ${t})
    target_include_directories(${t} PRIVATE
      $<TARGET_PROPERTY:aecal_ur,INTERFACE_INCLUDE_DIRECTORIES>)
    target_compile_features(${t} PRIVATE cxx_std_20)
    target_compile_definitions(${t} PRIVATE ASIO_STANDALONE ASIO_NO_DEPRECATED)
  endif()
endforeach()
