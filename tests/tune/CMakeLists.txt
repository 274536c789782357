# tests/tune/: `snake3 tune` (docs/tuner.md) and what it writes.
# The YAML emitter of the configuration round-trips every shipped configuration (no MuJoCo).
snake3_add_gtest(test_config_emit SOURCES test_config_emit.cpp LIBS snake3_config LABELS unit)
target_compile_definitions(test_config_emit PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(NOT TARGET snake3_app)
  return()
endif()
# The command in-process (usage errors, determinism, exit 4, TUNED.yaml and its run). Where
# MuJoCo or NLopt is missing, only the test that the command says it needs them is compiled.
snake3_add_gtest(test_tune_cli SOURCES test_tune_cli.cpp LIBS snake3_app LABELS integration
  TIMEOUT 300)
target_compile_definitions(test_tune_cli PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SNAKE3_BIN="$<TARGET_FILE:snake3>")
# Evaluations per second on 1 and 2 jobs.
snake3_add_benchmark(bench_tune SOURCES bench_tune.cpp LIBS snake3_app)
if(TARGET bench_tune)
  target_compile_definitions(bench_tune PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
