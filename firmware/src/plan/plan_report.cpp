#include "plan/plan_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

namespace snake3::app {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::size_t uidx(int i) {
  return static_cast<std::size_t>(i);
}

void track(double v, double t, double& peak, double& at) {
  if (std::abs(v) > peak) {
    peak = std::abs(v);
    at = t;
  }
}

}  // namespace

void PlanTable::resize(int joint_count, std::size_t sample_count) {
  joints = joint_count;
  for (auto* c : {&t_s, &s_m, &theta1_rad, &xb_m, &zb_m, &com_x_m, &com_z_m}) {
    c->assign(sample_count, 0.0);
  }
  for (auto* c : {&phi_rad, &dphi_radps, &ddphi_radps2, &tau_nm}) {
    c->assign(uidx(joint_count), std::vector<double>(sample_count, 0.0));
  }
}

Result<gait::PlanResult, std::string> plan_for_report(const config::GaitInputs& in,
                                                      double rate_hz) {
  const std::size_t n = gait::plan_samples(in.robot, in.gait, rate_hz);
  if (n > kMaxPlanSamples) {
    const double horizon = gait::plan_horizon_s(in.robot, in.gait);
    return fail(fmt::format(
        "{:g} s of gait at {:g} Hz is {} samples, more than the {} a plan stores: lower --rate "
        "(at most {:.4g} Hz for this gait) or shorten gait.duration (`snake3 run` checks a gait "
        "of any length without storing its samples)",
        horizon, rate_hz, n, kMaxPlanSamples, static_cast<double>(kMaxPlanSamples - 1) / horizon));
  }
  return gait::plan(in.robot, in.gait, in.contact, in.limits, rate_hz);
}

PlanTable table_from_plan(const gait::Plan& plan) {
  PlanTable t;
  const std::size_t n = plan.size();
  const int joints = plan.joints();
  t.resize(joints, n);
  for (std::size_t k = 0; k < n; ++k) {
    t.t_s[k] = plan.t(k);
    t.s_m[k] = plan.s(k);
    t.theta1_rad[k] = plan.theta1(k);
    t.xb_m[k] = plan.x_b(k);
    t.zb_m[k] = plan.z_b(k);
    t.com_x_m[k] = plan.com_x(k);
    t.com_z_m[k] = plan.com_z(k);
    for (int j = 0; j < joints; ++j) {
      const auto u = static_cast<std::size_t>(j);
      t.phi_rad[u][k] = plan.phi(k, j);
      t.dphi_radps[u][k] = plan.dphi(k, j);
      t.ddphi_radps2[u][k] = plan.ddphi(k, j);
      t.tau_nm[u][k] = plan.tau(k, j);
    }
  }
  return t;
}

std::vector<JointPeak> joint_peaks(const PlanTable& table) {
  std::vector<JointPeak> peaks(uidx(table.joints));
  for (std::size_t j = 0; j < peaks.size(); ++j) {
    auto& p = peaks[j];
    for (std::size_t k = 0; k < table.samples(); ++k) {
      const double t = table.t_s[k];
      track(table.phi_rad[j][k], t, p.angle_rad, p.angle_t_s);
      track(table.dphi_radps[j][k], t, p.speed_radps, p.speed_t_s);
      track(table.tau_nm[j][k], t, p.torque_nm, p.torque_t_s);
    }
  }
  return peaks;
}

int joint_with_largest_torque(const std::vector<JointPeak>& peaks) {
  const auto it = std::max_element(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) {
    return a.torque_nm < b.torque_nm;
  });
  return it == peaks.end() ? 0 : static_cast<int>(it - peaks.begin());
}

CoMTravel com_travel(const PlanTable& table) {
  CoMTravel c;
  if (table.samples() == 0) return c;
  c.dx_m = table.com_x_m.back() - table.com_x_m.front();
  c.head_dx_m = table.xb_m.back() - table.xb_m.front();
  const auto [lo, hi] = std::minmax_element(table.com_z_m.begin(), table.com_z_m.end());
  c.z_min_m = *lo;
  c.z_max_m = *hi;
  return c;
}

