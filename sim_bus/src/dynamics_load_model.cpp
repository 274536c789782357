#include "snake3/sim/dynamics_load_model.hpp"

#include <cmath>
#include <cstddef>
#include <utility>

namespace snake3::sim {
namespace {

std::size_t us(int i) {
  return static_cast<std::size_t>(i);
}

double seconds(hal::Nanos t) {
  return static_cast<double>(t.count()) * 1e-9;
}

}  // namespace

DynamicsLoadModel::DynamicsLoadModel(const gait::RobotParams& robot,
                                     const gait::ContactParams& contact,
                                     std::vector<ServoJoint> servos, Params p)
    : p_(p), joints_(robot.links - 1), servos_(std::move(servos)), loco_(robot, contact) {
  joint_of_id_.fill(-1);
  for (std::size_t j = 0; j < servos_.size() && j < us(joints_); ++j) {
    joint_of_id_[servos_[j].id] = static_cast<std::int16_t>(j);
  }
  shape_.joints = joints_;
}

void DynamicsLoadModel::solve(std::span<const JointState> chain, double dt_s) {
  // The shape from the present positions (a joint whose servo is not on the chain: straight),
  // its rates from the filter.
  for (int j = 0; j < joints_; ++j) {
    shape_.phi_rad[us(j)] = 0.0;
    shape_.dphi_radps[us(j)] = v2_[us(j)];
    shape_.ddphi_radps2[us(j)] = acc_[us(j)];
  }
  for (const JointState& js : chain) {
    const int j = joint_of_id_[js.id];
    if (j < 0) continue;
    const ServoJoint& s = servos_[us(j)];
    shape_.phi_rad[us(j)] =
        s.direction * (js.position_units - 512.0 - s.offset_units) * kRadPerUnit;
  }
  loco_.step(shape_, dt_s, body_);
  bool finite = true;
  for (int j = 0; j < joints_; ++j) finite = finite && std::isfinite(body_.tau_nm[us(j)]);
  if (!finite) {
    // No resting edge for this shape: keep the last torques and start the body's contact state
    // afresh with the next solve.
    loco_.reset();
    return;
  }
  for (int j = 0; j < joints_; ++j) tau_nm_[us(j)] = body_.tau_nm[us(j)];
}

void DynamicsLoadModel::loads(hal::Nanos t, std::span<const JointState> chain,
                              std::span<double> load_nm) {
  // Joint velocities (rad/s, joint coordinates) through the two low-pass stages.
  std::array<double, gait::kMaxJoints> v{};
  for (const JointState& js : chain) {
    const int j = joint_of_id_[js.id];
    if (j >= 0) v[us(j)] = servos_[us(j)].direction * js.velocity_units_per_s * kRadPerUnit;
  }
  if (!started_) {
    for (int j = 0; j < joints_; ++j) {
      v1_[us(j)] = v2_[us(j)] = v[us(j)];
      acc_[us(j)] = 0.0;
    }
    started_ = true;
    last_t_ = t;
  } else if (t > last_t_) {
    const double dt = seconds(t - last_t_);
    const double k = dt / (p_.filter_s + dt);
    for (int j = 0; j < joints_; ++j) {
      v1_[us(j)] += k * (v[us(j)] - v1_[us(j)]);
      // Backward Euler of v2' = (v1 - v2) / filter_s: the step's v2 difference over dt.
      acc_[us(j)] = (v1_[us(j)] - v2_[us(j)]) / (p_.filter_s + dt);
      v2_[us(j)] += k * (v1_[us(j)] - v2_[us(j)]);
    }
    last_t_ = t;
  }
  if (!solved_ || t - last_solve_ >= p_.min_update) {
    solve(chain, solved_ ? seconds(t - last_solve_) : 0.0);
    solved_ = true;
    last_solve_ = t;
  }
  for (std::size_t i = 0; i < chain.size() && i < load_nm.size(); ++i) {
    const JointState& js = chain[i];
    if (!js.torque_on) {
      load_nm[i] = 0.0;
      continue;
    }
    const double slope = js.compliance_slope_units > 0 ? js.compliance_slope_units : 1.0;
    double load = kStallTorqueNm * (js.reference_units - js.position_units) / slope +
                  p_.viscous_nm_per_radps * js.velocity_units_per_s * kRadPerUnit;
    const int j = joint_of_id_[js.id];
    if (j >= 0) load += servos_[us(j)].direction * tau_nm_[us(j)];
    load_nm[i] = load;
  }
}

}  // namespace snake3::sim
