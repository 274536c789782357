#pragma once
// `snake3 run --sim` in-process: the connection Connection::from_flags builds for a configuration
// (the backend its sim.backend names) and the firmware's Robot on it, unchanged, run through
// Robot::run()'s steps keeping a start-up refusal's message.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>

#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "sim_fixture.hpp"

namespace snake3::app::testing {

struct ConnectionRun {
  int exit_code = -1;
  RunSummary summary;
  std::string startup_error;
};

// `before(conn, opt)` sees the connection before the Robot is built: it may check it and amend
// the run's options, and returns false for no run; `after(conn)` sees it once the run has ended.
template <typename Before, typename After>
ConnectionRun run_on_connection(const config::Config& cfg, RunOptions opt, Before before,
                                After after) {
  ConnectionFlags flags;
  flags.sim = true;
  std::string error;
  int code = 0;
  auto conn = Connection::from_flags(flags, cfg, error, code);
  ConnectionRun r;
  if (!conn) {
    ADD_FAILURE() << "connection: " << error;
    return r;
  }
  if (!before(*conn, opt)) return r;
  opt.port_path = conn->path();
  Robot robot(conn->port(), conn->clock(), conn->pin(), cfg, opt);
  r.exit_code = run_steps(robot, r.startup_error);
  r.summary = robot.summary();
  after(*conn);
  return r;
}

// The AX-12's Overload bit of the error byte (docs/protocol.md, "Error byte").
inline constexpr std::uint8_t kOverloadBit = 0x20;

// A run of `duration_s` that the overload fault rules stopped: exit 3, the servo's own Overload
// alarm (its error byte) or the monitor's measured-load rule, never a range, a bus or a deadline
// fault, on one of the `joints` joints, mid-gait. Call it through ASSERT_NO_FATAL_FAILURE.
inline void expect_overload_stop(const ConnectionRun& r, double duration_s, int joints) {
  ASSERT_EQ(r.exit_code, kExitFault) << "outcome: " << r.summary.outcome;
  const Fault& f = r.summary.fault;
  const bool servo_overload =
      f.kind == FaultKind::kServoError && (f.error_bits & kOverloadBit) != 0;
  EXPECT_TRUE(servo_overload || f.kind == FaultKind::kOverload) << r.summary.fault_text;
  EXPECT_NE(r.summary.fault_text.find("overload"), std::string::npos) << r.summary.fault_text;
  ASSERT_GE(f.joint, 1);
  ASSERT_LE(f.joint, joints);
  EXPECT_LT(r.summary.gait_time_s, duration_s);
}

// The telemetry `csv` shows the Overload bit in the faulted servo's error byte (unless the
// monitor's measured-load rule stopped the run). Call it through ASSERT_NO_FATAL_FAILURE.
inline void expect_overload_in_telemetry(const std::string& csv, const Fault& f) {
  const Csv c = read_csv(csv);
  ASSERT_FALSE(c.rows.empty());
  const std::size_t err = c.col("err" + std::to_string(f.joint));
  bool overload_in_telemetry = false;
  for (const auto& row : c.rows) {
    overload_in_telemetry =
        overload_in_telemetry || (!row[err].empty() && (std::stoi(row[err]) & kOverloadBit) != 0);
  }
  EXPECT_TRUE(overload_in_telemetry || f.kind == FaultKind::kOverload);
}

}  // namespace snake3::app::testing
