# aecal::sim_servers: the simulated world behind the bytes of the real interfaces, on 127.0.0.1:
# RTDE, the URScript secondary interface, the dashboard server (and the AE board on a pty when
# aecal::serial_ae provides it). Used by apps/aecal-sim and the integration tests.
# Globbed: helper "serial-ae" adds pty_ae_server.{hpp,cpp} here.
file(GLOB aecal_sim_servers_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
set(aecal_sim_servers_deps aecal::core aecal::sim aecal::ur Threads::Threads)
if(TARGET aecal::serial_ae)
  list(APPEND aecal_sim_servers_deps aecal::serial_ae)
else()
  # The pty AE server writes aecal::serial_ae's line format; without that module it is left out.
  list(FILTER aecal_sim_servers_sources EXCLUDE REGEX "/pty_ae_server\\.cpp$")
endif()
aecal_module(NAME sim_servers SOURCES ${aecal_sim_servers_sources}
  PUBLIC_DEPS ${aecal_sim_servers_deps} PRIVATE_DEPS util fmt::fmt)
target_compile_definitions(aecal_sim_servers PRIVATE ASIO_STANDALONE ASIO_NO_DEPRECATED)
