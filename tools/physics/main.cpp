// snake3-physics: the comparisons with the paper on the MuJoCo model of the FUM Snake-3, driven
// straight from the gait's trajectory (goals at the firmware's loop rate, the AX-12 law and the
// physics in between). Each command prints its numbers (stdout) and writes a PNG and a CSV.
//
//   snake3-physics mjcf    [--config F] [--set k=v]...       the generated MuJoCo model
//   snake3-physics crawl   [...] [--duration S] [--csv F]     one run of the configured gait
//   snake3-physics speed   [...]      K_n = 2: CoM speed over wave periods x winding angles
//   snake3-physics fig7    [...]      joint torques: physics against the Lagrange model (plan)
//   snake3-physics fig11   [...]      flat against rounded link ends (peak torque, torque rate)
//   snake3-physics fig14   [...]      K_n = 1, 1.5, 2: CoM travel and height, joint torque
//   common: --out DIR (default physics-out), --dt S (physics step), --rate HZ (goal rate:
//   100 Hz = the firmware's loop for crawl and speed; 1000 Hz for the figures, so that the
//   torque's rate of change shows the contacts rather than the 10 ms steps of the goal)
// Exit codes: 0 ok, 2 usage or configuration, 3 the physics model failed.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

// GCC 12 reports a false "potential null pointer dereference" inside CLI11's split() (a
// std::vector<std::string> growing) at -O2; the header is Debian's, so the warning is
// silenced for it alone.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include "drive.hpp"
#include "plot.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/plan_advice.hpp"
#include "snake3/gait/plan.hpp"
#include "snake3/physics/from_config.hpp"

namespace {

using namespace snake3;
using snake3::tools::Panel;
using snake3::tools::Series;

constexpr double kTable2SpeedMps = 0.105;  // FUM Snake-3, paper Table 2

struct Options {
  std::string command;
  std::string config_path = "configs/fum-snake3.yaml";
  std::vector<std::string> overrides;
  std::string out_dir = "physics-out";
  std::string csv;
  double dt_s = 0.0;
  double rate_hz = 0.0;  // 0 = the command's default
  double duration_s = 0.0;
};

struct Setup {
  config::Config cfg;
  config::GaitInputs gait;
  sim::physics::PhysicsInputs physics;
};

// A finite number >= 0 (0 = the command's default); CLI11 alone would take "nan" or "inf".
CLI::Validator non_negative(const char* what) {
  return CLI::Validator(
      [what](std::string& v) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || errno != 0 || end != v.c_str() + v.size() || !std::isfinite(x) ||
            x < 0.0) {
          return "'" + v + "' is not " + what;
        }
        return {};
      },
      "", "non-negative");
}

