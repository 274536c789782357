#pragma once
// Shared by the in-process integration tests: the FUM Snake-3 configuration with overrides, and
// a Robot on a sim::VirtualBus (SimClock: deterministic, faster than real time).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "run/runtime.hpp"
#include "snake3/config/config.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::app::testing {

inline config::Config fum_config(std::vector<std::string> overrides = {}) {
  auto r =
      config::load_config(std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml", overrides);
  EXPECT_TRUE(r) << (r ? "" : r.error().describe());
  return r ? std::move(r).value() : config::Config{};
}

inline sim::ChainConfig chain_1_to_8() {
  return sim::ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
}

inline std::string temp_csv(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "-" + std::to_string(::getpid()) + ".csv"))
      .string();
}

inline RunOptions sim_options(double duration_s, std::string telemetry = "") {
  RunOptions o;
  o.duration_s = duration_s;
  o.telemetry_path = std::move(telemetry);
  o.lossless_telemetry = true;
  o.realtime_priority = false;
  o.status_line = false;
  o.handle_signals = false;
  return o;
}

// Telemetry CSV: header names and rows of fields ("" = empty).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] std::size_t col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

inline std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      f.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

inline Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  std::string line;
  if (std::getline(in, line)) c.header = split_csv(line);
  while (std::getline(in, line)) c.rows.push_back(split_csv(line));
  return c;
}

// Robot::run()'s steps (open, configure, plan, activate, loop, finish), keeping a start-up
// refusal's message in `startup_error`; the exit code.
inline int run_steps(Robot& robot, std::string& startup_error) {
  int exit_code = -1;
  auto step = [&](StartupStatus st) {
    if (!st) {
      startup_error = st.error().message;
      exit_code = st.error().exit_code;
    }
    return static_cast<bool>(st);
  };
  if (step(robot.open_and_check()) && step(robot.configure_servos()) && step(robot.plan_gait()) &&
      step(robot.activate()) && step(robot.begin_loop())) {
    while (robot.tick()) {
    }
    exit_code = robot.finish();
  }
  return exit_code;
}

// Robot::run()'s start-up steps up to the first tick (open, configure, plan, activate, begin the
// loop), each asserted: call it through ASSERT_NO_FATAL_FAILURE.
inline void start_loop(Robot& robot) {
  ASSERT_TRUE(robot.open_and_check());
  ASSERT_TRUE(robot.configure_servos());
  ASSERT_TRUE(robot.plan_gait());
  ASSERT_TRUE(robot.activate());
  ASSERT_TRUE(robot.begin_loop());
}

}  // namespace snake3::app::testing
