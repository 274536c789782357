snake3_add_gtest(test_cli SOURCES test_cli.cpp LIBS snake3_app LABELS unit)
# Firmware runtime (issue 5). The pure units compile their one source straight in, so their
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
snake3_add_gtest(test_plan_report SOURCES test_plan_report.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan_report.cpp LIBS snake3_config snake3_gait fmt::fmt LABELS unit)
snake3_add_gtest(test_plan_plot SOURCES test_plan_plot.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plot_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan_report.cpp LIBS snake3_config snake3_plot snake3_gait fmt::fmt LABELS unit ENVIRONMENT LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/test_plan_lsan.supp)
snake3_add_gtest(test_plan_cli SOURCES test_plan_cli.cpp ${PROJECT_SOURCE_DIR}/firmware/src/cmd_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plot_plan.cpp ${PROJECT_SOURCE_DIR}/firmware/src/plan_report.cpp ${PROJECT_SOURCE_DIR}/firmware/src/cli.cpp ${PROJECT_SOURCE_DIR}/firmware/src/command.cpp LIBS snake3_config snake3_plot snake3_gait fmt::fmt LABELS integration ENVIRONMENT LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/test_plan_lsan.supp)
