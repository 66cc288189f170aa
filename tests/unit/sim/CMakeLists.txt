# aecal::sim unit tests: physics against the formulas, devices, faults, determinism, speed.
file(GLOB sim_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
aecal_test(NAME sim_tests SOURCES ${sim_tests} LIBS aecal::sim)
