#include "drive.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace snake3::tools {

Result<Trace, sim::physics::PhysicsError> drive(const sim::physics::PhysicsInputs& p,
                                                const gait::RobotParams& robot,
                                                const gait::GaitParams& gait,
                                                const DriveOptions& o) {
  auto created = sim::physics::World::create(p.body, p.world, p.motor);
  if (!created) return fail(created.error());
  sim::physics::World& w = *created.value();
  const gait::Trajectory traj(robot, gait);
  gait::JointSample js;
  Trace tr;
  tr.joints = w.joints();
  tr.sample_dt_s = 1.0 / o.sample_hz;
  const auto samples = static_cast<long>(std::llround(o.duration_s * o.sample_hz));
  const double goal_dt = 1.0 / o.goal_rate_hz;
  long next_goal_tick = 0;
  JointArray goal{};
  for (long k = 0; k <= samples; ++k) {
    const double t = static_cast<double>(k) * tr.sample_dt_s;
    // The goal written at tick time applies from then on (zero-order hold, as over the bus).
    while (static_cast<double>(next_goal_tick) * goal_dt <= t + 1e-12) {
      traj.sample(static_cast<double>(next_goal_tick) * goal_dt, js);
      for (int j = 0; j < tr.joints; ++j) {
        goal[static_cast<std::size_t>(j)] = js.phi_rad[static_cast<std::size_t>(j)];
        w.set_goal(j, goal[static_cast<std::size_t>(j)]);
      }
      ++next_goal_tick;
    }
    w.step_to(t);
    const sim::physics::Vec3 c = w.com();
    tr.t_s.push_back(t);
    tr.com_x_m.push_back(c.x);
    tr.com_z_m.push_back(c.z);
    JointArray tau{}, phi{};
    for (int j = 0; j < tr.joints; ++j) {
      const auto s = w.joint(j);
      tau[static_cast<std::size_t>(j)] = s.torque_nm;
      phi[static_cast<std::size_t>(j)] = s.angle_rad;
    }
    tr.torque_nm.push_back(tau);
    tr.phi_rad.push_back(phi);
    tr.goal_rad.push_back(goal);
  }
  return tr;
}

double forward_speed(const Trace& tr, double start_s, double period_s) {
  const double t0 = start_s + period_s;
  if (tr.t_s.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double span = tr.t_s.back() - t0;
  const double periods = std::floor(span / period_s + 1e-9);
  if (periods < 1.0) return std::numeric_limits<double>::quiet_NaN();
  const auto at = [&](double t) {
    const auto i = static_cast<std::size_t>(std::llround(t / tr.sample_dt_s));
    return tr.com_x_m[std::min(i, tr.com_x_m.size() - 1)];
  };
  const double t1 = t0 + periods * period_s;
  return (at(t1) - at(t0)) / (t1 - t0);
}

JointStats joint_stats(const Trace& tr, int joint, double from_s) {
  JointStats s;
  std::vector<double> rates;
  double sum2 = 0.0;
  int count = 0;
  const auto j = static_cast<std::size_t>(joint);
  for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
    if (tr.t_s[i] < from_s) continue;
    const double tau = tr.torque_nm[i][j];
    s.peak_nm = std::max(s.peak_nm, std::fabs(tau));
    sum2 += tau * tau;
    ++count;
    if (i > 0 && tr.t_s[i - 1] >= from_s) {
      const double rate = std::fabs(tau - tr.torque_nm[i - 1][j]) / tr.sample_dt_s;
      s.peak_rate_nmps = std::max(s.peak_rate_nmps, rate);
      rates.push_back(rate);
    }
  }
  if (!rates.empty()) {
    const auto k = static_cast<std::size_t>(0.99 * static_cast<double>(rates.size() - 1));
    std::nth_element(rates.begin(), rates.begin() + static_cast<std::ptrdiff_t>(k), rates.end());
    s.p99_rate_nmps = rates[k];
  }
  s.rms_nm = count > 0 ? std::sqrt(sum2 / count) : 0.0;
  return s;
}

}  // namespace snake3::tools
