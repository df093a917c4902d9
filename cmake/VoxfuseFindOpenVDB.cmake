# voxfuse_add_openvdb_module_path([hint_dir ...]): puts the folder of the find module OpenVDB installs
# (FindOpenVDB.cmake; OpenVDB ships no config package) on CMAKE_MODULE_PATH so that find_package(OpenVDB) works.
# Searched: the hints, CMAKE_MODULE_PATH, then <prefix>/{lib/<multiarch>,lib64,lib}/cmake/OpenVDB for every prefix
# of CMAKE_PREFIX_PATH and CMAKE_SYSTEM_PREFIX_PATH (Debian: /usr/lib/x86_64-linux-gnu/cmake/OpenVDB). The cache
# variable VOXFUSE_OPENVDB_MODULE_DIR names the folder directly. When nothing is found, VOXFUSE_OPENVDB_ERROR holds
# a message naming every folder searched (empty on success). Used by the build and the installed voxfuseConfig.
macro(voxfuse_add_openvdb_module_path)
  set(VOXFUSE_OPENVDB_ERROR "")
  set(_voxfuse_vdb_dirs ${ARGN} ${CMAKE_MODULE_PATH})
  foreach(_voxfuse_prefix IN LISTS CMAKE_PREFIX_PATH CMAKE_SYSTEM_PREFIX_PATH)
    if(CMAKE_LIBRARY_ARCHITECTURE)
      list(APPEND _voxfuse_vdb_dirs ${_voxfuse_prefix}/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB)
    endif()
    list(APPEND _voxfuse_vdb_dirs ${_voxfuse_prefix}/lib64/cmake/OpenVDB ${_voxfuse_prefix}/lib/cmake/OpenVDB)
  endforeach()
  list(REMOVE_DUPLICATES _voxfuse_vdb_dirs)
  find_path(VOXFUSE_OPENVDB_MODULE_DIR FindOpenVDB.cmake PATHS ${_voxfuse_vdb_dirs} NO_DEFAULT_PATH
    DOC "Folder holding OpenVDB's FindOpenVDB.cmake")
  if(VOXFUSE_OPENVDB_MODULE_DIR)
    list(APPEND CMAKE_MODULE_PATH ${VOXFUSE_OPENVDB_MODULE_DIR})
  else()
    string(REPLACE ";" "\n  " _voxfuse_vdb_list "${_voxfuse_vdb_dirs}")
    string(CONCAT VOXFUSE_OPENVDB_ERROR "OpenVDB's FindOpenVDB.cmake was not found in any of\n  ${_voxfuse_vdb_list}\n"
      "Install OpenVDB (Debian: libopenvdb-dev, see voxfuse's scripts/install_deps.sh), add its prefix to "
      "CMAKE_PREFIX_PATH or set -DVOXFUSE_OPENVDB_MODULE_DIR=<folder holding FindOpenVDB.cmake>.")
    unset(_voxfuse_vdb_list)
  endif()
  unset(_voxfuse_vdb_dirs)
  unset(_voxfuse_prefix)
endmacro()
