# aecal::ur: adapter for a Universal Robots controller (RTDE 30004, URScript on the secondary
# interface 30002, dashboard 29999). Standalone Asio (header-only) and Threads only.
file(GLOB aecal_ur_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
aecal_module(NAME ur SOURCES ${aecal_ur_sources} PUBLIC_DEPS aecal::core Threads::Threads)
# Asio is header-only and used only in src/: no asio type appears in a public header.
target_compile_definitions(aecal_ur PRIVATE ASIO_STANDALONE ASIO_NO_DEPRECATED)
