# Warnings for our own targets only (never for third-party headers: those come in as SYSTEM).
add_library(snake3_warnings INTERFACE)
target_compile_options(snake3_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion
  -Wimplicit-fallthrough)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  # GCC's ARM notes "parameter passing for argument of type std::span<...> changed in GCC 7.1"
  # concern linking with objects of GCC < 7.1, which never happens here; they bury real warnings.
  target_compile_options(snake3_warnings INTERFACE -Wno-psabi)
endif()
if(SNAKE3_WERROR)
  target_compile_options(snake3_warnings INTERFACE -Werror)
endif()
if(SNAKE3_SANITIZE)
  target_compile_options(snake3_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=undefined)
  target_link_options(snake3_warnings INTERFACE -fsanitize=address,undefined)
endif()

# snake3_module(NAME) applies the project's warning set to a target.
function(snake3_target_defaults target)
  target_link_libraries(${target} PRIVATE snake3_warnings)
endfunction()