// Parses the command line. Returns nullopt to go on, or the exit code: 0 after --help, 2 for
// every usage error (unknown command or flag, bad number, missing value), with a message.
std::optional<int> parse(int argc, char** argv, Options& o) {
  CLI::App app{
      "snake3-physics: the MuJoCo model of the FUM Snake-3 driven straight from the gait's "
      "trajectory. Each command prints its numbers and writes a PNG (and a CSV).",
      "snake3-physics"};
  // At most one command; what is left over (an unknown command or flag) is reported below in
  // words naming it.
  app.require_subcommand(0, 1);
  app.allow_extras();
  app.fallthrough();  // the common options below are accepted after the command as well
  app.add_option("--config", o.config_path, "robot configuration (YAML)")
      ->type_name("FILE")
      ->capture_default_str();
  app.add_option("--set", o.overrides, "override a configuration key (repeatable)")
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--out", o.out_dir, "folder of the PNGs")->type_name("DIR")->capture_default_str();
  app.add_option("--csv", o.csv, "crawl: write the trace to this CSV file")->type_name("FILE");
  app.add_option("--dt", o.dt_s, "physics step in s (0 = the model's default)")
      ->type_name("S")
      ->check(non_negative("a time step >= 0 s"));
  app.add_option("--rate", o.rate_hz,
                 "goal rate in Hz (0 = 100 Hz for crawl and speed, 1000 Hz for the figures)")
      ->type_name("HZ")
      ->check(non_negative("a rate >= 0 Hz"));
  app.add_option("--duration", o.duration_s, "run length in s (0 = the gait's duration)")
      ->type_name("S")
      ->check(non_negative("a duration >= 0 s"));
  static constexpr std::pair<const char*, const char*> commands[] = {
      {"mjcf", "print the generated MuJoCo model (MJCF)"},
      {"crawl", "one run of the configured gait: travel, speed, joint torques"},
      {"speed", "K_n = 2: CoM speed over wave periods x winding angles"},
      {"fig7", "joint torques: physics against the Lagrange model (the plan)"},
      {"fig11", "flat against rounded link ends (peak torque, torque rate)"},
      {"fig14", "K_n = 1, 1.5, 2: CoM travel and height, joint torque"},
  };
  for (const auto& [name, what] : commands) {
    app.add_subcommand(name, what)->callback([&o, n = std::string(name)] { o.command = n; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "snake3-physics: %s\nRun 'snake3-physics --help' for the options.\n",
                 e.what());
    return 2;
  }
  std::string names;
  for (const auto& c : commands) names += (names.empty() ? "" : "|") + std::string(c.first);
  if (const auto extra = app.remaining(true); !extra.empty()) {
    std::fprintf(
        stderr, "snake3-physics: unknown %s '%s'\nRun 'snake3-physics --help' for the options.\n",
        extra.front().rfind('-', 0) == 0 ? "option" : "command or argument", extra.front().c_str());
    return 2;
  }
  if (o.command.empty()) {
    std::fprintf(stderr, "snake3-physics: a command is required: %s\n", names.c_str());
    return 2;
  }
  return std::nullopt;
}

// The configuration with extra overrides (e.g. a K_n of a sweep) on top of the user's.
bool load(const Options& o, const std::vector<std::string>& extra, Setup& s) {
  std::vector<std::string> all = o.overrides;
  all.insert(all.end(), extra.begin(), extra.end());
  auto cfg = config::load_config(o.config_path, all);
  if (!cfg) {
    std::fprintf(stderr, "snake3-physics: %s\n", cfg.error().describe().c_str());
    return false;
  }
  s.cfg = cfg.value();
  auto g = config::to_gait(s.cfg);
  if (!g) {
    std::fprintf(stderr, "snake3-physics: %s\n", g.error().describe().c_str());
    return false;
  }
  s.gait = g.value();
  auto p = sim::physics::from_config(s.cfg, o.dt_s);
  if (!p) {
    std::fprintf(stderr, "snake3-physics: %s\n", p.error().describe().c_str());
    return false;
  }
  s.physics = p.value();
  return true;
}

bool run(const Setup& s, const gait::GaitParams& g, double duration_s, double rate_hz,
         tools::Trace& out) {
  tools::DriveOptions d;
  d.sample_hz = std::max(1000.0, rate_hz);
  d.duration_s = duration_s;
  d.goal_rate_hz = rate_hz;
  auto tr = tools::drive(s.physics, s.gait.robot, g, d);
  if (!tr) {
    std::fprintf(stderr, "snake3-physics: %s\n", tr.error().message.c_str());
    return false;
  }
  out = std::move(tr.value());
  return true;
}

double wave_period_s(const gait::GaitParams& g, double body_length_m) {
  return body_length_m / g.kn / std::fabs(g.wave_speed_mps);
}

// The middle joint (our numbering, 1-based): the paper's "joint 9" of its 16-link body is the
// one nearest the CoM; on 9 links joints 4 and 5 are symmetric about it.
int middle_joint(int joints) {
  return (joints + 1) / 2;
}

Series joint_series(const tools::Trace& tr, int joint1, const std::string& label, int c,
                    bool dashed = false) {
  Series s{label, tr.t_s, {}, tools::colour(c), dashed};
  for (const auto& a : tr.torque_nm) s.y.push_back(a[static_cast<std::size_t>(joint1 - 1)]);
  return s;
}

Series offset_series(const std::vector<double>& t, const std::vector<double>& y, double y0,
                     double scale, const std::string& label, int c) {
  Series s{label, t, {}, tools::colour(c), false};
  for (double v : y) s.y.push_back((v - y0) * scale);
  return s;
}

bool write(const std::string& path, const std::string& title, const std::vector<Panel>& panels) {
  const std::string err = tools::write_png(path, title, panels);
  if (!err.empty()) {
    std::fprintf(stderr, "snake3-physics: %s\n", err.c_str());
    return false;
  }
  std::printf("wrote %s\n", path.c_str());
  return true;
}

void write_csv(const std::string& path, const tools::Trace& tr) {
  std::ofstream f(path);
  f << "t_s,com_x_m,com_z_m";
  for (int j = 1; j <= tr.joints; ++j) f << ",tau" << j << "_nm";
  for (int j = 1; j <= tr.joints; ++j) f << ",phi" << j << "_rad";
  f << "\n";
  for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
    f << tr.t_s[i] << "," << tr.com_x_m[i] << "," << tr.com_z_m[i];
    for (int j = 0; j < tr.joints; ++j) f << "," << tr.torque_nm[i][static_cast<std::size_t>(j)];
    for (int j = 0; j < tr.joints; ++j) f << "," << tr.phi_rad[i][static_cast<std::size_t>(j)];
    f << "\n";
  }
}

