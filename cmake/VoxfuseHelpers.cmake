# Installed programs find the installed shared libraries: RUNPATH $ORIGIN/<bin to lib>, and
# libraries $ORIGIN, both relative so the install prefix can move. Folders of dependencies outside the system ones
# (e.g. an OpenVDB under /opt) stay on the RUNPATH too.
file(RELATIVE_PATH _voxfuse_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set(VOXFUSE_PROGRAM_INSTALL_RPATH "$ORIGIN/${_voxfuse_bin_to_lib}")
set(VOXFUSE_LIBRARY_INSTALL_RPATH "$ORIGIN")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

# voxfuse_add_library(<module> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Defines target voxfuse_<module>, alias voxfuse::<module>, headers under <module>/include.
function(voxfuse_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target voxfuse_${module})
  add_library(${target} ${ARG_SOURCES})
  add_library(voxfuse::${module} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${module} OUTPUT_NAME voxfuse_${module}
    INSTALL_RPATH "${VOXFUSE_LIBRARY_INSTALL_RPATH}")
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  voxfuse_set_warnings(${target})
  voxfuse_set_sanitizers(${target})
  install(TARGETS ${target} EXPORT voxfuseTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

function(voxfuse_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-deprecated-declarations)
endfunction()

function(voxfuse_set_sanitizers target)
  if(VOXFUSE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${VOXFUSE_SANITIZE} -fno-omit-frame-pointer)
    target_link_options(${target} PUBLIC -fsanitize=${VOXFUSE_SANITIZE})
  endif()
endfunction()

# voxfuse_add_executable(<name> SOURCES ... DEPS ...): programs (CLI, examples, tests, benchmarks).
function(voxfuse_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  set_target_properties(${name} PROPERTIES INSTALL_RPATH "${VOXFUSE_PROGRAM_INSTALL_RPATH}")
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  voxfuse_set_warnings(${name})
  voxfuse_set_sanitizers(${name})
endfunction()
