// DynamicsLoadModel: the simple backend's servos carry the planner's inverse dynamics of the body
// at the chain's present state, with the joint's sign, plus the servo-lag and friction terms.
//  - Static poses against statics worked by hand (a lifted head link held by joint 1; the
//    straight FUM Snake-3 bridging its two tips, the outermost support rule), against gait's
//    second formulation (Newton-Euler) and against gait::Locomotion itself.
//  - Motion: constant joint speeds against Locomotion stepped on the same samples; a constant
//    acceleration recovered by the velocity filter.
//  - On the chain: a stuck servo still stalls into Overload, a free one on the same move does
//    not; torque off carries nothing; a servo outside the mapping gets SimpleLoadModel's load.
//  - loads() allocates nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "../support/counting_new.hpp"
#include "raw_master.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/gait/locomotion.hpp"
#include "snake3/gait/model.hpp"
#include "snake3/sim/dynamics_from_config.hpp"
#include "snake3/sim/dynamics_load_model.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim {
namespace {

using namespace std::chrono_literals;
using test::Bytes;
using test::packet;

constexpr double kG = 9.81;

// Present position (units) of joint angle phi for servo s.
double units_of(const ServoJoint& s, double phi_rad) {
  return 512.0 + s.offset_units + s.direction * phi_rad / kRadPerUnit;
}

std::vector<JointState> still_chain(const std::vector<ServoJoint>& servos,
                                    const std::vector<double>& phi) {
  std::vector<JointState> c;
  for (std::size_t j = 0; j < servos.size(); ++j) {
    JointState js;
    js.id = servos[j].id;
    js.position_units = js.reference_units = units_of(servos[j], phi[j]);
    js.velocity_units_per_s = 0.0;
    js.torque_on = true;
    c.push_back(js);
  }
  return c;
}

// Several calls 1 ms apart (the filter and the contact state settle; a still body has none to
// settle), the loads of the last.
std::vector<double> settle(DynamicsLoadModel& m, const std::vector<JointState>& chain) {
  std::vector<double> load(chain.size());
  for (int k = 0; k <= 20; ++k) m.loads(hal::Nanos{k * 1'000'000LL}, chain, load);
  return load;
}

gait::ContactParams outermost() {
  gait::ContactParams c;
  c.rule = gait::SupportRule::kOutermost;
  return c;
}

// Three uniform rods, links 2 and 3 flat on the ground, link 1 (the head) lifted by beta:
// theta_1 = -beta, so phi_1 = +beta. Joint 1 holds the head link about its rear end: tau_1 =
// m g (l/2) cos(beta), + (it keeps phi_1 from falling). Exact statics: no velocity, no filter
// residue, the positions exact in double, so the tolerance is rounding (1e-12 N·m).
TEST(DynamicsLoadModel, AServoHoldingTheLiftedHeadCarriesItsWeightWithTheJointsSign) {
  const double l = 0.1, m = 0.2, beta = 0.5;
  const auto robot = gait::RobotParams::uniform_rods(3, l, m);
  const double tau1 = m * kG * (l / 2) * std::cos(beta);
  for (const int dir : {1, -1}) {
    const std::vector<ServoJoint> servos = {{1, 20, dir}, {2, -7, 1}};
    DynamicsLoadModel model(robot, outermost(), servos);
    const auto load = settle(model, still_chain(servos, {beta, 0.0}));
    // The body rests on links 2-3 (theta_1 = -beta) and the servo pushes CCW iff direction = +1.
    EXPECT_NEAR(model.body().q.theta_rad[0], -beta, 1e-12);
    EXPECT_NEAR(model.body().tau_nm[0], tau1, 1e-12);
    EXPECT_NEAR(load[0], dir * tau1, 1e-12) << "direction " << dir;
    EXPECT_GT(dir * load[0], 0.08);
    // Joint 2 against gait's second formulation on the same state and ground forces.
    const gait::BodyModel body(robot, kG);
    gait::NewtonEulerResult ne;
    body.newton_euler(model.body().q, model.body().contact, ne);
    EXPECT_NEAR(ne.tau_nm[0], tau1, 1e-9);
    EXPECT_NEAR(load[1], ne.tau_nm[1], 1e-9);
  }
}

config::Config fum(std::vector<std::string> overrides) {
  auto r =
      config::load_config(std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml", overrides);
  EXPECT_TRUE(r) << (r ? "" : r.error().describe());
  return r ? std::move(r).value() : config::Config{};
}

// The shipped robot lying straight with the paper's support rule: only its two tips carry it,
// a uniform beam of weight W over length L, simply supported. The joint at x from the head
// carries the beam's moment W x (L - x) / (2 L); a sagging beam bends phi up (theta of the link
// behind the joint larger than that before it), so the servos push it down: load -M for direction
// +1, +M for servo 4 mounted the other way (direction -1, offset 10).
TEST(DynamicsLoadModel, TheStraightFumBodyOnItsTipsLoadsEachServoWithTheBeamMoment) {
  const auto cfg =
      fum({"contact.support_rule=outermost", "servos.3.direction=-1", "servos.3.offset=10"});
  VirtualBus bus(ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8}));
  auto m = make_dynamics_load_model(cfg, bus.chain());
  ASSERT_TRUE(m) << m.error();
  const auto servos = servo_joints(cfg);
  std::vector<double> zero(8, 0.0);
  const auto load = settle(*m.value(), still_chain(servos, zero));
  const double W = cfg.robot.total_mass_kg() * kG;
  const double L = cfg.robot.total_length_m();
  for (int k = 1; k <= 8; ++k) {
    const double x = k * L / 9.0;
    const double moment = W * x * (L - x) / (2 * L);
    const double dir = servos[static_cast<std::size_t>(k - 1)].direction;
    EXPECT_NEAR(load[static_cast<std::size_t>(k - 1)], -dir * moment, 1e-9) << "joint " << k;
  }
  // The config's own figure for the middle joints: 1.14 N·m.
  EXPECT_NEAR(std::abs(load[3]), 1.14, 0.005);
}

