# firmware/: the application. The only module that chooses a backend and configures logging.
#
#   snake3         - build/bin/snake3 (main.cpp), on the libraries below.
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

# The application, one folder a subsystem (firmware/README.md is the map):
#   snake3_run     - cli/ (command-line shell, exit codes, the connection to a chain), run/ (a run's
#                    lifecycle: start-up, the tick, supervision, telemetry, the summary),
#                    maintenance/ (scan, relax, set-id, set-baud, calibrate), plan/ (the report).
#   snake3_console - console/: the operator console (cpp-httplib, nlohmann-json) and its page.
#   snake3_tune    - tools/tune/: `snake3 tune`, a host tool (MuJoCo, NLopt); not in the board build.
#   snake3_app     - commands/: one cmd_<name>.cpp a subcommand, thin: parse, call, exit code.
set(src ${CMAKE_CURRENT_SOURCE_DIR}/src)
file(GLOB SNAKE3_RUN_SOURCES CONFIGURE_DEPENDS ${src}/cli/*.cpp ${src}/run/*.cpp
     ${src}/maintenance/*.cpp ${src}/plan/*.cpp)
if(NOT SNAKE3_WITH_PLOT)
  # No cairo (the cross build): `snake3 plan --plot` answers that this build has no plots.
  list(REMOVE_ITEM SNAKE3_RUN_SOURCES ${src}/plan/plot_plan.cpp ${src}/plan/plot_telemetry.cpp)
endif()
add_library(snake3_run STATIC ${SNAKE3_RUN_SOURCES})
# "run/runtime.hpp", "cli/exit_codes.hpp", ... and "plot/chart.hpp".
target_include_directories(snake3_run PUBLIC ${src} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(snake3_run PUBLIC CLI11::CLI11 spdlog::spdlog fmt::fmt Threads::Threads)
foreach(dep snake3_config snake3_plot snake3_dynamixel snake3_hal_linux snake3_gait snake3_sim_bus
            snake3_sim_dynamics_config snake3_physics_bus snake3_physics_config)
  if(TARGET ${dep})
    target_link_libraries(snake3_run PUBLIC ${dep})
  endif()
endforeach()
snake3_target_defaults(snake3_run)
# Outside the tick, built for size on the board (cmake/Snake3ColdCode.cmake): the command line,
# maintenance, the plan report, the run's start-up, its plan and its summary. The rest of run/
# (the loop, supervision, telemetry, signals) keeps the build's own flags.
file(GLOB SNAKE3_RUN_COLD_SOURCES CONFIGURE_DEPENDS ${src}/cli/*.cpp ${src}/maintenance/*.cpp
     ${src}/plan/*.cpp)
snake3_cold_code(SOURCES ${SNAKE3_RUN_COLD_SOURCES} ${src}/run/run_summary.cpp
                 ${src}/run/runtime_plan.cpp ${src}/run/servo_setup.cpp)
target_compile_definitions(snake3_run PUBLIC SNAKE3_WITH_PLOT=$<BOOL:${SNAKE3_WITH_PLOT}>)

# The operator console (`snake3 run --http`, docs/console.md): cpp-httplib and nlohmann-json
# (Debian's libcpp-httplib-dev, whose header declares what its shared library libcpp-httplib
# defines: linked through its pkg-config file; nlohmann-json3-dev, header only). ON when both are
# found; OFF builds the same snake3 without the console (`--http` then says so, exit 2).
pkg_check_modules(cpp_httplib QUIET IMPORTED_TARGET GLOBAL cpp-httplib)  # GLOBAL: tests/ link it
find_package(nlohmann_json 3 QUIET GLOBAL)
if(cpp_httplib_FOUND AND nlohmann_json_FOUND)
  set(SNAKE3_HTTP_FOUND ON)
else()
  set(SNAKE3_HTTP_FOUND OFF)
endif()
option(SNAKE3_WITH_HTTP "Build the operator console of snake3 run --http" ${SNAKE3_HTTP_FOUND})
if(SNAKE3_WITH_HTTP AND NOT SNAKE3_HTTP_FOUND)
  message(FATAL_ERROR "SNAKE3_WITH_HTTP needs cpp-httplib (libcpp-httplib-dev) and nlohmann-json "
                      "(nlohmann-json3-dev)")
endif()
set(SNAKE3_CONSOLE_SOURCES ${src}/console/console_run.cpp)
if(SNAKE3_WITH_HTTP)
  # The page and its assets as byte arrays (cmake/Snake3EmbedWeb.cmake), rebuilt when one changes.
  set(web ${src}/console/web)
  set(uplot ${web}/vendor/uplot-1.6.32)
  set(SNAKE3_WEB_ASSETS
      "/|html|${web}/index.html"
      "/assets/console.js|js|${web}/console.js"
      "/assets/console.css|css|${web}/console.css"
      "/assets/stream-worker.js|js|${web}/stream-worker.js"
      "/favicon.svg|svg|${web}/favicon.svg"
      "/favicon.ico|svg|${web}/favicon.svg"
      "/assets/uPlot.iife.min.js|js|${uplot}/uPlot.iife.min.js"
      "/assets/uPlot.min.css|css|${uplot}/uPlot.min.css"
      "/assets/uPlot-LICENSE.txt|txt|${uplot}/LICENSE")
  set(web_files "")
  foreach(a IN LISTS SNAKE3_WEB_ASSETS)
    string(REPLACE "|" ";" parts "${a}")
    list(GET parts 2 f)
    list(APPEND web_files ${f})
  endforeach()
  set(web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
  string(REPLACE ";" "," assets_arg "${SNAKE3_WEB_ASSETS}")  # one argument: "," between assets
  add_custom_command(OUTPUT ${web_cpp}
    COMMAND ${CMAKE_COMMAND} -DOUT=${web_cpp} "-DASSETS=${assets_arg}"
            -P ${PROJECT_SOURCE_DIR}/cmake/Snake3EmbedWeb.cmake
    DEPENDS ${web_files} ${PROJECT_SOURCE_DIR}/cmake/Snake3EmbedWeb.cmake
    COMMENT "Embedding the console page (firmware/src/console/web/)" VERBATIM)
  list(APPEND SNAKE3_CONSOLE_SOURCES ${src}/console/console_api.cpp
       ${src}/console/console_server.cpp ${web_cpp})
endif()
add_library(snake3_console STATIC ${SNAKE3_CONSOLE_SOURCES})
target_link_libraries(snake3_console PUBLIC snake3_run)
target_compile_definitions(snake3_console PUBLIC SNAKE3_WITH_HTTP=$<BOOL:${SNAKE3_WITH_HTTP}>)
if(SNAKE3_WITH_HTTP)
  target_link_libraries(snake3_console PUBLIC PkgConfig::cpp_httplib nlohmann_json::nlohmann_json)
endif()
snake3_target_defaults(snake3_console)
# The console's server thread and its page, never the tick: built for size on the board.
snake3_cold_code(TARGET snake3_console)

# The subcommands. `snake3 tune` is the host tool tools/tune/ (snake3_tune, defined there): where
# it is not built (the board) the command only says so.
file(GLOB SNAKE3_APP_SOURCES CONFIGURE_DEPENDS ${src}/commands/*.cpp)
add_library(snake3_app OBJECT ${SNAKE3_APP_SOURCES})
target_link_libraries(snake3_app PUBLIC snake3_run snake3_console snake3_conformance)
if(TARGET snake3_physics_bus)
  set(SNAKE3_WITH_TUNE ON)
  target_link_libraries(snake3_app PUBLIC snake3_tune)
else()
  set(SNAKE3_WITH_TUNE OFF)
endif()
set(SNAKE3_WITH_TUNE ${SNAKE3_WITH_TUNE} PARENT_SCOPE)
target_compile_definitions(snake3_app PUBLIC SNAKE3_WITH_TUNE=$<BOOL:${SNAKE3_WITH_TUNE}>)
snake3_target_defaults(snake3_app)
snake3_cold_code(TARGET snake3_app)

add_executable(snake3 main.cpp)
target_compile_definitions(snake3 PRIVATE SNAKE3_VERSION="${PROJECT_VERSION}")
target_link_libraries(snake3 PRIVATE snake3_app)
snake3_target_defaults(snake3)
install(TARGETS snake3 RUNTIME DESTINATION bin)
