# yaml-cpp-lite: snake3's own replacement of yaml-cpp for the static ARMv4T build (Debian 12
# serves no yaml-cpp source). Installs libyaml-cpp.a, <yaml-cpp/yaml.h> and a CMake package
# "yaml-cpp" with the target yaml-cpp, as Debian's yaml-cpp 0.7 package names them.
cmake_minimum_required(VERSION 3.25)
project(yaml-cpp-lite VERSION 0.7.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_library(yaml-cpp STATIC src/yaml.cpp)
target_include_directories(yaml-cpp PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                            $<INSTALL_INTERFACE:include>)
target_compile_options(yaml-cpp PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
install(TARGETS yaml-cpp EXPORT yaml-cpp-targets ARCHIVE DESTINATION lib)
install(DIRECTORY include/yaml-cpp DESTINATION include)
install(EXPORT yaml-cpp-targets DESTINATION lib/cmake/yaml-cpp FILE yaml-cpp-config.cmake)
include(CMakePackageConfigHelpers)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/yaml-cpp-config-version.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/yaml-cpp-config-version.cmake
        DESTINATION lib/cmake/yaml-cpp)

option(YAML_LITE_TESTS "Build the yaml-cpp-lite tests (needs GTest)" OFF)
if(YAML_LITE_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(test_yaml_lite test/test_yaml_lite.cpp)
  target_link_libraries(test_yaml_lite PRIVATE yaml-cpp GTest::gtest_main)
  add_test(NAME test_yaml_lite COMMAND test_yaml_lite)
endif()