// Joints turning at constant speeds from an arched pose: the filter starts on the servos'
// velocity and a constant velocity stays exact in it, so the model sees (phi, phi', 0) and must
// give what Locomotion gives stepped on the same samples. Tolerance: rounding (1e-9 N·m).
TEST(DynamicsLoadModel, ConstantJointSpeedsGiveThePlannersTorquesOfTheSameSamples) {
  const auto cfg = fum({});
  auto g = config::to_gait(cfg);
  ASSERT_TRUE(g);
  auto servos = servo_joints(cfg);
  servos[2].direction = -1;  // one servo mounted the other way
  servos[5].offset_units = -15;
  DynamicsLoadModel model(g.value().robot, g.value().contact, servos);
  gait::Locomotion ref(g.value().robot, g.value().contact);
  const int n = 8;
  std::vector<double> phi0(n), w(n);
  for (int j = 0; j < n; ++j) {
    phi0[static_cast<std::size_t>(j)] = 0.5 * std::sin(1.3 * j);
    w[static_cast<std::size_t>(j)] = 0.4 * std::cos(0.9 * j);  // rad/s
  }
  std::vector<JointState> chain(n);
  std::vector<double> load(n);
  gait::JointSample js;
  js.joints = n;
  gait::BodySample b;
  double worst = 0;
  const double dt = 2e-3;  // the model's min_update is 1 ms: it solves every call
  for (int k = 0; k <= 500; ++k) {
    const double t = k * dt;
    for (int j = 0; j < n; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      const double phi = phi0[uj] + w[uj] * t;
      chain[uj].id = servos[uj].id;
      chain[uj].position_units = chain[uj].reference_units = units_of(servos[uj], phi);
      chain[uj].velocity_units_per_s = servos[uj].direction * w[uj] / kRadPerUnit;
      chain[uj].torque_on = true;
      js.phi_rad[uj] = phi;
      js.dphi_radps[uj] = w[uj];
      js.ddphi_radps2[uj] = 0.0;
    }
    js.t_s = t;
    model.loads(hal::Nanos{static_cast<long long>(std::llround(t * 1e9))}, chain, load);
    ref.step(js, dt, b);
    for (int j = 0; j < n; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      const double friction = 0.02 * w[uj];  // SimpleLoadModel's viscous term, joint coordinates
      const double expect = servos[uj].direction * (b.tau_nm[uj] + friction);
      worst = std::max(worst, std::abs(load[uj] - expect));
    }
  }
  EXPECT_LT(worst, 1e-9);
  // It is a real load: the arched body on its supports needs tenths of a N·m.
  double peak = 0;
  for (double x : load) peak = std::max(peak, std::abs(x));
  EXPECT_GT(peak, 0.1);
}

// A constant joint acceleration a: each backward-Euler stage lags a ramp by a·filter_s, and the
// second stage's difference is a exactly once the transient (e^{-t/filter_s}) has gone: after
// 1 s at filter_s = 0.05 s it is below 1e-6 of a.
TEST(DynamicsLoadModel, TheVelocityFilterRecoversAConstantAcceleration) {
  const auto robot = gait::RobotParams::uniform_rods(3, 0.1, 0.2);
  const std::vector<ServoJoint> servos = {{1, 0, -1}, {2, 0, 1}};
  DynamicsLoadModel model(robot, outermost(), servos);
  const double a = 2.0, dt = 1e-3, tau = 0.05;  // rad/s², s, s
  std::vector<JointState> chain = still_chain(servos, {0.0, 0.0});
  std::vector<double> load(2);
  double v = 0, phi = 0;
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * dt;
    v = a * t;
    phi = 0.5 * a * t * t;
    for (std::size_t j = 0; j < 2; ++j) {
      chain[j].position_units = chain[j].reference_units = units_of(servos[j], phi);
      chain[j].velocity_units_per_s = servos[j].direction * v / kRadPerUnit;
    }
    model.loads(hal::Nanos{k * 1'000'000LL}, chain, load);
  }
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(model.shape().ddphi_radps2[static_cast<std::size_t>(j)], a, 1e-6 * a);
    EXPECT_NEAR(model.shape().dphi_radps[static_cast<std::size_t>(j)], v - 2 * a * tau, 1e-5);
    EXPECT_NEAR(model.shape().phi_rad[static_cast<std::size_t>(j)], phi, 1e-12);
  }
}

