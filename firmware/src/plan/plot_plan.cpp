#include "plan/plot_plan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <numbers>

#include "snake3/config/terrain_plan.hpp"
#include "snake3/gait/crossing.hpp"

namespace snake3::app {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::size_t uidx(int i) {
  return static_cast<std::size_t>(i);
}

std::string joint_label(int j) {  // 0-based ours -> "joint 6 (paper 7)"
  return fmt::format("joint {} (paper {})", j + 1, j + 2);
}

}  // namespace

std::vector<int> default_plot_joints(const PlanTable& table, const config::Config& cfg) {
  if (cfg.robot.links == 16 && table.joints == 15) return {5, 7, 11};  // paper 7, 9, 13
  if (table.joints <= 0) return {};
  const int top = joint_with_largest_torque(joint_peaks(table));
  std::vector<int> out;
  for (int j = top - 1; j <= top + 1; ++j) {
    if (j >= 0 && j < table.joints) out.push_back(j);
  }
  // At an end of the chain, take the next joint inward so that three are shown when possible.
  if (out.size() < 3 && table.joints >= 3) {
    const int extra = top == 0 ? 2 : table.joints - 3;
    out.push_back(extra);
    std::sort(out.begin(), out.end());
  }
  return out;
}

void add_crossing_panels(plot::Figure& f, const config::Config& cfg, const config::GaitInputs& in) {
  if (cfg.terrain.empty()) return;
  const gait::Terrain terrain = config::to_gait(cfg.terrain);
  constexpr double kStepM = 0.005;  // torque curves
  constexpr int kFrameEvery = 10;   // a frame every 0.05 m of head travel
  constexpr std::size_t kMaxFrames = 18;
  const auto samples = gait::crossing_samples(in.robot, in.contact, terrain, kStepM);
  if (samples.empty()) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double offset = std::max(0.12, 2.5 * cfg.robot.height_m);

  std::size_t every = kFrameEvery;
  while (samples.size() / every > kMaxFrames) every += kFrameEvery;
  plot::LinePanel strip;
  strip.title = fmt::format(
      "Crossing film strip: the body's axis line resting on the terrain, a frame every {:.2f} m "
      "of head travel, each {:.2f} m below the last",
      kStepM * static_cast<double>(every), offset);
  strip.x_label = "distance ahead of the head's start d (m)";
  strip.y_label = "height z (m), frames offset";
  plot::Series ground{"floor", {}, {}};
  ground.colour = 6;
  std::vector<plot::Series> by_phase(6);
  for (std::size_t ph = 0; ph < by_phase.size(); ++ph) {
    by_phase[ph].label = std::string(gait::to_string(static_cast<gait::CrossPhase>(ph)));
    by_phase[ph].colour = static_cast<int>(ph);
  }
  int frame = 0;
  for (std::size_t i = 0; i < samples.size(); i += every, ++frame) {
    const auto& s = samples[i];
    const double dz = -offset * frame;
    const double lo = *std::min_element(s.point_d_m.begin(), s.point_d_m.end()) - 0.05;
    const double hi = *std::max_element(s.point_d_m.begin(), s.point_d_m.end()) + 0.05;
    for (double d = lo; d <= hi + 1e-9; d += 0.0025) {  // the floor, broken over a gap
      const auto z = terrain.floor_at(d);
      ground.x.push_back(d);
      ground.y.push_back(z ? *z + dz : nan);
    }
    ground.x.push_back(hi);
    ground.y.push_back(nan);
    auto& body = by_phase[static_cast<std::size_t>(s.phase)];
    for (std::size_t p = 0; p < s.point_d_m.size(); ++p) {
      body.x.push_back(s.point_d_m[p]);
      body.y.push_back(s.point_z_m[p] + dz);
    }
    body.x.push_back(s.point_d_m.back());
    body.y.push_back(nan);
  }
  strip.series.push_back(std::move(ground));
  for (auto& b : by_phase) {
    if (!b.x.empty()) strip.series.push_back(std::move(b));
  }

  plot::LinePanel tau;
  tau.title = "Static joint torques along the crossing (rest on the terrain, eq. 40)";
  tau.x_label = "head position d (m)";
  tau.y_label = "torque τ (N·m)";
  for (const auto& s : samples) tau.x.push_back(s.head_d_m);
  const int joints = cfg.robot.links - 1;
  for (int j = 0; j < joints; ++j) {
    plot::Series sr{fmt::format("joint {}", j + 1), {}, {}};
    for (const auto& s : samples) sr.y.push_back(s.tau_nm[uidx(j)]);
    tau.series.push_back(std::move(sr));
  }
  const double usable = cfg.limits.max_torque_nm * (1.0 - cfg.limits.torque_margin);
  tau.ref_lines.push_back({usable, fmt::format("±{:.2f} N·m usable", usable)});
  tau.ref_lines.push_back({-usable, ""});
  f.panels.emplace_back(std::move(strip));
  f.panels.emplace_back(std::move(tau));
}