std::string format_summary(const PlanTable& table, const config::Config& cfg, double rate_hz,
                           const std::string& verdict) {
  const auto& g = cfg.gait;
  const auto& lim = cfg.limits;
  std::string out;
  out += fmt::format("plan: {} ({}), {} links, {} joints\n", cfg.robot.name,
                     cfg.source.empty() ? "-" : cfg.source, cfg.robot.links, table.joints);
  if (g.profile == config::Profile::kPaper) {
    out += fmt::format(
        "gait: paper profile (eq. 49), alpha = {:.4f} rad ({:.2f} deg), K_n = {:g}, L = {:g} m, "
        "T = {:g} s, a = {:g} m/s^2\n",
        g.alpha_rad, g.alpha_rad * kDegPerRad, g.kn, g.body_length_m, g.duration_s, g.accel_mps2);
  } else {
    out += fmt::format(
        "gait: continuous profile, alpha = {:.4f} rad ({:.2f} deg), K_n = {:g}, L = {:g} m, "
        "wave speed = {:g} m/s, ramp = {:g} s, duration = {:g} s\n",
        g.alpha_rad, g.alpha_rad * kDegPerRad, g.kn, g.body_length_m, g.wave_speed_mps, g.ramp_s,
        g.duration_s);
  }
  const double range_half = lim.joint_range_deg / 2.0;
  const double usable = lim.max_torque_nm * (1.0 - lim.torque_margin);
  out += fmt::format(
      "limits: |phi| <= {:g} deg (range {:g}), |phi-dot| <= {:g} deg/s, |tau| <= {:.3f} N·m "
      "({:g} N·m less a {:g} % margin), contact mu = {:g}\n",
      range_half, lim.joint_range_deg, lim.max_joint_speed_dps, usable, lim.max_torque_nm,
      lim.torque_margin * 100.0, cfg.contact.mu);
  const double t_end = table.samples() ? table.t_s.back() : 0.0;
  out += fmt::format("sampled: {} samples at {:g} Hz over {:.3f} s\n\n", table.samples(), rate_hz,
                     t_end);

  out += "joints in our numbering (joint i between link i and link i+1, link 1 = head);\n";
  out += "paper = the paper's number (its Fig. 5 joints 7, 9, 13 are our 6, 8, 12)\n";
  out += fmt::format("{:>5} {:>5} | {:>9} {:>9} | {:>10} {:>10} | {:>9} {:>9} {:>8}\n", "joint",
                     "paper", "|phi|", "margin", "|phi-dot|", "margin", "|tau|", "margin", "at t");
  out += fmt::format("{:>5} {:>5} | {:>9} {:>9} | {:>10} {:>10} | {:>9} {:>9} {:>8}\n", "", "",
                     "deg", "deg", "deg/s", "deg/s", "N·m", "N·m", "s");
  const auto peaks = joint_peaks(table);
  for (std::size_t j = 0; j < peaks.size(); ++j) {
    const auto& p = peaks[j];
    const double a = p.angle_rad * kDegPerRad;
    const double v = p.speed_radps * kDegPerRad;
    out += fmt::format(
        "{:>5} {:>5} | {:>9.2f} {:>9.2f} | {:>10.2f} {:>10.2f} | {:>9.4f} {:>9.4f} {:>8.3f}\n",
        j + 1, j + 2, a, range_half - a, v, lim.max_joint_speed_dps - v, p.torque_nm,
        usable - p.torque_nm, p.torque_t_s);
  }
  if (!peaks.empty()) {
    const int jmax = joint_with_largest_torque(peaks);
    out +=
        fmt::format("largest torque: joint {} (paper {}), {:.4f} N·m at t = {:.3f} s\n", jmax + 1,
                    jmax + 2, peaks[uidx(jmax)].torque_nm, peaks[uidx(jmax)].torque_t_s);
  }
  const auto c = com_travel(table);
  out += fmt::format(
      "CoM travel: dx = {:+.4f} m (head tip {:+.4f} m); CoM height {:.4f}..{:.4f} m "
      "(oscillation {:.4f} m)\n",
      c.dx_m, c.head_dx_m, c.z_min_m, c.z_max_m, c.z_max_m - c.z_min_m);
  out += verdict;
  if (!verdict.empty() && verdict.back() != '\n') out += '\n';
  return out;
}