class OnTheChain : public ::testing::Test {
 protected:
  OnTheChain() : bus_(ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8, 9})) {
    EXPECT_TRUE(bus_.port().open("sim:", 1'000'000));
    auto m = make_dynamics_load_model(fum({}), bus_.chain());
    EXPECT_TRUE(m);
    if (m) model_ = std::move(m).value();
  }
  Bytes tx(const Bytes& b) { return test::transact(bus_.port(), bus_.clock(), b); }
  void write(std::uint8_t id, std::uint8_t addr, Bytes data) {
    data.insert(data.begin(), addr);
    (void)tx(packet(id, inst::kWrite, data));
  }
  void write16(std::uint8_t id, std::uint8_t addr, std::uint16_t v) {
    write(id, addr, {static_cast<std::uint8_t>(v & 0xFF), static_cast<std::uint8_t>(v >> 8)});
  }
  void run_for(hal::Nanos d) { bus_.clock().sleep_until(bus_.clock().now() + d); }
  int error_of_ping(std::uint8_t id) {
    const Bytes r = tx(packet(id, inst::kPing));
    return r.size() >= 6 ? r[4] : -1;
  }

  VirtualBus bus_;
  std::unique_ptr<DynamicsLoadModel> model_;
};

// Servo 4 bends its joint by 88 units (26°) at Moving Speed 100 (11 rpm): free, the body's
// torque and friction stay inside 1.5 N·m; stuck, its reference runs ahead and the lag
// term takes it past the limit within a compliance slope: Overload, as with SimpleLoadModel.
TEST_F(OnTheChain, AStuckServoStillStallsIntoOverloadAndAFreeOneDoesNot) {
  for (const bool stuck : {false, true}) {
    bus_.chain().refit_servos();
    write(4, reg::kTorqueEnable, {1});
    write16(4, reg::kMovingSpeed, 100);
    if (stuck) bus_.stick(4, bus_.clock().now());
    write16(4, reg::kGoalPosition, 600);
    run_for(2s);
    const bool overload = (error_of_ping(4) & err::kOverload) != 0;
    EXPECT_EQ(overload, stuck) << (stuck ? "stuck" : "free");
    if (!stuck) {
      EXPECT_EQ(bus_.servo(4)->reg(reg::kPresentPosition), 600);
      // It holds up one arm of the bent body: tenths of a N·m, not the limit.
      EXPECT_LT(std::abs(bus_.servo(4)->load_nm()), 1.5);
      EXPECT_GT(std::abs(bus_.servo(4)->load_nm()), 0.3);
    }
  }
}

TEST_F(OnTheChain, TorqueOffCarriesNothingAndAServoOutsideTheMappingGetsTheSimpleLoad) {
  write(4, reg::kTorqueEnable, {1});
  write(9, reg::kTorqueEnable, {1});
  write16(9, reg::kMovingSpeed, 200);
  write16(9, reg::kGoalPosition, 700);
  run_for(100ms);
  // Servo 5 is torque off: 0 whatever the body needs of it.
  EXPECT_EQ(bus_.servo(5)->load_nm(), 0.0);
  // Servo 9 drives no joint: only the viscous term of a free servo at its speed.
  const Ax12Servo* s9 = bus_.servo(9);
  ASSERT_NE(s9, nullptr);
  EXPECT_NE(s9->velocity_units_per_s(), 0.0);
  EXPECT_NEAR(s9->load_nm(), 0.02 * s9->velocity_units_per_s() * kRadPerUnit, 1e-12);
}

TEST(DynamicsLoadModel, LoadsAllocatesNothing) {
  const auto cfg = fum({});
  auto g = config::to_gait(cfg);
  ASSERT_TRUE(g);
  const auto servos = servo_joints(cfg);
  DynamicsLoadModel model(g.value().robot, g.value().contact, servos);
  std::vector<double> phi(8);
  for (std::size_t j = 0; j < 8; ++j) phi[j] = 0.4 * std::sin(static_cast<double>(j));
  auto chain = still_chain(servos, phi);
  std::vector<double> load(8);
  model.loads(hal::Nanos{0}, chain, load);
  long allocations = 0;
  {
    const snake3::test::AllocationCount counting;
    for (int k = 1; k <= 200; ++k) {
      for (auto& js : chain) js.velocity_units_per_s = 30.0 * std::sin(0.1 * k);
      model.loads(hal::Nanos{k * 2'000'000LL}, chain, load);
    }
    allocations = counting.count();
  }
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace snake3::sim
