# Install rules and the CPack archive.
#
#   cmake --install <build> --prefix DIR [--strip]     the install tree
#   cmake --build <build> --target package             the archive (TGZ) in <build>/
#
# Host build: bin/snake3 (and bin/dxl-sim when built), etc/snake3/*.yaml, the deployment notes.
# Cross build (the Mini2440 bundle, runnable from any folder on a board whose root file system
# is not Debian): in addition the shared libraries snake3 needs, copied from the sysroot with
# the dynamic loader into lib/, and a launcher `snake3` at the top of the bundle that starts
# bin/snake3 through that loader; plus etc/init.d/S90snake3 (BusyBox init).
set(_snake3_deploy ${PROJECT_SOURCE_DIR}/firmware/deploy)

# firmware/CMakeLists.txt installs bin/snake3; dxl-sim is a host tool, not for the board.
if(TARGET dxl-sim AND NOT CMAKE_CROSSCOMPILING)
  install(TARGETS dxl-sim RUNTIME DESTINATION bin)
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION etc/snake3
        FILES_MATCHING PATTERN "*.yaml")
install(PROGRAMS ${_snake3_deploy}/S90snake3 DESTINATION etc/init.d)
install(FILES ${_snake3_deploy}/mdev.conf ${_snake3_deploy}/99-snake3-serial.rules
              ${_snake3_deploy}/DEPLOY.md
        DESTINATION share/doc/snake3)

if(CMAKE_CROSSCOMPILING AND TARGET snake3)
  # bin/snake3 also runs straight on a root file system with a compatible loader at its usual
  # path: it finds the bundled libraries through its RUNPATH.
  set_target_properties(snake3 PROPERTIES INSTALL_RPATH "\$ORIGIN/../lib")
  find_program(SNAKE3_READELF NAMES ${SNAKE3_CROSS_PREFIX}readelf readelf REQUIRED)
  set(_snake3_libdirs)
  foreach(d lib usr/lib)
    if(CMAKE_LIBRARY_ARCHITECTURE)
      list(APPEND _snake3_libdirs ${CMAKE_SYSROOT}/${d}/${CMAKE_LIBRARY_ARCHITECTURE})
    endif()
    list(APPEND _snake3_libdirs ${CMAKE_SYSROOT}/${d})
  endforeach()
  # The cross compiler's own runtime (libstdc++, libgcc_s) when it is not in the sysroot.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so.6
                  OUTPUT_VARIABLE _snake3_libstdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(IS_ABSOLUTE "${_snake3_libstdcxx}")
    get_filename_component(_snake3_libstdcxx_dir "${_snake3_libstdcxx}" DIRECTORY)
    list(APPEND _snake3_libdirs ${_snake3_libstdcxx_dir})
  endif()
  install(CODE "
    set(SNAKE3_BUNDLE_ROOT \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}\")
    set(SNAKE3_BUNDLE_EXE \"\${SNAKE3_BUNDLE_ROOT}/bin/snake3\")
    set(SNAKE3_READELF \"${SNAKE3_READELF}\")
    set(SNAKE3_STRIP \"${CMAKE_STRIP}\")
    set(SNAKE3_SYSROOT \"${CMAKE_SYSROOT}\")
    set(SNAKE3_LIBDIRS \"${_snake3_libdirs}\")
    set(SNAKE3_LAUNCHER_IN \"${_snake3_deploy}/snake3.in\")
    include(\"${CMAKE_CURRENT_LIST_DIR}/Snake3BundleRuntime.cmake\")
  ")
  set(CPACK_PACKAGE_FILE_NAME "snake3-${PROJECT_VERSION}-mini2440-${CMAKE_LIBRARY_ARCHITECTURE}")
  if(NOT CMAKE_LIBRARY_ARCHITECTURE)
    set(CPACK_PACKAGE_FILE_NAME "snake3-${PROJECT_VERSION}-mini2440-arm")
  endif()
else()
  set(CPACK_PACKAGE_FILE_NAME "snake3-${PROJECT_VERSION}-${CMAKE_SYSTEM_NAME}-${CMAKE_SYSTEM_PROCESSOR}")
endif()

set(CPACK_GENERATOR TGZ)
set(CPACK_PACKAGE_NAME snake3)
set(CPACK_PACKAGE_VENDOR "FUM Snake-3")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
# One top folder named like the archive: `tar xzf` into /opt gives /opt/snake3-<version>-.../
set(CPACK_INCLUDE_TOPLEVEL_DIRECTORY ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_SOURCE_GENERATOR "")
include(CPack)
