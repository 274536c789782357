# tools/tune/: `snake3 tune` (docs/tuner.md), the search for the fastest feasible gait on the
# MuJoCo body. A host tool: built only where the physics backend is (never for the board), and
# linked into the host's snake3 by firmware/CMakeLists.txt (snake3_app). It may include the
# firmware's cli/, run/ and plan/ headers and the libraries below them; nothing includes it but
# commands/command.cpp's list.
if(NOT TARGET snake3_physics_bus)
  return()
endif()
file(GLOB SNAKE3_TUNE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT SNAKE3_WITH_PLOT)
  list(REMOVE_ITEM SNAKE3_TUNE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/plot_tune.cpp)
endif()
add_library(snake3_tune STATIC ${SNAKE3_TUNE_SOURCES})
# "tune/tune.hpp"
target_include_directories(snake3_tune PUBLIC ${PROJECT_SOURCE_DIR}/tools)
# commands/command.hpp declares add_tune (cmd_tune.cpp); no link dependency on snake3_app.
target_include_directories(snake3_tune PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src)
target_link_libraries(snake3_tune PUBLIC snake3_run)
# The optimiser: NLopt (libnlopt-cxx-dev). Without it the command only says what it needs.
find_package(NLopt 2.7 CONFIG QUIET)
if(NLopt_FOUND)
  if(TARGET NLopt::nlopt_cxx)
    target_link_libraries(snake3_tune PUBLIC NLopt::nlopt_cxx)
  else()
    target_link_libraries(snake3_tune PUBLIC NLopt::nlopt)
  endif()
  target_compile_definitions(snake3_tune PUBLIC SNAKE3_HAVE_NLOPT=1)
  message(STATUS "snake3: NLopt ${NLopt_VERSION} found - building snake3 tune")
else()
  message(STATUS "snake3: NLopt not found - snake3 tune says it needs it")
endif()
snake3_target_defaults(snake3_tune)
