# tests/sim_bus: the virtual AX-12 chain (unit), its transports (integration), conformance.
snake3_add_gtest(test_sim_packet SOURCES test_packet.cpp LIBS snake3_sim_bus LABELS unit)
snake3_add_gtest(test_sim_vectors SOURCES test_vectors.cpp LIBS snake3_sim_bus LABELS unit conformance)
snake3_add_gtest(test_ax12_servo SOURCES test_ax12_servo.cpp LIBS snake3_sim_bus LABELS unit)
if(TARGET dxl-sim)
  snake3_add_gtest(test_dxl_sim SOURCES test_dxl_sim.cpp LIBS snake3_sim_bus LABELS integration)
  target_compile_definitions(test_dxl_sim PRIVATE DXL_SIM_PATH="$<TARGET_FILE:dxl-sim>")
  add_dependencies(test_dxl_sim dxl-sim)
endif()
snake3_add_gtest(test_virtual_bus SOURCES test_virtual_bus.cpp LIBS snake3_sim_bus LABELS unit)
snake3_add_gtest(test_chain_config SOURCES test_chain_config.cpp LIBS snake3_sim_bus LABELS unit)
# The simple backend's body (the planner's inverse dynamics as the chain's load model).
snake3_add_gtest(test_dynamics_load_model SOURCES test_dynamics_load_model.cpp
                 LIBS snake3_sim_dynamics_config LABELS unit)
target_compile_definitions(test_dynamics_load_model PRIVATE SNAKE3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Against the driver (tests/dynamixel is added before this folder).
if(TARGET snake3_conformance AND TARGET dxl-sim)
  snake3_add_gtest(test_conformance_sim SOURCES test_conformance_sim.cpp
                   LIBS snake3_sim_bus snake3_conformance LABELS conformance)
  target_compile_definitions(test_conformance_sim PRIVATE DXL_SIM_PATH="$<TARGET_FILE:dxl-sim>")
  add_dependencies(test_conformance_sim dxl-sim)
endif()
if(TARGET snake3_dynamixel)
  snake3_add_gtest(test_bus_on_chain SOURCES test_bus_on_chain.cpp
                   LIBS snake3_sim_bus snake3_dynamixel LABELS integration)
endif()
if(TARGET snake3_dynamixel)
  snake3_add_benchmark(bench_virtual_bus SOURCES bench_virtual_bus.cpp
                       LIBS snake3_sim_bus snake3_dynamixel)
endif()
if(TARGET dxl-sim AND TARGET bench_virtual_bus)
  snake3_add_benchmark(bench_dxl_sim_rtt SOURCES bench_dxl_sim_rtt.cpp LIBS snake3_sim_bus)
  target_compile_definitions(bench_dxl_sim_rtt PRIVATE DXL_SIM_PATH="$<TARGET_FILE:dxl-sim>")
  add_dependencies(bench_dxl_sim_rtt dxl-sim)
endif()
