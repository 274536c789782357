snake3_add_gtest(test_cli SOURCES test_cli.cpp LIBS snake3_app LABELS unit)
# Firmware runtime. The pure units compile their one source straight in, so their
# tests build even while the modules the whole app links are half done.
set(FW_SRC ${PROJECT_SOURCE_DIR}/firmware/src)
snake3_add_gtest(test_loop_scheduler SOURCES test_loop_scheduler.cpp ${FW_SRC}/loop_scheduler.cpp
  LIBS snake3_hal LABELS unit)
snake3_add_gtest(test_fault_monitor SOURCES test_fault_monitor.cpp ${FW_SRC}/fault_monitor.cpp
  LABELS unit)
snake3_add_gtest(test_telemetry SOURCES test_telemetry.cpp ${FW_SRC}/telemetry.cpp
  LIBS Threads::Threads LABELS unit)
foreach(t test_loop_scheduler test_fault_monitor test_telemetry)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
endforeach()
snake3_add_gtest(test_config SOURCES test_config.cpp LIBS snake3_config LABELS unit)
snake3_add_gtest(test_config_gait SOURCES test_config_gait.cpp LIBS snake3_config LABELS unit)
snake3_add_gtest(test_config_http SOURCES test_config_http.cpp LIBS snake3_config LABELS unit)
foreach(t test_config test_config_gait)
  target_compile_definitions(${t} PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
snake3_add_gtest(test_plan_report SOURCES test_plan_report.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan_report.cpp LIBS snake3_config snake3_gait fmt::fmt LABELS unit)
# The firmware's own headers ("src/...") for the tests that compile its sources straight in.
target_include_directories(test_plan_report PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
if(SNAKE3_WITH_PLOT)
  snake3_add_gtest(test_plan_plot SOURCES test_plan_plot.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plot_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan_report.cpp LIBS snake3_config snake3_plot snake3_gait fmt::fmt LABELS unit ENVIRONMENT LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/test_plan_lsan.supp)
endif()
if(SNAKE3_WITH_PLOT)
  snake3_add_gtest(test_plan_cli SOURCES test_plan_cli.cpp ${PROJECT_SOURCE_DIR}/firmware/src/cmd_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plot_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan_report.cpp ${PROJECT_SOURCE_DIR}/firmware/src/cli.cpp LIBS snake3_config snake3_plot snake3_gait CLI11::CLI11 spdlog::spdlog fmt::fmt LABELS integration ENVIRONMENT LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/test_plan_lsan.supp)
  target_compile_definitions(test_plan_cli PRIVATE SNAKE3_WITH_PLOT=1
    SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(test_plan_plot PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
  target_include_directories(test_plan_cli PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
endif()
# In-process integration: the runtime against sim::VirtualBus.
snake3_add_gtest(test_runtime_sim SOURCES test_runtime_sim.cpp
  LIBS snake3_app snake3_sim_bus LABELS integration TIMEOUT 300)
target_compile_definitions(test_runtime_sim PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
snake3_add_gtest(test_run_plan SOURCES test_run_plan.cpp
  LIBS snake3_app snake3_sim_bus LABELS integration)
target_compile_definitions(test_run_plan PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
snake3_add_gtest(test_faults_sim SOURCES test_faults_sim.cpp
  LIBS snake3_app snake3_sim_bus LABELS integration TIMEOUT 300)
target_compile_definitions(test_faults_sim PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
snake3_add_gtest(test_supervision_sim SOURCES test_supervision_sim.cpp
  LIBS snake3_app snake3_sim_bus LABELS integration TIMEOUT 300)
target_compile_definitions(test_supervision_sim PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
snake3_add_gtest(test_outputs_sim SOURCES test_outputs_sim.cpp
  LIBS snake3_app snake3_sim_bus LABELS integration TIMEOUT 300)
target_compile_definitions(test_outputs_sim PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The runtime on the simple backend with the body's inverse dynamics as the servos' load.
snake3_add_gtest(test_simple_loads_sim SOURCES test_simple_loads_sim.cpp
  LIBS snake3_app snake3_sim_bus LABELS integration TIMEOUT 300)
target_compile_definitions(test_simple_loads_sim PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The runtime on the physics-backed virtual bus (only with MuJoCo).
if(TARGET snake3_physics_bus)
  snake3_add_gtest(test_physics_run SOURCES test_physics_run.cpp
    LIBS snake3_app snake3_sim_bus LABELS integration TIMEOUT 300)
  target_compile_definitions(test_physics_run PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The real binaries as subprocesses, over a pty against dxl-sim.
snake3_add_gtest(test_cli_pty SOURCES test_cli_pty.cpp LABELS integration TIMEOUT 300)
target_compile_definitions(test_cli_pty PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SNAKE3_BIN="$<TARGET_FILE:snake3>" DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>"
  SNAKE3_TEST_PHYSICS=$<TARGET_EXISTS:snake3_physics_bus>)
add_dependencies(test_cli_pty snake3 dxl-sim)
snake3_add_gtest(test_runtime_pty SOURCES test_runtime_pty.cpp LABELS integration TIMEOUT 120
                 RUN_SERIAL)
target_compile_definitions(test_runtime_pty PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SNAKE3_BIN="$<TARGET_FILE:snake3>" DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>")
add_dependencies(test_runtime_pty snake3 dxl-sim)
snake3_add_benchmark(bench_tick SOURCES bench_tick.cpp LIBS snake3_app snake3_hal_linux)
if(TARGET bench_tick)
  target_include_directories(bench_tick PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
  target_compile_definitions(bench_tick PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>")
  add_dependencies(bench_tick dxl-sim)
endif()
# Ports snake3 must refuse (not a terminal, held by another snake3): the real binaries.
snake3_add_gtest(test_port_open SOURCES test_port_open.cpp LABELS integration TIMEOUT 300)
target_compile_definitions(test_port_open PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SNAKE3_BIN="$<TARGET_FILE:snake3>" DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>")
add_dependencies(test_port_open snake3 dxl-sim)
# The start-up log names the configuration sections that took the schema's defaults.
snake3_add_gtest(test_config_log SOURCES test_config_log.cpp LABELS integration TIMEOUT 120)
target_compile_definitions(test_config_log PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SNAKE3_BIN="$<TARGET_FILE:snake3>")
add_dependencies(test_config_log snake3)
# Start-up time and memory of a run against its length (the planner's bounded check).
snake3_add_benchmark(bench_startup SOURCES bench_startup.cpp LIBS snake3_app snake3_sim_bus)
if(TARGET bench_startup)
  target_include_directories(bench_startup PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
  target_compile_definitions(bench_startup PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The maintenance commands' logic against the in-process chain under reply loss.
snake3_add_gtest(test_maintenance_sim SOURCES test_maintenance_sim.cpp
  LIBS snake3_app snake3_sim_bus LABELS integration TIMEOUT 300)
# The init script in a temporary folder: pid file checks, one instance, the user it runs as.
add_test(NAME init_script COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_init_script.sh
  ${PROJECT_SOURCE_DIR}/firmware/deploy/S90snake3)
set_tests_properties(init_script PROPERTIES LABELS "unit" TIMEOUT 120)
# The operator console (SNAKE3_WITH_HTTP): its hand-offs, its request rules and API, the server
# in-process; and `snake3 run --http` driven over HTTP, and the page in headless Chromium.
snake3_add_gtest(test_console_link SOURCES test_console_link.cpp LIBS Threads::Threads
  LABELS unit)
target_include_directories(test_console_link PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
target_link_libraries(test_console_link PRIVATE snake3_gait snake3_dynamixel)
if(SNAKE3_WITH_HTTP)
  snake3_add_gtest(test_console_api SOURCES test_console_api.cpp LIBS snake3_app LABELS unit)
  target_compile_definitions(test_console_api PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  snake3_add_gtest(test_console_run SOURCES test_console_run.cpp
    LIBS PkgConfig::cpp_httplib nlohmann_json::nlohmann_json LABELS integration TIMEOUT 240)
  target_compile_definitions(test_console_run PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SNAKE3_BIN="$<TARGET_FILE:snake3>")
  add_dependencies(test_console_run snake3)
  # The page in headless Chromium against a running sim (skipped, exit 77, without Chromium);
  # host only: it drives the host's browser.
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND AND NOT CMAKE_CROSSCOMPILING)
    add_test(NAME console_browser
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_console_browser.py
              --snake3 $<TARGET_FILE:snake3> --config ${PROJECT_SOURCE_DIR}/configs/fum-snake3.yaml)
    set_tests_properties(console_browser PROPERTIES LABELS "integration;host-only" TIMEOUT 180
      SKIP_RETURN_CODE 77)
  endif()
  # The tick's cost with 5 clients streaming against none (docs/console.md).
  snake3_add_benchmark(bench_console SOURCES bench_console.cpp LIBS snake3_app snake3_sim_bus)
  if(TARGET bench_console)
    target_include_directories(bench_console PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
    target_compile_definitions(bench_console PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      DXL_SIM_BIN="$<TARGET_FILE:dxl-sim>")
    target_link_libraries(bench_console PRIVATE snake3_hal_linux)
    add_dependencies(bench_console dxl-sim)
  endif()
endif()
