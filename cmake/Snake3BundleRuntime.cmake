# Install-time script (included by the install(CODE) of Snake3Package.cmake, cross builds only):
# copies into <bundle>/lib every shared library SNAKE3_BUNDLE_EXE needs, transitively, and its
# dynamic loader, all resolved in the sysroot (never on the host), then writes the launcher.
#
# In: SNAKE3_BUNDLE_ROOT, SNAKE3_BUNDLE_EXE, SNAKE3_READELF, SNAKE3_STRIP, SNAKE3_SYSROOT,
#     SNAKE3_LIBDIRS (list), SNAKE3_LAUNCHER_IN; CMAKE_INSTALL_DO_STRIP from cmake --install.
# Out: <bundle>/lib/<soname> (real files, no symlinks: a FAT-formatted SD card cannot hold
#      them), <bundle>/lib/<loader>, <bundle>/snake3 (launcher).

# Runs inside cmake_install.cmake, which sets no policies: if(IN_LIST) needs CMP0057.
cmake_policy(SET CMP0057 NEW)

function(_snake3_elf_needed file out_needed out_interp)
  execute_process(COMMAND ${SNAKE3_READELF} -d -l -W ${file}
                  OUTPUT_VARIABLE text RESULT_VARIABLE rc ERROR_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "bundle: ${SNAKE3_READELF} cannot read ${file}")
  endif()
  string(REGEX MATCHALL "\\(NEEDED\\)[^\n]*\\[[^]\n]+\\]" lines "${text}")
  set(needed)
  foreach(l IN LISTS lines)
    string(REGEX REPLACE ".*\\[([^]]+)\\].*" "\\1" name "${l}")
    list(APPEND needed ${name})
  endforeach()
  string(REGEX MATCH "program interpreter: ([^]\n]+)\\]" m "${text}")
  set(${out_needed} "${needed}" PARENT_SCOPE)
  set(${out_interp} "${CMAKE_MATCH_1}" PARENT_SCOPE)
endfunction()

function(_snake3_resolve name out)
  foreach(d IN LISTS SNAKE3_LIBDIRS)
    if(EXISTS "${d}/${name}")
      set(${out} "${d}/${name}" PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "bundle: ${name} not found in the sysroot (${SNAKE3_LIBDIRS})")
endfunction()

function(_snake3_copy_real src dest)
  get_filename_component(real "${src}" REALPATH)
  file(COPY_FILE "${real}" "${dest}" ONLY_IF_DIFFERENT)
  file(CHMOD "${dest}" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ
       GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
  if(CMAKE_INSTALL_DO_STRIP AND SNAKE3_STRIP)
    execute_process(COMMAND ${SNAKE3_STRIP} --strip-unneeded "${dest}")
  endif()
endfunction()

if(NOT EXISTS "${SNAKE3_BUNDLE_EXE}")
  message(FATAL_ERROR "bundle: ${SNAKE3_BUNDLE_EXE} was not installed")
endif()
file(MAKE_DIRECTORY "${SNAKE3_BUNDLE_ROOT}/lib")
_snake3_elf_needed("${SNAKE3_BUNDLE_EXE}" queue interp)
if(NOT interp)
  # A static executable (the ARMv4T toolchain's, toolchain/armv4t/): nothing to bundle, and the
  # launcher starts it directly.
  if(queue)
    message(FATAL_ERROR "bundle: ${SNAKE3_BUNDLE_EXE} needs ${queue} but names no loader")
  endif()
  message(STATUS "bundle: ${SNAKE3_BUNDLE_EXE} is static: no libraries to bundle")
  set(SNAKE3_LOADER "")
  configure_file("${SNAKE3_LAUNCHER_IN}" "${SNAKE3_BUNDLE_ROOT}/snake3" @ONLY
                 FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                 WORLD_READ WORLD_EXECUTE)
  return()
endif()
set(done)
while(queue)
  list(POP_FRONT queue name)
  if(name IN_LIST done)
    continue()
  endif()
  list(APPEND done ${name})
  _snake3_resolve(${name} path)
  _snake3_copy_real("${path}" "${SNAKE3_BUNDLE_ROOT}/lib/${name}")
  _snake3_elf_needed("${path}" more unused)
  list(APPEND queue ${more})
endwhile()

# The loader: PT_INTERP is absolute on the target (/lib/ld-linux.so.3), found in the sysroot.
get_filename_component(loader "${interp}" NAME)
if(NOT EXISTS "${SNAKE3_SYSROOT}${interp}")
  message(FATAL_ERROR "bundle: loader ${interp} not in the sysroot ${SNAKE3_SYSROOT}")
endif()
_snake3_copy_real("${SNAKE3_SYSROOT}${interp}" "${SNAKE3_BUNDLE_ROOT}/lib/${loader}")
list(LENGTH done n)
message(STATUS "bundle: ${n} shared libraries + ${loader} into ${SNAKE3_BUNDLE_ROOT}/lib")

set(SNAKE3_LOADER "${loader}")
configure_file("${SNAKE3_LAUNCHER_IN}" "${SNAKE3_BUNDLE_ROOT}/snake3" @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
               WORLD_READ WORLD_EXECUTE)
