#pragma once
// Temporary files of a test and reading a file whole, shared by the tests that write
// configurations, telemetry and child processes' output to files.
#include <errno.h>  // program_invocation_short_name (glibc)
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace snake3_test {

// A path in the temporary folder that is this test process's own: the program's name, its PID,
// then `name` (gtest runs each test in a process of its own, so parallel tests never meet).
inline std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / (std::string(program_invocation_short_name) +
                                                    "-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

// The whole file, or "" when it cannot be read.
inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace snake3_test
