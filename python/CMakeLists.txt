# The voxfuse Python package: the pybind11 extension voxfuse._voxfuse plus the package files, laid out as an
# importable package in the build tree (<build>/python/voxfuse: PYTHONPATH=<build>/python) and installed to
# <prefix>/${VOXFUSE_PYTHON_INSTALL_DIR}/voxfuse (PYTHONPATH=<prefix>/${VOXFUSE_PYTHON_INSTALL_DIR}).
set(VOXFUSE_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages" CACHE STRING
    "Where the voxfuse Python package goes, relative to the prefix (Debian's sys.path: /usr/lib/python3/dist-packages)")

file(GLOB python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(voxfuse_python MODULE ${python_sources})
set(package_dir ${PROJECT_BINARY_DIR}/python/voxfuse)
set_target_properties(voxfuse_python PROPERTIES OUTPUT_NAME _voxfuse LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_link_libraries(voxfuse_python PRIVATE
  voxfuse::fusion voxfuse::io voxfuse::registration voxfuse::recognition voxfuse::outliers)
target_compile_definitions(voxfuse_python PRIVATE VOXFUSE_VERSION="${PROJECT_VERSION}")
voxfuse_set_warnings(voxfuse_python)

foreach(file __init__.py __init__.pyi py.typed distributed.py)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/voxfuse/${file} ${package_dir}/${file} COPYONLY)
endforeach()

# The installed module finds the installed libraries relative to itself, as the programs do (VoxfuseHelpers).
if(IS_ABSOLUTE "${VOXFUSE_PYTHON_INSTALL_DIR}")
  set(_python_full_dir "${VOXFUSE_PYTHON_INSTALL_DIR}/voxfuse")
else()
  set(_python_full_dir "${CMAKE_INSTALL_PREFIX}/${VOXFUSE_PYTHON_INSTALL_DIR}/voxfuse")
endif()
file(RELATIVE_PATH _python_to_lib ${_python_full_dir} ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(voxfuse_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_python_to_lib}")
install(TARGETS voxfuse_python LIBRARY DESTINATION ${VOXFUSE_PYTHON_INSTALL_DIR}/voxfuse)
install(FILES ${package_dir}/__init__.py ${package_dir}/__init__.pyi ${package_dir}/py.typed
              ${package_dir}/distributed.py DESTINATION ${VOXFUSE_PYTHON_INSTALL_DIR}/voxfuse)