double run_length(const Options& o, const gait::GaitParams& g, double fallback_s) {
  if (o.duration_s > 0.0) return o.duration_s;
  return g.duration_s > 0.0 ? g.duration_s : fallback_s;
}

int cmd_mjcf(const Options& o) {
  Setup s;
  if (!load(o, {}, s)) return 2;
  std::fputs(sim::physics::generate_mjcf(s.physics.body, s.physics.world).c_str(), stdout);
  return 0;
}

int cmd_crawl(const Options& o) {
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : 100.0;
  Setup s;
  if (!load(o, {}, s)) return 2;
  const gait::GaitParams& g = s.gait.gait;
  const double duration = run_length(o, g, 30.0);
  tools::Trace tr;
  if (!run(s, g, duration, rate, tr)) return 3;
  const double period = wave_period_s(g, s.gait.gait.body_length_m);
  const double v = tools::forward_speed(tr, g.ramp_s, period);
  std::printf("crawl: %s, K_n %.2f, alpha %.4f rad, wave %.3f m/s (period %.2f s), mu %.2f, %s\n",
              s.cfg.robot.name.c_str(), g.kn, g.alpha_rad, g.wave_speed_mps, period,
              s.physics.world.mu, to_string(s.cfg.robot.link_end).data());
  std::printf("travel %.1f mm in %.1f s; steady forward speed %.1f mm/s (Table 2: 105 mm/s)\n",
              (tr.com_x_m.back() - tr.com_x_m.front()) * 1000.0, duration, v * 1000.0);
  std::printf("joint  peak N·m  rms N·m  peak rate N·m/s\n");
  for (int j = 1; j <= tr.joints; ++j) {
    const auto st = tools::joint_stats(tr, j - 1, g.ramp_s);
    std::printf("%5d  %8.3f  %7.3f  %15.1f\n", j, st.peak_nm, st.rms_nm, st.peak_rate_nmps);
  }
  if (!o.csv.empty()) write_csv(o.csv, tr);
  return 0;
}

int cmd_speed(const Options& o) {
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : 100.0;
  const std::vector<double> alphas{0.35, 0.5236, 0.70};
  const std::vector<double> periods{0.75, 1.0, 1.5, 2.0, 3.35, 6.7};
  std::vector<Panel> panels(2);
  panels[0] = {
      "Forward CoM speed, K_n = 2 (physics, AX-12 model)", "wave period (s)", "speed (mm/s)", {}};
  panels[1] = {"Peak motor torque, K_n = 2", "wave period (s)", "max |tau| over joints (N·m)", {}};
  std::printf("K_n = 2; forward CoM speed over whole periods after the ramp (Table 2: 105 mm/s)\n");
  std::printf("alpha rad  period s  wave m/s  goal |phi-dot| max dps  speed mm/s  peak N·m\n");
  int c = 0;
  for (double alpha : alphas) {
    Series sp{"alpha " + std::to_string(alpha).substr(0, 5) + " rad", {}, {}, tools::colour(c)};
    Series tq = sp;
    for (double period : periods) {
      Setup s;
      const double wave = 0.67 / 2.0 / period;
      if (!load(o,
                {"gait.kn=2", "gait.alpha=" + std::to_string(alpha),
                 "gait.wave_speed=" + std::to_string(wave), "gait.profile=continuous",
                 "gait.duration=0"},
                s)) {
        return 2;
      }
      gait::GaitParams g = s.gait.gait;
      const double p = wave_period_s(g, g.body_length_m);
      const double duration = g.ramp_s + p + std::max(3.0, std::ceil(12.0 / p)) * p;
      tools::Trace tr;
      if (!run(s, g, duration, rate, tr)) return 3;
      const double v = tools::forward_speed(tr, g.ramp_s, p);
      double peak = 0.0;
      for (int j = 0; j < tr.joints; ++j) {
        peak = std::max(peak, tools::joint_stats(tr, j, g.ramp_s).peak_nm);
      }
      const double n = s.gait.robot.links;
      const double phi_dot = 2.0 * alpha * std::sin(g.kn * M_PI / n) * 2.0 * M_PI / p;
      std::printf(
          "%9.4f  %8.2f  %8.3f  %22.0f  %10.1f  %8.3f%s\n", alpha, p, g.wave_speed_mps,
          phi_dot * 180.0 / M_PI, v * 1000.0, peak,
          phi_dot * 180.0 / M_PI > s.gait.limits.max_joint_speed_dps ? "  (> 360 dps)" : "");
      sp.x.push_back(p);
      sp.y.push_back(v * 1000.0);
      tq.x.push_back(p);
      tq.y.push_back(peak);
    }
    panels[0].series.push_back(sp);
    panels[1].series.push_back(tq);
    ++c;
  }
  panels[0].series.push_back({"Table 2: 105 mm/s",
                              {periods.front(), periods.back()},
                              {105.0, 105.0},
                              tools::colour(7),
                              true});
  panels[1].series.push_back({"AX-12 stall 1.5 N·m",
                              {periods.front(), periods.back()},
                              {1.5, 1.5},
                              tools::colour(7),
                              true});
  std::filesystem::create_directories(o.out_dir);
  return write(o.out_dir + "/physics-speed.png", "FUM Snake-3 on MuJoCo: speed against the wave",
               panels)
             ? 0
             : 3;
}