plot::Figure plan_figure(const PlanTable& table, const config::Config& cfg,
                         const std::vector<int>& joints) {
  const auto& g = cfg.gait;
  const auto& lim = cfg.limits;
  plot::Figure f;
  f.title =
      fmt::format("snake3 plan: {} — {} links, α = {:.3f} rad ({:.1f}°), K_n = {:g}",
                  cfg.robot.name, cfg.robot.links, g.alpha_rad, g.alpha_rad * kDegPerRad, g.kn);
  if (g.profile == config::Profile::kPaper) {
    f.subtitle = fmt::format(
        "paper profile (eq. 49): T = {:g} s, a = {:g} m/s², L = {:g} m, μ = {:g}\nJoint numbers "
        "are ours (joint i between links i and i+1, link 1 = head); paper number = ours + 1.",
        g.duration_s, g.accel_mps2, g.body_length_m, cfg.contact.mu);
  } else {
    f.subtitle = fmt::format(
        "continuous profile: wave speed {:g} m/s, ramp {:g} s, L = {:g} m, μ = {:g}\nJoint "
        "numbers are ours (joint i between links i and i+1, link 1 = head); paper number = ours + "
        "1.",
        g.wave_speed_mps, g.ramp_s, g.body_length_m, cfg.contact.mu);
  }

  const double usable = lim.max_torque_nm * (1.0 - lim.torque_margin);
  plot::LinePanel torque;
  torque.title = "Joint torques τ (inverse dynamics, eq. 48)";
  torque.x_label = "time t (s)";
  torque.y_label = "torque τ (N·m)";
  torque.x = table.t_s;
  plot::LinePanel angle;
  angle.title = "Joint angles φ of the same joints";
  angle.x_label = "time t (s)";
  angle.y_label = "angle φ (deg)";
  angle.x = table.t_s;
  double peak_tau = 0.0;
  for (int j : joints) {
    if (j < 0 || j >= table.joints) continue;
    torque.series.push_back({joint_label(j), table.tau_nm[uidx(j)]});
    std::vector<double> deg(table.phi_rad[uidx(j)]);
    for (double& v : deg) v *= kDegPerRad;
    angle.series.push_back({joint_label(j), std::move(deg)});
    for (double v : table.tau_nm[uidx(j)]) peak_tau = std::max(peak_tau, std::abs(v));
  }
  // The torque limit is drawn when it is within reach of the curves; far above them it would
  // squash the curves into a flat band, so then the legend only states it.
  if (peak_tau > 0.4 * usable) {
    torque.ref_lines.push_back({usable, fmt::format("±{:.2f} N·m limit", usable)});
    torque.ref_lines.push_back({-usable, ""});
  } else {
    torque.title += fmt::format("  — limit ±{:.2f} N·m is off this scale", usable);
  }
  const double half = lim.joint_range_deg / 2.0;
  double peak_phi = 0.0;
  for (const auto& s : angle.series) {
    for (double v : s.y) peak_phi = std::max(peak_phi, std::abs(v));
  }
  if (peak_phi > 0.4 * half) {
    angle.ref_lines.push_back({half, fmt::format("±{:g}° joint range", half)});
    angle.ref_lines.push_back({-half, ""});
  } else {
    angle.title += fmt::format("  — range ±{:g}° is off this scale", half);
  }

  plot::HeatPanel all;
  all.title = "All joint angles φ over time (colour), head at the top";
  all.x_label = "time t (s)";
  all.y_label = "joint (ours)";
  all.value_label = "φ (deg)";
  all.x = table.t_s;
  for (int j = 0; j < table.joints; ++j) {
    std::vector<double> deg(table.phi_rad[uidx(j)]);
    for (double& v : deg) v *= kDegPerRad;
    all.rows.push_back(std::move(deg));
    all.row_labels.push_back(std::to_string(j + 1));
  }

  f.panels.emplace_back(std::move(torque));
  f.panels.emplace_back(std::move(angle));
  f.panels.emplace_back(std::move(all));
  return f;
}

}  // namespace snake3::app
