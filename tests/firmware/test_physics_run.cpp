// The firmware runtime on the physics-backed virtual bus, in-process: the connection
// `snake3 run --sim` builds for sim.backend: physics, the Robot of the firmware, unchanged. The
// telemetry carries the body's CoM path (com_x_m, com_z_m after late_us) and it moves head first
// (+x); the same run twice gives the same telemetry; a gait the planner refuses for torque, run
// with the check skipped, makes the virtual AX-12s saturate and raise Overload, and the firmware
// stops by its fault rules with exit 3. The simple backend's telemetry has no CoM columns.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "run/physics_run.hpp"
#include "sim_connection.hpp"
#include "sim_fixture.hpp"
#include "snake3/physics/physics_load_model.hpp"

namespace snake3::app {
namespace {

using namespace testing;  // sim_fixture.hpp, sim_connection.hpp

constexpr int kJoints = 8;

// A run and the model's own CoM, before and after it.
struct PhysicsRun : testing::ConnectionRun {
  double start_com_x = 0, end_com_x = 0;
};

// The connection of `snake3 run --sim` for `cfg` (sim.backend: physics), the Robot on it.
PhysicsRun run_on_physics(const config::Config& cfg, RunOptions opt) {
  PhysicsRun r;
  static_cast<testing::ConnectionRun&>(r) = testing::run_on_connection(
      cfg, std::move(opt),
      [&](Connection& conn, RunOptions& o) {
        EXPECT_NE(conn.physics(), nullptr) << "sim.backend: physics gave no physics";
        if (conn.physics() == nullptr) return false;
        r.start_com_x = conn.physics()->com().x;
        o.telemetry_extra = physics_telemetry(conn);
        return true;
      },
      [&](Connection& conn) { r.end_com_x = conn.physics()->com().x; });
  return r;
}

double num(const std::string& field) {
  return field.empty() ? std::nan("") : std::stod(field);
}

// The CoM column's value at the first row at or after gait time t.
double com_x_at(const Csv& c, double t) {
  const std::size_t ct = c.col("t"), cx = c.col("com_x_m");
  for (const auto& row : c.rows) {
    if (num(row[ct]) >= t - 1e-9) return num(row[cx]);
  }
  return std::nan("");
}

TEST(PhysicsRun, TheTelemetryCarriesTheCoMPathAndItMovesHeadFirst) {
  const auto csv = temp_csv("physics-com");
  const auto cfg = fum_config({"sim.backend=physics"});
  const PhysicsRun r = run_on_physics(cfg, sim_options(8.0, csv));
  ASSERT_EQ(r.exit_code, kExitOk) << r.summary.fault_text;
  const Csv c = read_csv(csv);
  // Every column of the simple backend first, in its order; the CoM columns appended at the end.
  const auto simple = testing::split_csv(TelemetryWriter::header(kJoints));
  ASSERT_EQ(c.header.size(), simple.size() + 2);
  for (std::size_t i = 0; i < simple.size(); ++i) EXPECT_EQ(c.header[i], simple[i]) << i;
  EXPECT_EQ(c.header[simple.size()], "com_x_m");
  EXPECT_EQ(c.header[simple.size() + 1], "com_z_m");
  ASSERT_GT(c.rows.size(), 800U);  // 8 s of gait at 100 Hz, after the approach

  const std::size_t cx = c.col("com_x_m"), cz = c.col("com_z_m");
  for (const auto& row : c.rows) {
    ASSERT_EQ(row.size(), c.header.size());
    ASSERT_TRUE(std::isfinite(num(row[cx])) && std::isfinite(num(row[cz])));
    // The CoM of a body lying on the floor: between the axis line's height and the link tops.
    EXPECT_GT(num(row[cz]), 0.0);
    EXPECT_LT(num(row[cz]), 0.1);
  }
  // The path is the model's: its first row is where the body started (it lay still during
  // the approach; CoM to well under a millimetre), its last where it ended.
  EXPECT_NEAR(num(c.rows.front()[cx]), r.start_com_x, 1e-3);
  EXPECT_NEAR(num(c.rows.back()[cx]), r.end_com_x, 1e-6);
  // Head first (+x), and steadily: after the 2 s amplitude ramp every further 2 s gains ground
  // (the wave period of the shipped gait is 6.7 s; the CoM rocks within a period, hence 2 s).
  const double x2 = com_x_at(c, 2.0), x4 = com_x_at(c, 4.0), x6 = com_x_at(c, 6.0);
  const double x8 = num(c.rows.back()[cx]);
  EXPECT_GT(x4, x2);
  EXPECT_GT(x6, x4);
  EXPECT_GT(x8, x6);
  EXPECT_GT(x8 - num(c.rows.front()[cx]), 0.04) << "8 s at ~14 mm/s cruise";
  std::filesystem::remove(csv);
}

TEST(PhysicsRun, TheSameRunTwiceGivesTheSameTelemetry) {
  const auto cfg = fum_config({"sim.backend=physics"});
  const auto a = temp_csv("physics-det-a"), b = temp_csv("physics-det-b");
  const PhysicsRun ra = run_on_physics(cfg, sim_options(4.0, a));
  const PhysicsRun rb = run_on_physics(cfg, sim_options(4.0, b));
  ASSERT_EQ(ra.exit_code, kExitOk);
  ASSERT_EQ(rb.exit_code, kExitOk);
  const Csv ca = read_csv(a), cb = read_csv(b);
  ASSERT_EQ(ca.header, cb.header);
  ASSERT_EQ(ca.rows.size(), cb.rows.size());
  ASSERT_GT(ca.rows.size(), 400U);
  // tick_us and late_us are measured on the run's clock (simulated here, so they agree too),
  // but they are timing, not the robot's state: left out as for any wall-clock run.
  const std::size_t tick = ca.col("tick_us"), late = ca.col("late_us");
  for (std::size_t k = 0; k < ca.rows.size(); ++k) {
    for (std::size_t i = 0; i < ca.header.size(); ++i) {
      if (i == tick || i == late) continue;
      ASSERT_EQ(ca.rows[k][i], cb.rows[k][i]) << "row " << k << " column " << ca.header[i];
    }
  }
  EXPECT_EQ(ra.end_com_x, rb.end_com_x);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// Gaits the planner refuses, inside the joint range, that need more than 1.5 N·m in the physics:
//  - the FUM Snake-3 at K_n = 1, alpha = 1.4 rad (peak bend ~55° of the ±62.5°): refused for
//    static stability (one wave on the body: the CoM leaves its supports); the tipped body then
//    bridges on a few links and a middle servo cannot hold it;
//  - the same robot with 0.6 kg links (a payload) at its own gait: refused for torque (the
//    Lagrange model needs ~4 N·m), and the physics needs more than 1.5 N·m within a second.
struct RefusedGait {
  const char* name;
  std::vector<std::string> overrides;
  const char* refusal;  // in the planner's message
};

class OverloadOnPhysics : public ::testing::TestWithParam<RefusedGait> {};

TEST_P(OverloadOnPhysics, AGaitThePlannerRefusesOverloadsTheVirtualServosAndStopsWithExit3) {
  auto overrides = GetParam().overrides;
  overrides.emplace_back("sim.backend=physics");
  const auto cfg = fum_config(overrides);
  {
    // With the check: refused before anything moves.
    const PhysicsRun refused = run_on_physics(cfg, sim_options(8.0));
    EXPECT_EQ(refused.exit_code, kExitRefused);
    EXPECT_NE(refused.startup_error.find(GetParam().refusal), std::string::npos)
        << refused.startup_error;
    EXPECT_EQ(refused.summary.ticks, 0);
  }
  const auto csv = temp_csv(std::string("physics-overload-") + GetParam().name);
  RunOptions opt = sim_options(8.0, csv);
  opt.plan_check = false;
  const PhysicsRun r = run_on_physics(cfg, opt);
  // Stopped mid-gait by the overload fault rules.
  ASSERT_NO_FATAL_FAILURE(testing::expect_overload_stop(r, 8.0, kJoints));
  const Fault& f = r.summary.fault;
  EXPECT_EQ(r.summary.goals_refused, 0);
  // The faulted servo's measured load came near the torque limit: the alarm fires on the first
  // motion piece past it, the reads sample it every 10 ms.
  const auto j = static_cast<std::size_t>(f.joint - 1);
  EXPECT_GT(r.summary.joints[j].peak_load_nm, 0.9 * 1.5) << "joint " << f.joint;
  ASSERT_NO_FATAL_FAILURE(testing::expect_overload_in_telemetry(csv, f));
  std::filesystem::remove(csv);
}

INSTANTIATE_TEST_SUITE_P(
    PhysicsRun, OverloadOnPhysics,
    ::testing::Values(
        RefusedGait{"OneWaveWideWinding", {"gait.kn=1", "gait.alpha=1.4"}, "stability"},
        RefusedGait{"HeavyLinks", {"robot.link_mass=0.6"}, "N·m"}),
    [](const ::testing::TestParamInfo<RefusedGait>& i) { return std::string(i.param.name); });

TEST(PhysicsRun, TheSimpleBackendHasNoCoMColumns) {
  ConnectionFlags flags;
  flags.sim = true;
  const auto cfg = fum_config();
  std::string error;
  int code = 0;
  auto conn = Connection::from_flags(flags, cfg, error, code);
  ASSERT_TRUE(conn) << error;
  EXPECT_EQ(conn->physics(), nullptr);
  EXPECT_TRUE(physics_telemetry(*conn).empty());
  EXPECT_EQ(physics_summary(*conn), "");
  const auto csv = temp_csv("simple-no-com");
  RunOptions opt = sim_options(4.0, csv);
  opt.telemetry_extra = physics_telemetry(*conn);
  Robot robot(conn->port(), conn->clock(), conn->pin(), cfg, opt);
  ASSERT_EQ(robot.run(), kExitOk);
  const Csv c = read_csv(csv);
  EXPECT_EQ(c.header, testing::split_csv(TelemetryWriter::header(kJoints)));
  std::filesystem::remove(csv);
}

}  // namespace
}  // namespace snake3::app