int cmd_fig14(const Options& o) {
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : 1000.0;
  const std::vector<std::string> kns{"1", "1.5", "2"};
  std::vector<Panel> panels(3);
  panels[0] = {"(a) CoM forward travel", "t (s)", "X_C - X_C(0) (mm)", {}};
  panels[1] = {"(b) CoM height", "t (s)", "Z_C (mm)", {}};
  std::printf(
      "K_n   travel mm  mean speed mm/s  Z_C min..max mm  joint %s peak N·m  peak rate N·m/s "
      "(flat)\n",
      "m");
  int c = 0;
  int mid = 0;
  for (const auto& kn : kns) {
    Setup s;
    if (!load(o, {"gait.kn=" + kn}, s)) return 2;
    gait::GaitParams g = s.gait.gait;
    const double duration = run_length(o, g, 20.0);
    tools::Trace tr;
    if (!run(s, g, duration, rate, tr)) return 3;
    Setup flat;
    if (!load(o, {"gait.kn=" + kn, "robot.link_end=flat"}, flat)) return 2;
    tools::Trace trf;
    if (!run(flat, g, duration, rate, trf)) return 3;
    mid = middle_joint(tr.joints);
    const auto st = tools::joint_stats(trf, mid - 1, g.ramp_s);
    double zmin = 1e9, zmax = -1e9;
    for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
      if (tr.t_s[i] < g.ramp_s) continue;
      zmin = std::min(zmin, tr.com_z_m[i]);
      zmax = std::max(zmax, tr.com_z_m[i]);
    }
    const double travel = tr.com_x_m.back() - tr.com_x_m.front();
    std::printf("%-4s  %9.1f  %15.1f  %6.1f..%-6.1f  %14.3f  %15.1f\n", kn.c_str(), travel * 1e3,
                travel / duration * 1e3, zmin * 1e3, zmax * 1e3, st.peak_nm, st.peak_rate_nmps);
    panels[0].series.push_back(
        offset_series(tr.t_s, tr.com_x_m, tr.com_x_m.front(), 1e3, "K_n = " + kn, c));
    panels[1].series.push_back(offset_series(tr.t_s, tr.com_z_m, 0.0, 1e3, "K_n = " + kn, c));
    panels[2].series.push_back(joint_series(trf, mid, "K_n = " + kn, c));
    ++c;
  }
  panels[2].title = "(c) torque of joint " + std::to_string(mid) + " (middle), flat links";
  panels[2].xlabel = "t (s)";
  panels[2].ylabel = "tau (N·m)";
  std::filesystem::create_directories(o.out_dir);
  return write(o.out_dir + "/physics-fig14.png",
               "Paper Fig. 14, ours: K_n = 1, 1.5, 2 on the MuJoCo model", panels)
             ? 0
             : 3;
}

