# aecal_module(NAME <name> [HEADER_ONLY] [SOURCES ...] [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
#
# One folder, one target, one namespace: creates target aecal_<name> with alias aecal::<name>,
# headers under <folder>/include, exported as aecal::<name> from the installed package.
function(aecal_module)
  cmake_parse_arguments(M "HEADER_ONLY" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target aecal_${M_NAME})
  if(M_HEADER_ONLY)
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
    target_compile_features(${target} INTERFACE cxx_std_20)
    target_link_libraries(${target} INTERFACE ${M_PUBLIC_DEPS})
  else()
    add_library(${target} ${M_SOURCES})
    target_include_directories(${target} PUBLIC
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
    target_compile_features(${target} PUBLIC cxx_std_20)
    target_link_libraries(${target} PUBLIC ${M_PUBLIC_DEPS}
      PRIVATE ${M_PRIVATE_DEPS} $<BUILD_INTERFACE:aecal_warnings>)
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${M_NAME})
  add_library(aecal::${M_NAME} ALIAS ${target})
  install(TARGETS ${target} EXPORT aecalTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# aecal_test(NAME <name> SOURCES ... LIBS ...): one Catch2 executable, tests discovered by ctest.
function(aecal_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} aecal_test_support Catch2::Catch2WithMain
    aecal_warnings)
  catch_discover_tests(${T_NAME} TEST_PREFIX "${T_NAME}:" DISCOVERY_TIMEOUT 60)
endfunction()
