# Modules in dependency order: core <- {io, ceres, sim, collect, serial_ae, ur} <- apps.
set(AECAL_INSTALLED_MODULES "")
foreach(module core io ceres sim collect serial_ae ur)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
    list(APPEND AECAL_INSTALLED_MODULES ${module})
  endif()
endforeach()
set(AECAL_INSTALLED_MODULES "${AECAL_INSTALLED_MODULES}" PARENT_SCOPE)
