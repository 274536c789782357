# snake3_add_sim_test(NAME [TIMEOUT s]): NAME.cpp, an in-process integration test of the
# firmware's runtime against sim::VirtualBus (snake3_app, snake3_sim_bus; SNAKE3_SOURCE_DIR for
# the shipped configuration).
function(snake3_add_sim_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "" ${ARGN})
  set(timeout)
  if(ARG_TIMEOUT)
    set(timeout TIMEOUT ${ARG_TIMEOUT})
  endif()
  snake3_add_gtest(${name} SOURCES ${name}.cpp LIBS snake3_app snake3_sim_bus LABELS integration
                   ${timeout})
  target_compile_definitions(${name} PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# snake3_add_binary_test(NAME [DXL_SIM] [RUN_SERIAL] [TIMEOUT s] [LABELS ..] [LIBS ..]): NAME.cpp,
# a test of the real build/bin/snake3 (and with DXL_SIM build/bin/dxl-sim) as subprocesses:
# SNAKE3_BIN, DXL_SIM_BIN and SNAKE3_SOURCE_DIR name them and the source tree, and the test
# builds after them. Labels: integration unless given.
function(snake3_add_binary_test name)
  cmake_parse_arguments(ARG "DXL_SIM;RUN_SERIAL" "TIMEOUT" "LABELS;LIBS" ${ARGN})
  set(extra)
  if(ARG_RUN_SERIAL)
    list(APPEND extra RUN_SERIAL)
  endif()
  if(ARG_TIMEOUT)
    list(APPEND extra TIMEOUT ${ARG_TIMEOUT})
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS integration)
  endif()
  snake3_add_gtest(${name} SOURCES ${name}.cpp LIBS ${ARG_LIBS} LABELS ${ARG_LABELS} ${extra})
  target_compile_definitions(${name} PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SNAKE3_BIN="$<TARGET_FILE:snake3>")
  add_dependencies(${name} snake3)
  if(ARG_DXL_SIM)
    target_compile_definitions(${name} PRIVATE DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>")
    add_dependencies(${name} dxl-sim)
  endif()
endfunction()

snake3_add_gtest(test_cli SOURCES test_cli.cpp LIBS snake3_app LABELS unit)
snake3_add_binary_test(test_cli_edges LIBS snake3_app)
# Firmware runtime. The pure units compile their one source straight in, so their
# tests build even while the modules the whole app links are half done.
snake3_add_gtest(test_loop_scheduler SOURCES test_loop_scheduler.cpp ${PROJECT_SOURCE_DIR}/firmware/src/run/loop_scheduler.cpp
  LIBS snake3_hal LABELS unit)
snake3_add_gtest(test_fault_monitor SOURCES test_fault_monitor.cpp ${PROJECT_SOURCE_DIR}/firmware/src/run/fault_monitor.cpp
  LABELS unit)
snake3_add_gtest(test_telemetry SOURCES test_telemetry.cpp ${PROJECT_SOURCE_DIR}/firmware/src/run/telemetry.cpp
  LIBS Threads::Threads snake3_hal_linux LABELS unit)
foreach(t test_loop_scheduler test_fault_monitor test_telemetry)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
endforeach()
snake3_add_gtest(test_fault_text SOURCES test_fault_text.cpp LIBS snake3_run LABELS unit)
snake3_add_gtest(test_config SOURCES test_config.cpp LIBS snake3_config LABELS unit)
snake3_add_gtest(test_config_gait SOURCES test_config_gait.cpp LIBS snake3_config LABELS unit)
snake3_add_gtest(test_config_edges SOURCES test_config_edges.cpp LIBS snake3_config LABELS unit)
snake3_add_gtest(test_config_http SOURCES test_config_http.cpp LIBS snake3_config LABELS unit)
snake3_add_gtest(test_config_terrain SOURCES test_config_terrain.cpp LIBS snake3_config LABELS unit)
foreach(t test_config test_config_gait test_config_edges)
  target_compile_definitions(${t} PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
snake3_add_gtest(test_plan_report SOURCES test_plan_report.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan/plan_report.cpp LIBS snake3_config snake3_gait fmt::fmt LABELS unit)
# The firmware's own headers ("src/...") for the tests that compile its sources straight in.
target_include_directories(test_plan_report PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
if(SNAKE3_WITH_PLOT)
  snake3_add_gtest(test_plan_plot SOURCES test_plan_plot.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan/plot_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan/plot_telemetry.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan/plan_report.cpp LIBS snake3_config snake3_plot snake3_gait fmt::fmt LABELS unit ENVIRONMENT LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/test_plan_lsan.supp)
endif()
if(SNAKE3_WITH_PLOT)
  snake3_add_gtest(test_plan_cli SOURCES test_plan_cli.cpp ${PROJECT_SOURCE_DIR}/firmware/src/commands/cmd_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan/plot_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan/plot_telemetry.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan/plan_report.cpp ${PROJECT_SOURCE_DIR}/firmware/src/cli/cli.cpp LIBS snake3_config snake3_plot snake3_gait CLI11::CLI11 spdlog::spdlog fmt::fmt LABELS integration ENVIRONMENT LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/test_plan_lsan.supp)
  target_compile_definitions(test_plan_cli PRIVATE SNAKE3_WITH_PLOT=1
    SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(test_plan_plot PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
  target_include_directories(test_plan_cli PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
endif()
# In-process integration: the runtime against sim::VirtualBus.
snake3_add_sim_test(test_runtime_sim TIMEOUT 300)
snake3_add_sim_test(test_terrain_run)
snake3_add_sim_test(test_run_plan)
snake3_add_sim_test(test_faults_sim TIMEOUT 300)
snake3_add_sim_test(test_late_responder_sim TIMEOUT 120)
snake3_add_sim_test(test_supervision_sim TIMEOUT 300)
snake3_add_sim_test(test_outputs_sim TIMEOUT 300)
# The runtime on the simple backend with the body's inverse dynamics as the servos' load.
snake3_add_sim_test(test_simple_loads_sim TIMEOUT 300)
# The runtime on the physics-backed virtual bus (only with MuJoCo).
if(TARGET snake3_physics_bus)
  snake3_add_sim_test(test_physics_run TIMEOUT 300)
  snake3_add_sim_test(test_terrain_physics TIMEOUT 300)
  snake3_add_sim_test(test_lift_physics TIMEOUT 300)
endif()
# The real binaries as subprocesses, over a pty against dxl-sim.
snake3_add_binary_test(test_cli_pty DXL_SIM TIMEOUT 300)
target_compile_definitions(test_cli_pty PRIVATE
  SNAKE3_TEST_PHYSICS=$<TARGET_EXISTS:snake3_physics_bus>)
snake3_add_binary_test(test_runtime_pty DXL_SIM TIMEOUT 120 RUN_SERIAL)
snake3_add_benchmark(bench_tick SOURCES bench_tick.cpp LIBS snake3_app snake3_hal_linux)
if(TARGET bench_tick)
  target_include_directories(bench_tick PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
  target_compile_definitions(bench_tick PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>")
  add_dependencies(bench_tick dxl-sim)
endif()
# Ports snake3 must refuse (not a terminal, held by another snake3): the real binaries.
snake3_add_binary_test(test_port_open DXL_SIM TIMEOUT 300)
# The start-up log names the configuration sections that took the schema's defaults.
snake3_add_binary_test(test_config_log TIMEOUT 120)
# Start-up time and memory of a run against its length (the planner's bounded check).
snake3_add_benchmark(bench_startup SOURCES bench_startup.cpp LIBS snake3_app snake3_sim_bus)
if(TARGET bench_startup)
  target_include_directories(bench_startup PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
  target_compile_definitions(bench_startup PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The maintenance commands' logic against the in-process chain under reply loss.
snake3_add_sim_test(test_maintenance_sim TIMEOUT 300)
# The init script in a temporary folder: pid file checks, one instance, the user it runs as.
add_test(NAME init_script COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_init_script.sh
  ${PROJECT_SOURCE_DIR}/firmware/deploy/S90snake3)
set_tests_properties(init_script PROPERTIES LABELS "unit" TIMEOUT 120)
# The measurement scripts' pty harness (toolchain/lib/pty-harness.sh): its early exits.
add_test(NAME pty_harness COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pty_harness.sh
  ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(pty_harness PROPERTIES LABELS "unit" TIMEOUT 60)
# The operator console (SNAKE3_WITH_HTTP): its hand-offs, its request rules and API, the server
# in-process; and `snake3 run --http` driven over HTTP, and the page in headless Chromium.
snake3_add_gtest(test_console_link SOURCES test_console_link.cpp LIBS Threads::Threads
  LABELS unit)
target_include_directories(test_console_link PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
target_link_libraries(test_console_link PRIVATE snake3_gait snake3_dynamixel)
if(SNAKE3_WITH_HTTP)
  snake3_add_gtest(test_console_api SOURCES test_console_api.cpp LIBS snake3_app LABELS unit)
  target_compile_definitions(test_console_api PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  snake3_add_binary_test(test_console_run TIMEOUT 240
    LIBS PkgConfig::cpp_httplib nlohmann_json::nlohmann_json)
  # The page in headless Chromium against a running sim (skipped, exit 77, without Chromium);
  # host only: it drives the host's browser.
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND AND NOT CMAKE_CROSSCOMPILING)
    add_test(NAME console_browser
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_console_browser.py
              --snake3 $<TARGET_FILE:snake3> --config ${PROJECT_SOURCE_DIR}/configs/fum-snake3.yaml)
    set_tests_properties(console_browser PROPERTIES LABELS "integration;host-only" TIMEOUT 300
      SKIP_RETURN_CODE 77)
    # The page's manoeuvre controls and its terrain (one tab, about 20 s).
    add_test(NAME console_browser_maneuver
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_console_maneuver_browser.py
              --snake3 $<TARGET_FILE:snake3> --config ${PROJECT_SOURCE_DIR}/configs/fum-snake3.yaml)
    set_tests_properties(console_browser_maneuver PROPERTIES LABELS "integration;host-only"
      TIMEOUT 120 SKIP_RETURN_CODE 77)
  endif()
  # The tick's cost with 5 clients streaming against none (docs/console.md).
  snake3_add_benchmark(bench_console SOURCES bench_console.cpp LIBS snake3_app snake3_sim_bus)
  if(TARGET bench_console)
    target_include_directories(bench_console PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware)
    target_compile_definitions(bench_console PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>")
    target_link_libraries(bench_console PRIVATE snake3_hal_linux)
    add_dependencies(bench_console dxl-sim)
  endif()
endif()
# Signals, a broken telemetry pipe, a stalled loop and the driver's rate guard, in-process.
snake3_add_sim_test(test_signals_sim TIMEOUT 120)
# The same over a pty against dxl-sim with the real binaries (SIGHUP in every phase, SIGSTOP).
snake3_add_binary_test(test_signals_pty DXL_SIM TIMEOUT 240 RUN_SERIAL)
# `snake3 conformance`: --sim (clean, each protocol-violation fault, --destructive), dxl-sim on a
# pty (the same), --json, usage errors. The binary as a subprocess; the JSON read back with
# nlohmann-json (a host test dependency only: the board's report is written by hand).
if(TARGET nlohmann_json::nlohmann_json AND TARGET snake3_hal_linux)
  snake3_add_binary_test(test_conformance_cli DXL_SIM
                         LIBS nlohmann_json::nlohmann_json snake3_dynamixel snake3_hal_linux
                         LABELS conformance TIMEOUT 180 RUN_SERIAL)
endif()