int cmd_fig7(const Options& o) {
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : 1000.0;
  Setup s;
  if (!load(o, {}, s)) return 2;
  const gait::GaitParams& g = s.gait.gait;
  const double duration = run_length(o, g, 20.0);
  gait::GaitParams planned = g;
  if (planned.profile == gait::Profile::kContinuous && planned.duration_s <= 0.0) {
    planned.duration_s = duration;  // the planner needs a finite horizon
  }
  // The Lagrange model of gait/ for the same gait, at 100 Hz (limits not enforced here: the
  // comparison wants the torques whatever they are).
  const double plan_hz = 100.0;
  const gait::PlanResult pr =
      gait::plan(s.gait.robot, planned, s.gait.contact, s.gait.limits, plan_hz);
  const gait::Plan& plan = pr.plan;
  tools::Trace tr;
  if (!run(s, planned, duration, rate, tr)) return 3;
  const int mid = middle_joint(tr.joints);
  std::printf(
      "joint torques, physics (MuJoCo, AX-12 law) against the Lagrange model (gait plan)\n");
  std::printf(
      "%s, K_n %.2f, alpha %.4f rad, wave %.3f m/s, mu %.2f, %s ends, %.0f s, from t = %.1f s\n",
      s.cfg.robot.name.c_str(), g.kn, g.alpha_rad, g.wave_speed_mps, s.physics.world.mu,
      to_string(s.cfg.robot.link_end).data(), duration, g.ramp_s);
  std::printf(
      "joint  peak physics N·m  peak Lagrange N·m  RMS physics  RMS Lagrange  RMS diff N·m\n");
  std::vector<Series> lag(static_cast<std::size_t>(tr.joints)), phy(lag.size());
  for (int j = 0; j < tr.joints; ++j) {
    double pp = 0, pl = 0, sp = 0, sl = 0, sd = 0;
    int n = 0;
    Series& ls = lag[static_cast<std::size_t>(j)];
    Series& ps = phy[static_cast<std::size_t>(j)];
    for (std::size_t k = 0; k < plan.size(); ++k) {
      const double t = plan.t(k);
      const auto i = static_cast<std::size_t>(std::llround(t / tr.sample_dt_s));
      if (i >= tr.t_s.size()) break;
      const double tl = plan.tau(k, j);
      const double tp = tr.torque_nm[i][static_cast<std::size_t>(j)];
      ls.x.push_back(t);
      ls.y.push_back(tl);
      if (t < g.ramp_s) continue;
      pp = std::max(pp, std::fabs(tp));
      pl = std::max(pl, std::fabs(tl));
      sp += tp * tp;
      sl += tl * tl;
      sd += (tp - tl) * (tp - tl);
      ++n;
    }
    for (std::size_t i = 0; i < tr.t_s.size(); i += 10) {
      ps.x.push_back(tr.t_s[i]);
      ps.y.push_back(tr.torque_nm[i][static_cast<std::size_t>(j)]);
    }
    const double dn = std::max(1, n);
    std::printf("%5d  %16.3f  %17.3f  %11.3f  %12.3f  %12.3f\n", j + 1, pp, pl, std::sqrt(sp / dn),
                std::sqrt(sl / dn), std::sqrt(sd / dn));
  }
  if (pr.violation) std::printf("planner: %s\n", config::describe(*pr.violation).c_str());
  std::vector<Panel> panels;
  for (int j : {mid, 1, tr.joints}) {
    Series a = phy[static_cast<std::size_t>(j - 1)];
    a.label = "physics (MuJoCo + AX-12 law)";
    a.colour = tools::colour(0);
    Series b = lag[static_cast<std::size_t>(j - 1)];
    b.label = "Lagrange model (gait plan)";
    b.colour = tools::colour(1);
    b.dashed = true;
    panels.push_back({"joint " + std::to_string(j) + (j == mid ? " (middle)" : ""),
                      "t (s)",
                      "tau (N·m)",
                      {a, b}});
  }
  std::filesystem::create_directories(o.out_dir);
  return write(o.out_dir + "/physics-fig7.png",
               "Paper Fig. 7, ours: joint torque, physics against the Lagrange model", panels)
             ? 0
             : 3;
}

