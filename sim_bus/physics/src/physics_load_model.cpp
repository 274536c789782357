#include "snake3/physics/physics_load_model.hpp"

#include <cmath>

#include "snake3/sim/ax12_servo.hpp"
#include "snake3/sim/control_table.hpp"

namespace snake3::sim::physics {
namespace {

constexpr double kNsPerS = 1e9;

double seconds(hal::Nanos t) {
  return static_cast<double>(t.count()) / kNsPerS;
}

}  // namespace

Result<std::unique_ptr<PhysicsLoadModel>, PhysicsError> PhysicsLoadModel::create(
    const BodyParams& body, const WorldParams& world, const MotorParams& motor,
    std::vector<JointServo> servos, Chain& chain) {
  if (static_cast<int>(servos.size()) != body.links() - 1) {
    return fail(PhysicsError{"one servo per joint: " + std::to_string(body.links() - 1) +
                             " joints, " + std::to_string(servos.size()) + " servos"});
  }
  for (const auto& s : servos) {
    if (s.direction != 1 && s.direction != -1) return fail(PhysicsError{"direction must be ±1"});
  }
  auto w = World::create(body, world, motor);
  if (!w) return fail(w.error());
  std::unique_ptr<PhysicsLoadModel> m(new PhysicsLoadModel());
  m->world_ = std::move(w).value();
  m->servos_ = std::move(servos);
  m->chain_ = &chain;
  m->start_com_ = m->world_->com();
  return m;
}

int PhysicsLoadModel::joint_of(std::uint8_t id) const {
  for (std::size_t j = 0; j < servos_.size(); ++j) {
    if (servos_[j].id == id) return static_cast<int>(j);
  }
  return -1;
}

void PhysicsLoadModel::back_drive(hal::Nanos t, std::span<const sim::JointState> chain,
                                  std::span<double> velocity_units_per_s) {
  if (!started_) {
    last_t_ = t;
    started_ = true;
    world_->step_to(seconds(t));  // the chain may start at any time; the body waits, straight
  }
  for (std::size_t i = 0; i < chain.size(); ++i) {
    const int j = joint_of(chain[i].id);
    if (j < 0) continue;
    const JointServo& js = servos_[static_cast<std::size_t>(j)];
    const Ax12Servo* servo = chain_->find(chain[i].id);
    if (servo == nullptr) continue;
    // Register values into the law's joint-coordinate settings. CCW (position increasing) is
    // the joint's + direction when direction = +1.
    const bool ccw_is_pos = js.direction > 0;
    ServoSettings s;
    s.torque_enabled = chain[i].torque_on && servo->reg(reg::kTorqueLimit) != 0;
    s.torque_limit_fraction = servo->reg(reg::kTorqueLimit) / 1023.0;
    const double cw_margin = servo->reg(reg::kCwComplianceMargin) * kRadPerUnit;
    const double ccw_margin = servo->reg(reg::kCcwComplianceMargin) * kRadPerUnit;
    const double cw_slope = servo->reg(reg::kCwComplianceSlope) * kRadPerUnit;
    const double ccw_slope = servo->reg(reg::kCcwComplianceSlope) * kRadPerUnit;
    s.margin_pos_rad = ccw_is_pos ? ccw_margin : cw_margin;
    s.margin_neg_rad = ccw_is_pos ? cw_margin : ccw_margin;
    s.slope_pos_rad = ccw_is_pos ? ccw_slope : cw_slope;
    s.slope_neg_rad = ccw_is_pos ? cw_slope : ccw_slope;
    s.punch_fraction = servo->reg(reg::kPunch) / 1023.0;
    world_->set_servo(j, s);
    world_->set_goal(
        j, js.direction * (chain[i].reference_units - 512.0 - js.offset_units) * kRadPerUnit);
  }
  world_->step_to(seconds(t));
  const double dt = seconds(t - last_t_);
  last_t_ = t;
  for (std::size_t i = 0; i < chain.size(); ++i) {
    const int j = joint_of(chain[i].id);
    if (j < 0 || dt <= 0.0) {
      velocity_units_per_s[i] = 0.0;
      continue;
    }
    // The horn lands on the body's angle extrapolated at the joint's own speed from the last
    // physics step to t. A piece shorter than half a physics step (a read answered right after
    // the previous one) steps no physics: the horn then keeps the joint's speed instead of
    // standing still, so Present Speed follows the motion whatever the reads' timing.
    const JointServo& js = servos_[static_cast<std::size_t>(j)];
    const JointState q = world_->joint(j);
    const double angle = q.angle_rad + q.speed_radps * (seconds(t) - world_->time_s());
    const double target = 512.0 + js.offset_units + js.direction * angle / kRadPerUnit;
    velocity_units_per_s[i] = (target - chain[i].position_units) / dt;
  }
}

void PhysicsLoadModel::loads(hal::Nanos /*t*/, std::span<const sim::JointState> chain,
                             std::span<double> load_nm) {
  for (std::size_t i = 0; i < chain.size(); ++i) {
    const int j = joint_of(chain[i].id);
    load_nm[i] =
        j < 0 ? 0.0 : servos_[static_cast<std::size_t>(j)].direction * world_->joint(j).demand_nm;
  }
}

}  // namespace snake3::sim::physics
