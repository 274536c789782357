# firmware/: the application. The only module that chooses a backend and configures logging.
#
#   snake3_app     - subcommands and runtime (firmware/src/): the command line on CLI11, each
#                    cmd_<name>.cpp one subcommand (its add_<name>, listed in command.cpp).
#   snake3         - build/bin/snake3 (main.cpp).
# snake3_plot - PNG charts drawn with cairo (`snake3 plan --plot`), firmware/plot/.
file(GLOB SNAKE3_PLOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plot/*.cpp)
if(SNAKE3_PLOT_SOURCES AND SNAKE3_WITH_PLOT)
  pkg_check_modules(cairo REQUIRED IMPORTED_TARGET cairo)
  add_library(snake3_plot STATIC ${SNAKE3_PLOT_SOURCES})
  target_include_directories(snake3_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(snake3_plot PUBLIC snake3_core PRIVATE PkgConfig::cairo)
  snake3_target_defaults(snake3_plot)
endif()

# CLI11 (Debian libcli11-dev) is header only: the same parser on the host and on the board.
if(NOT TARGET CLI11::CLI11)
  find_package(CLI11 REQUIRED CONFIG GLOBAL)  # GLOBAL: tests/ links it too
endif()

# The application's sources, compiled straight into the executable (an OBJECT library).
file(GLOB SNAKE3_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT SNAKE3_WITH_PLOT)
  # No cairo (the cross build): `snake3 plan --plot` answers that this build has no plots.
  list(REMOVE_ITEM SNAKE3_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/plot_plan.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/src/plot_tune.cpp)
endif()
add_library(snake3_app OBJECT ${SNAKE3_APP_SOURCES})
target_include_directories(snake3_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(snake3_app PUBLIC CLI11::CLI11 spdlog::spdlog fmt::fmt Threads::Threads)
foreach(dep snake3_config snake3_plot snake3_dynamixel snake3_hal_linux snake3_gait snake3_sim_bus
            snake3_physics_bus snake3_physics_config)
  if(TARGET ${dep})
    target_link_libraries(snake3_app PUBLIC ${dep})
  endif()
endforeach()
# `snake3 tune` (docs/tuner.md) searches with NLopt (libnlopt-cxx-dev) on the physics backend:
# without either the command only says what it needs.
find_package(NLopt 2.7 CONFIG QUIET)
if(NLopt_FOUND AND TARGET snake3_physics_bus)
  if(TARGET NLopt::nlopt_cxx)
    target_link_libraries(snake3_app PUBLIC NLopt::nlopt_cxx)
  else()
    target_link_libraries(snake3_app PUBLIC NLopt::nlopt)
  endif()
  target_compile_definitions(snake3_app PUBLIC SNAKE3_HAVE_NLOPT=1)
  message(STATUS "snake3: NLopt ${NLopt_VERSION} found - building snake3 tune")
else()
  message(STATUS "snake3: NLopt or MuJoCo not found - snake3 tune says it needs them")
endif()
snake3_target_defaults(snake3_app)
target_compile_definitions(snake3_app PUBLIC SNAKE3_WITH_PLOT=$<BOOL:${SNAKE3_WITH_PLOT}>)

add_executable(snake3 main.cpp)
target_compile_definitions(snake3 PRIVATE SNAKE3_VERSION="${PROJECT_VERSION}")
target_link_libraries(snake3 PRIVATE snake3_app)
snake3_target_defaults(snake3)
install(TARGETS snake3 RUNTIME DESTINATION bin)
