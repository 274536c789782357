// The physics backend behind the virtual bus (physics_load_model.hpp): the project's own AX-12
// driver sends goals over the virtual wire, the MuJoCo body moves, and present position and load
// come back from the physics; a gait beyond 1.5 N·m trips the servos' own Overload alarm.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "snake3/dxl/bus.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/physics/physics_load_model.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim::physics {
namespace {

constexpr int kLinks = 9;
constexpr double kLinkLength = 0.0744444444;
constexpr double kLinkMass = 0.155555556;

struct BusRun {
  std::vector<double> com_x;
  std::vector<int> present_units;  // servo 4 (joint 4), read over the wire every tick
  std::vector<double> physics_units;
  bool overload_seen = false;
  bool torque_cut = false;
};

BusRun crawl_over_the_wire(const gait::GaitParams& g, double seconds) {
  ChainConfig cfg = ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
  cfg.servo_options.external_motion = true;
  VirtualBus vb(cfg);
  std::vector<JointServo> servos;
  for (int id = 1; id <= 8; ++id) servos.push_back({static_cast<std::uint8_t>(id), 0, 1});
  auto model = PhysicsLoadModel::create(uniform_body(kLinks, kLinkLength, kLinkMass), WorldParams{},
                                        MotorParams{}, servos, vb.chain());
  EXPECT_TRUE(model.has_value());
  PhysicsLoadModel& m = *model.value();
  vb.set_load_model(&m);
  EXPECT_TRUE(vb.port().open("sim:", 1'000'000).has_value());
  hal::NoDirectionPin pin;
  dxl::Bus bus(vb.port(), vb.clock(), pin);
  const gait::Trajectory traj(gait::RobotParams::uniform_rods(kLinks, kLinkLength, kLinkMass), g);
  gait::JointSample js;
  std::array<std::array<std::uint8_t, 2>, 8> data{};
  std::array<dxl::SyncEntry, 8> entries{};
  const std::array<std::uint8_t, 1> on{1};
  for (std::uint8_t id = 1; id <= 8; ++id) EXPECT_TRUE(bus.write(id, 24, on).has_value());
  BusRun r;
  const hal::Nanos tick = std::chrono::milliseconds(10);
  hal::Nanos t = vb.clock().now();
  for (int k = 0; k * 0.01 < seconds; ++k) {
    traj.sample(k * 0.01, js);
    for (std::size_t j = 0; j < 8; ++j) {
      const auto u = static_cast<std::uint16_t>(std::lround(512.0 + js.phi_rad[j] / kRadPerUnit));
      data[j] = {static_cast<std::uint8_t>(u & 0xFF), static_cast<std::uint8_t>(u >> 8)};
      entries[j] = {static_cast<std::uint8_t>(j + 1), data[j]};
    }
    EXPECT_TRUE(bus.sync_write(30, 2, entries).has_value());
    std::array<std::uint8_t, 6> present{};  // position, speed, load
    auto reply = bus.read(4, 36, present);
    EXPECT_TRUE(reply.has_value());
    if (reply) r.overload_seen = r.overload_seen || reply.value().error.overload();
    r.present_units.push_back(present[0] | (present[1] << 8));
    r.physics_units.push_back(512.0 + m.world().joint(3).angle_rad / kRadPerUnit);
    r.com_x.push_back(m.com().x);
    t += tick;
    vb.clock().sleep_until(t);
  }
  for (std::uint8_t id = 1; id <= 8; ++id) {
    Ax12Servo* s = vb.servo(id);
    r.torque_cut = r.torque_cut || (s != nullptr && !s->torque_on());
  }
  vb.set_load_model(nullptr);
  return r;
}

gait::GaitParams fum_gait() {
  gait::GaitParams g;
  g.alpha_rad = 0.5236;
  g.kn = 2.0;
  g.duration_s = 0.0;
  g.wave_speed_mps = 0.05;
  g.ramp_s = 2.0;
  return g;
}

TEST(PhysicsBus, GoalsOverTheWireCrawlTheBodyHeadFirst) {
  const BusRun r = crawl_over_the_wire(fum_gait(), 10.0);
  EXPECT_GT(r.com_x.back() - r.com_x[200], 0.04);
  EXPECT_FALSE(r.overload_seen);
}

TEST(PhysicsBus, PresentPositionComesFromThePhysics) {
  const BusRun r = crawl_over_the_wire(fum_gait(), 4.0);
  double worst = 0.0, excursion = 0.0;
  for (std::size_t k = 1; k < r.present_units.size(); ++k) {
    // The read is answered within a millisecond of the physics sample: a unit or two apart.
    worst = std::max(worst, std::fabs(r.present_units[k] - r.physics_units[k]));
    excursion = std::max(excursion, std::fabs(r.present_units[k] - 512.0));
  }
  EXPECT_LT(worst, 3.0);
  EXPECT_GT(excursion, 40.0);  // it did move (the gait swings joint 4 by ~±38°)
}

TEST(PhysicsBus, TheSameRunTwiceGivesTheSameTelemetry) {
  const BusRun a = crawl_over_the_wire(fum_gait(), 3.0);
  const BusRun b = crawl_over_the_wire(fum_gait(), 3.0);
  EXPECT_EQ(a.com_x, b.com_x);
  EXPECT_EQ(a.present_units, b.present_units);
}

TEST(PhysicsBus, AGaitBeyondTheTorqueLimitTripsTheServosOverloadAlarm) {
  gait::GaitParams g = fum_gait();
  g.kn = 1.0;
  g.alpha_rad = 1.4;
  const BusRun r = crawl_over_the_wire(g, 8.0);
  // Alarm Shutdown (default: overload) cuts the torque of the servo that could not hold.
  EXPECT_TRUE(r.torque_cut);
}

}  // namespace
}  // namespace snake3::sim::physics
