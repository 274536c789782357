// The physics backend behind the virtual bus (physics_load_model.hpp): the project's own AX-12
// driver sends goals over the virtual wire, the MuJoCo body moves, and present position and load
// come back from the physics; a gait beyond 1.5 N·m trips the servos' own Overload alarm.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "fum_body.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/physics/physics_load_model.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim::physics {
namespace {

using namespace fum_body;  // kLinks, kLinkLength, kLinkMass, the gaits

// The project's driver on the physics-backed virtual bus: servos 1-8 moved by the MuJoCo body,
// the port open and every torque on (`ok()`: all of that succeeded, each failure reported).
struct WireRig {
  VirtualBus vb{chain()};
  std::unique_ptr<PhysicsLoadModel> model;
  hal::NoDirectionPin pin;
  dxl::Bus bus{vb.port(), vb.clock(), pin};
  gait::Trajectory traj;
  gait::JointSample js;
  std::array<std::array<std::uint8_t, 2>, 8> data{};
  std::array<dxl::SyncEntry, 8> entries{};

  explicit WireRig(const gait::GaitParams& g)
      : traj(gait::RobotParams::uniform_rods(kLinks, kLinkLength, kLinkMass), g) {
    std::vector<JointServo> servos;
    for (int id = 1; id <= 8; ++id) servos.push_back({static_cast<std::uint8_t>(id), 0, 1});
    auto created = PhysicsLoadModel::create(uniform_body(kLinks, kLinkLength, kLinkMass),
                                            WorldParams{}, MotorParams{}, servos, vb.chain());
    EXPECT_TRUE(created.has_value());
    if (!created) return;
    model = std::move(created).value();
    vb.set_load_model(model.get());
    const bool opened = vb.port().open("sim:", 1'000'000).has_value();
    EXPECT_TRUE(opened);
    ok_ = opened;
    const std::array<std::uint8_t, 1> on{1};
    for (std::uint8_t id = 1; id <= 8; ++id) {
      const bool on_written = bus.write(id, 24, on).has_value();
      EXPECT_TRUE(on_written) << "torque on, servo " << int{id};
      ok_ = ok_ && on_written;
    }
  }
  WireRig(const WireRig&) = delete;
  WireRig& operator=(const WireRig&) = delete;
  ~WireRig() { vb.set_load_model(nullptr); }

  [[nodiscard]] bool ok() const { return ok_; }
  PhysicsLoadModel& m() { return *model; }

  // The trajectory's goals at gait time t, one SYNC_WRITE to all eight; whether it went out.
  bool send_goals(double t) {
    traj.sample(t, js);
    for (std::size_t j = 0; j < 8; ++j) {
      const auto u = static_cast<std::uint16_t>(std::lround(512.0 + js.phi_rad[j] / kRadPerUnit));
      data[j] = {static_cast<std::uint8_t>(u & 0xFF), static_cast<std::uint8_t>(u >> 8)};
      entries[j] = {static_cast<std::uint8_t>(j + 1), data[j]};
    }
    return bus.sync_write(30, 2, entries).has_value();
  }

