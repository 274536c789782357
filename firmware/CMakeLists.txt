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
set(SNAKE3_CONSOLE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/console_api.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/src/console_server.cpp)
if(SNAKE3_WITH_HTTP)
  # The page and its assets as byte arrays (cmake/Snake3EmbedWeb.cmake), rebuilt when one changes.
  set(web ${CMAKE_CURRENT_SOURCE_DIR}/web)
  set(uplot ${web}/vendor/uplot-1.6.32)
  set(SNAKE3_WEB_ASSETS
      "/|html|${web}/index.html"
      "/assets/console.js|js|${web}/console.js"
      "/assets/console.css|css|${web}/console.css"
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
    COMMENT "Embedding the console page (firmware/web/)" VERBATIM)
  list(APPEND SNAKE3_APP_SOURCES ${web_cpp})
else()
  list(REMOVE_ITEM SNAKE3_APP_SOURCES ${SNAKE3_CONSOLE_SOURCES})
endif()
add_library(snake3_app OBJECT ${SNAKE3_APP_SOURCES})
target_include_directories(snake3_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(snake3_app PUBLIC CLI11::CLI11 spdlog::spdlog fmt::fmt Threads::Threads)
foreach(dep snake3_config snake3_plot snake3_dynamixel snake3_hal_linux snake3_gait snake3_sim_bus
            snake3_sim_dynamics_config snake3_physics_bus snake3_physics_config)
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
target_compile_definitions(snake3_app PUBLIC SNAKE3_WITH_HTTP=$<BOOL:${SNAKE3_WITH_HTTP}>)
if(SNAKE3_WITH_HTTP)
  target_link_libraries(snake3_app PUBLIC PkgConfig::cpp_httplib nlohmann_json::nlohmann_json)
  target_include_directories(snake3_app PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
endif()

add_executable(snake3 main.cpp)
target_compile_definitions(snake3 PRIVATE SNAKE3_VERSION="${PROJECT_VERSION}")
target_link_libraries(snake3 PRIVATE snake3_app)
snake3_target_defaults(snake3)
install(TARGETS snake3 RUNTIME DESTINATION bin)