int cmd_fig11(const Options& o) {
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : 1000.0;
  std::vector<Panel> panels(2);
  Setup rounded, flat;
  if (!load(o, {"robot.link_end=rounded"}, rounded) || !load(o, {"robot.link_end=flat"}, flat)) {
    return 2;
  }
  const gait::GaitParams g = rounded.gait.gait;
  const double duration = run_length(o, g, 20.0);
  tools::Trace tr_r, tr_f;
  if (!run(rounded, g, duration, rate, tr_r) || !run(flat, g, duration, rate, tr_f)) {
    return 3;
  }
  const int mid = middle_joint(tr_r.joints);
  std::printf("link end: flat vs rounded, K_n %.2f, alpha %.4f rad, wave %.3f m/s, %.0f s\n", g.kn,
              g.alpha_rad, g.wave_speed_mps, duration);
  std::printf(
      "joint  flat peak  rounded peak N·m  flat rate  rounded rate N·m/s (max; 99th pct)\n");
  double worst_f = 0, worst_r = 0, rate_f = 0, rate_r = 0, p99_f = 0, p99_r = 0;
  for (int j = 1; j <= tr_r.joints; ++j) {
    const auto f = tools::joint_stats(tr_f, j - 1, g.ramp_s);
    const auto r = tools::joint_stats(tr_r, j - 1, g.ramp_s);
    worst_f = std::max(worst_f, f.peak_nm);
    worst_r = std::max(worst_r, r.peak_nm);
    rate_f = std::max(rate_f, f.peak_rate_nmps);
    rate_r = std::max(rate_r, r.peak_rate_nmps);
    p99_f = std::max(p99_f, f.p99_rate_nmps);
    p99_r = std::max(p99_r, r.p99_rate_nmps);
    std::printf("%5d  %9.3f  %16.3f  %5.1f; %5.1f  %11.1f; %5.1f\n", j, f.peak_nm, r.peak_nm,
                f.peak_rate_nmps, f.p99_rate_nmps, r.peak_rate_nmps, r.p99_rate_nmps);
  }
  std::printf(
      "all joints: peak %.3f -> %.3f N·m (%+.0f %%), peak rate %.1f -> %.1f N·m/s (%+.0f %%)\n",
      worst_f, worst_r, (worst_r / worst_f - 1) * 100, rate_f, rate_r, (rate_r / rate_f - 1) * 100);
  std::printf("all joints: 99th-percentile rate %.1f -> %.1f N·m/s (%+.0f %%)\n", p99_f, p99_r,
              (p99_r / p99_f - 1) * 100);
  const double travel_f = tr_f.com_x_m.back() - tr_f.com_x_m.front();
  const double travel_r = tr_r.com_x_m.back() - tr_r.com_x_m.front();
  std::printf("travel: flat %.1f mm, rounded %.1f mm\n", travel_f * 1e3, travel_r * 1e3);
  panels[0] = {"torque of joint " + std::to_string(mid) + " (middle)",
               "t (s)",
               "tau (N·m)",
               {joint_series(tr_f, mid, "flat link ends", 1),
                joint_series(tr_r, mid, "rounded link ends", 0)}};
  Series rf{"flat link ends", {}, {}, tools::colour(1)};
  Series rr{"rounded link ends", {}, {}, tools::colour(0)};
  for (std::size_t i = 1; i < tr_r.t_s.size(); ++i) {
    const auto k = static_cast<std::size_t>(mid - 1);
    rf.x.push_back(tr_f.t_s[i]);
    rf.y.push_back((tr_f.torque_nm[i][k] - tr_f.torque_nm[i - 1][k]) / tr_f.sample_dt_s);
    rr.x.push_back(tr_r.t_s[i]);
    rr.y.push_back((tr_r.torque_nm[i][k] - tr_r.torque_nm[i - 1][k]) / tr_r.sample_dt_s);
  }
  panels[1] = {"rate of change of that torque (impacts)", "t (s)", "d tau / dt (N·m/s)", {rf, rr}};
  std::filesystem::create_directories(o.out_dir);
  return write(o.out_dir + "/physics-fig11.png",
               "Paper Fig. 11, ours: flat against rounded link ends (MuJoCo)", panels)
             ? 0
             : 3;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const auto done = parse(argc, argv, o)) return *done;
  if (o.command == "mjcf") return cmd_mjcf(o);
  if (o.command == "crawl") return cmd_crawl(o);
  if (o.command == "speed") return cmd_speed(o);
  if (o.command == "fig7") return cmd_fig7(o);
  if (o.command == "fig11") return cmd_fig11(o);
  return cmd_fig14(o);
}