 private:
  bool ok_ = false;
  static ChainConfig chain() {
    ChainConfig cfg = ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
    cfg.servo_options.external_motion = true;
    return cfg;
  }
};

struct BusRun {
  std::vector<double> com_x;
  std::vector<int> present_units;  // servo 4 (joint 4), read over the wire every tick
  std::vector<double> physics_units;
  bool overload_seen = false;
  bool torque_cut = false;
};

BusRun crawl_over_the_wire(const gait::GaitParams& g, double seconds) {
  WireRig rig(g);
  BusRun r;
  if (rig.model == nullptr) return r;
  PhysicsLoadModel& m = rig.m();
  const hal::Nanos tick = std::chrono::milliseconds(10);
  hal::Nanos t = rig.vb.clock().now();
  for (int k = 0; k * 0.01 < seconds; ++k) {
    EXPECT_TRUE(rig.send_goals(k * 0.01));
    std::array<std::uint8_t, 6> present{};  // position, speed, load
    auto reply = rig.bus.read(4, 36, present);
    EXPECT_TRUE(reply.has_value());
    if (reply) r.overload_seen = r.overload_seen || reply.value().error.overload();
    r.present_units.push_back(present[0] | (present[1] << 8));
    r.physics_units.push_back(512.0 + m.world().joint(3).angle_rad / kRadPerUnit);
    r.com_x.push_back(m.com().x);
    t += tick;
    rig.vb.clock().sleep_until(t);
  }
  for (std::uint8_t id = 1; id <= 8; ++id) {
    Ax12Servo* s = rig.vb.servo(id);
    r.torque_cut = r.torque_cut || (s != nullptr && !s->torque_on());
  }
  return r;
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

// Every joint's Present Speed over the wire, read one servo after another as the firmware's
// tick does: the reads land at every phase of the physics step (0.5 ms), and each servo's speed
// must follow its joint's motion, not read 0 when its read came right after the previous one.
TEST(PhysicsBus, EveryJointsPresentSpeedFollowsTheMotion) {
  WireRig rig(fum_gait());
  ASSERT_TRUE(rig.ok());
  PhysicsLoadModel& m = rig.m();
  auto& vb = rig.vb;
  auto& bus = rig.bus;
  std::array<int, 8> moving{}, zero{}, agree{};
  hal::Nanos t = vb.clock().now();
  for (int k = 0; k * 0.01 < 4.0; ++k) {
    ASSERT_TRUE(rig.send_goals(k * 0.01));
    for (std::uint8_t id = 1; id <= 8; ++id) {
      // A pause of 0..0.43 ms before each read, different every read, so that the reads fall at
      // every phase of the 0.5 ms physics step (as the firmware's do, whose gaps vary).
      const auto pause = std::chrono::microseconds((37 * (k * 8 + id)) % 433);
      vb.clock().sleep_until(vb.clock().now() + pause);
      std::array<std::uint8_t, 6> present{};  // position, speed, load: the tick's read
      ASSERT_TRUE(bus.read(id, 36, present).has_value());
      const int raw = present[2] | (present[3] << 8);
      const double speed_units = (raw & 0x3FF) * ((raw & 0x400) != 0 ? -1.0 : 1.0);
      // Present Speed counts 0.111 rpm a unit; the joint's physical speed in the same unit.
      const double truth = m.world().joint(id - 1).speed_radps * 60.0 / (2.0 * M_PI) / 0.111;
      if (k < 250 || std::fabs(truth) < 20.0) continue;  // after the ramp, clearly moving
      const auto j = static_cast<std::size_t>(id - 1);
      ++moving[j];
      if (raw == 0) ++zero[j];
      if (speed_units * truth > 0.0 && std::fabs(speed_units - truth) < 0.5 * std::fabs(truth)) {
        ++agree[j];
      }
    }
    t += std::chrono::milliseconds(10);
    vb.clock().sleep_until(t);
  }
  for (std::size_t j = 0; j < 8; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    ASSERT_GT(moving[j], 20);  // the gait moves every joint
    EXPECT_EQ(zero[j], 0);
    EXPECT_GT(agree[j], 0.9 * moving[j]);  // sign and size within half of the physics' speed
  }
}

TEST(PhysicsBus, TheSameRunTwiceGivesTheSameTelemetry) {
  const BusRun a = crawl_over_the_wire(fum_gait(), 3.0);
  const BusRun b = crawl_over_the_wire(fum_gait(), 3.0);
  EXPECT_EQ(a.com_x, b.com_x);
  EXPECT_EQ(a.present_units, b.present_units);
}

TEST(PhysicsBus, AGaitBeyondTheTorqueLimitTripsTheServosOverloadAlarm) {
  const BusRun r = crawl_over_the_wire(beyond_torque_gait(), 8.0);
  // Alarm Shutdown (default: overload) cuts the torque of the servo that could not hold.
  EXPECT_TRUE(r.torque_cut);
}

}  // namespace
}  // namespace snake3::sim::physics
