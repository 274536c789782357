# tests/physics/: the MuJoCo model and the AX-12 law behind the physics backend.
# Only when snake3_physics exists (libmujoco-dev installed).
if(NOT TARGET snake3_physics)
  return()
endif()

snake3_add_gtest(test_physics_servo_model SOURCES test_servo_model.cpp
  LIBS snake3_physics LABELS unit)
snake3_add_gtest(test_physics_model SOURCES test_model.cpp
  LIBS snake3_physics LABELS unit)
if(TARGET snake3_gait)
  snake3_add_gtest(test_physics_world SOURCES test_world.cpp
    LIBS snake3_physics snake3_gait LABELS integration)
endif()
if(TARGET snake3_physics_bus AND TARGET snake3_gait AND TARGET snake3_dynamixel)
  snake3_add_gtest(test_physics_bus SOURCES test_physics_bus.cpp
    LIBS snake3_physics_bus snake3_gait snake3_dynamixel LABELS integration)
endif()
if(TARGET snake3_physics_bus AND TARGET snake3_gait AND TARGET snake3_dynamixel)
  snake3_add_benchmark(bench_physics SOURCES bench_physics.cpp
    LIBS snake3_physics_bus snake3_gait snake3_dynamixel)
  # With the firmware in the loop (snake3 run --sim in-process) when the app is built too.
  if(TARGET bench_physics AND TARGET snake3_app)
    target_link_libraries(bench_physics PRIVATE snake3_app)
    target_compile_definitions(bench_physics PRIVATE SNAKE3_BENCH_FIRMWARE=1
      SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()
# snake3-physics's command line (the program exists with MuJoCo and cairo).
if(TARGET snake3-physics)
  snake3_add_gtest(test_physics_cli SOURCES test_physics_cli.cpp LABELS integration)
  target_compile_definitions(test_physics_cli PRIVATE SNAKE3_PHYSICS_BIN="$<TARGET_FILE:snake3-physics>"
    SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_physics_cli snake3-physics)
endif()
