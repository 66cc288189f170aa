# aecal::sim_servers unit tests: the URScript subset parser and the simulated controller's
# program runner and dashboard replies (no sockets; the servers are covered by tests/integration).
file(GLOB sim_servers_unit_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(sim_servers_unit_tests)
  aecal_test(NAME sim_servers_tests SOURCES ${sim_servers_unit_tests} LIBS aecal::sim_servers)
endif()
