# snake3_hal: the interfaces (header-only, no dependencies) ...
add_library(snake3_hal INTERFACE)
target_include_directories(snake3_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(snake3_hal INTERFACE cxx_std_20)

# ... and snake3_hal_linux: their Linux implementations (libserial TTY, CLOCK_MONOTONIC, GPIO).
# Only firmware/ (and tests) link the backend; drivers and sim_bus see the interfaces only.
file(GLOB SNAKE3_HAL_LINUX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/linux/*.cpp)
if(SNAKE3_HAL_LINUX_SOURCES)
  add_library(snake3_hal_linux STATIC ${SNAKE3_HAL_LINUX_SOURCES})
  target_include_directories(snake3_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(snake3_hal_linux PUBLIC snake3_hal PRIVATE PkgConfig::libserial Threads::Threads)
  snake3_target_defaults(snake3_hal_linux)
endif()