std::string format_maneuvers(const config::ManeuverPlan& plan, const gait::Limits& limits) {
  if (plan.entries.empty()) return {};
  std::string out = fmt::format("maneuvers: {} entries, usable torque {:.3f} N·m\n",
                                plan.entries.size(), limits.usable_torque_nm());
  for (std::size_t i = 0; i < plan.entries.size(); ++i) {
    const auto& e = plan.entries[i];
    const auto& m = e.m;
    out += fmt::format("  maneuvers[{}] ", i);
    if (m.kind == config::ManeuverConfig::Kind::kLiftHead) {
      out += fmt::format("lift_head at {:.2f} s: {} links at {:g} deg over {:g} s", m.at_s, m.links,
                         m.angle_deg, m.ramp_s);
      if (e.lift && e.lift->check.ok()) {
        const auto& c = e.lift->check;
        out += fmt::format(
            ", joint {} holds {:.3f} of {:.3f} N·m usable (peak {:.3f} at joint {}), head tip "
            "{:.3f} m clear, the lifted links at least {:.3f} m, CoM margin {:.3f} m",
            m.links, c.holding_torque_nm, limits.usable_torque_nm(), c.peak_torque_nm, c.joint,
            c.head_clear_m, c.lowest_lifted_m, c.stability_margin_m);
      }
    } else {
      out += fmt::format("lower_head at {:.2f} s over {:g} s, back into the wave by {:.2f} s",
                         m.at_s, m.ramp_s, m.at_s + m.ramp_s);
    }
    out += e.refusal ? ": REFUSED: " + *e.refusal + "\n" : std::string(": PASS\n");
  }
  return out;
}

std::string csv_header(int joints) {
  std::string h = "t,s,theta1,x_b,z_b";
  for (const char* name : {"phi", "dphi", "ddphi", "tau"}) {
    for (int i = 1; i <= joints; ++i) h += fmt::format(",{}{}", name, i);
  }
  h += ",com_x,com_z";
  return h;
}

Result<void, std::string> write_csv(const PlanTable& table, const std::string& path) {
  std::unique_ptr<std::FILE, decltype(&std::fclose)> f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) return fail(path + ": cannot open for writing");
  const std::string header = csv_header(table.joints);
  std::fprintf(f.get(), "%s\n", header.c_str());
  std::string row;
  for (std::size_t k = 0; k < table.samples(); ++k) {
    row.clear();
    // %.12g: 12 significant digits, round-trip-safe well beyond the 9 the contract asks for.
    auto put = [&row](double v) {
      if (!row.empty()) row += ',';
      row += fmt::format("{:.12g}", v);
    };
    put(table.t_s[k]);
    put(table.s_m[k]);
    put(table.theta1_rad[k]);
    put(table.xb_m[k]);
    put(table.zb_m[k]);
    for (const auto* col :
         {&table.phi_rad, &table.dphi_radps, &table.ddphi_radps2, &table.tau_nm}) {
      for (const auto& joint : *col) put(joint[k]);
    }
    put(table.com_x_m[k]);
    put(table.com_z_m[k]);
    row += '\n';
    if (std::fputs(row.c_str(), f.get()) < 0) return fail(path + ": write failed");
  }
  if (std::fflush(f.get()) != 0 || std::ferror(f.get())) return fail(path + ": write failed");
  return {};
}

}  // namespace snake3::app
