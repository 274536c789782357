#include "run/physics_run.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cli/exit_codes.hpp"

#if defined(SNAKE3_HAVE_PHYSICS)
#include "snake3/physics/physics_load_model.hpp"
#endif

namespace snake3::app {

TelemetryExtra physics_telemetry([[maybe_unused]] Connection& conn) {
  TelemetryExtra e;
#if defined(SNAKE3_HAVE_PHYSICS)
  sim::physics::PhysicsLoadModel* p = conn.physics();
  if (p == nullptr) return e;
  e.columns = {"com_x_m", "com_z_m"};
  e.sample = [p](std::span<double> out) {
    const sim::physics::Vec3 c = p->com();
    out[0] = c.x;
    out[1] = c.z;
  };
#endif
  return e;
}

std::optional<SteadyWindow> steady_window(const config::Config& cfg, double duration_s) {
  if (cfg.gait.profile != config::Profile::kContinuous || !(duration_s > 0)) return std::nullopt;
  SteadyWindow w{cfg.gait.ramp_s + cfg.tune.settle_s, duration_s - cfg.gait.ramp_s};
  if (!(w.end_s > w.begin_s)) return std::nullopt;
  return w;
}

double SteadyMeasure::cost_of_transport() const {
  if (!(travel_m > 0) || !(weight_n > 0)) return std::numeric_limits<double>::infinity();
  return work_j / (weight_n * travel_m);
}

PhysicsProbe::PhysicsProbe([[maybe_unused]] Connection& conn, const config::Config& cfg,
                           double duration_s)
    : window_(steady_window(cfg, duration_s)) {
#if defined(SNAKE3_HAVE_PHYSICS)
  model_ = conn.physics();
#endif
  m_.weight_n = cfg.robot.total_mass_kg() * cfg.contact.gravity_mps2;
  const double body =
      cfg.gait.body_length_m > 0 ? cfg.gait.body_length_m : cfg.robot.total_length_m();
  if (cfg.gait.kn > 0 && cfg.gait.wave_speed_mps != 0) {
    m_.period_s = body / cfg.gait.kn / std::fabs(cfg.gait.wave_speed_mps);
  }
  tick_s_ = 1.0 / cfg.loop.rate_hz;
}

std::function<void(double)> PhysicsProbe::hook() {
  if (!active()) return {};
  return [this](double t_s) { on_tick(t_s); };
}

void PhysicsProbe::on_tick([[maybe_unused]] double t_s) {
#if defined(SNAKE3_HAVE_PHYSICS)
  if (t_s < window_->begin_s || t_s > window_->end_s + 1e-9) return;
  const double x = model_->com().x;
  const double w = model_->world().mechanical_work_j();
  if (!started_) {
    started_ = true;
    x0_ = x;
    w0_ = w;
    m_.t0_s = t_s;
  }
  m_.t1_s = t_s;
  m_.travel_m = x - x0_;
  m_.work_j = w - w0_;
  // Complete once the last tick at or before the window's end has been seen.
  m_.complete = window_->end_s - t_s < 1.5 * tick_s_;
#endif
}

TerrainProbe::TerrainProbe([[maybe_unused]] Connection& conn, const config::Config& cfg) {
#if defined(SNAKE3_HAVE_PHYSICS)
  model_ = conn.physics();
#endif
  axis_height_m_ = cfg.robot.joint_axis_height_m;
  links_ = cfg.robot.links;
  const double body =
      cfg.gait.body_length_m > 0 ? cfg.gait.body_length_m : cfg.robot.total_length_m();
  if (cfg.gait.kn > 0 && cfg.gait.wave_speed_mps != 0) {
    period_s_ = body / cfg.gait.kn / std::fabs(cfg.gait.wave_speed_mps);
  }
  const double link = cfg.robot.link_length_m.empty() ? 0.0 : cfg.robot.link_length_m.front();
  for (const auto& f : cfg.terrain) {
    FeatureMeasure m;
    m.gap = f.kind == config::TerrainFeatureConfig::Kind::kGap;
    m.begin_m = m.gap ? f.at_m : f.at_m - link;
    m.end_m = m.gap ? f.at_m + f.size_m : f.at_m + link;
    m.lowest_z_m = std::numeric_limits<double>::infinity();
    features_.push_back(m);
  }
}

bool TerrainProbe::failed() const {
  return std::any_of(features_.begin(), features_.end(),
                     [](const FeatureMeasure& m) { return m.touched_bottom; });
}

void TerrainProbe::on_tick([[maybe_unused]] double t_s) {
#if defined(SNAKE3_HAVE_PHYSICS)
  if (!active()) return;
  auto& w = model_->world();
  const double head_x = w.axis_point(0).x;
  const double tail_x = w.axis_point(links_).x;
  const bool bottom = w.touches_bottom();
  if (!started_) {
    started_ = true;
    head_start_m_ = head_x;
  }
  for (auto& m : features_) {
    const bool at = head_x > m.begin_m && tail_x < m.end_m;
    m.engaged_at_end = at;
    if (!m.head_across && head_x > m.end_m) {
      m.head_across = true;
      m.head_across_t_s = t_s;
    }
    if (!m.across && tail_x > m.end_m) {
      m.across = true;
      m.across_t_s = t_s;
      m.head_at_across_m = head_x;
    }
    if (!at) continue;
    m.reached = true;
    for (int p = 0; p <= links_; ++p) {
      const auto q = w.axis_point(p);
      if (q.x > m.begin_m && q.x < m.end_m) {
        m.lowest_z_m = std::min(m.lowest_z_m, q.z - axis_height_m_);
      }
    }
    for (int j = 0; j < w.joints(); ++j) {
      const double load = std::fabs(w.joint(j).demand_nm);
      if (load > m.peak_load_nm) {
        m.peak_load_nm = load;
        m.peak_joint = j + 1;
      }
    }
    if (bottom && m.gap && !m.touched_bottom) {
      m.touched_bottom = true;
      m.bottom_t_s = t_s;
    }
  }
#endif
}

std::string TerrainProbe::summary(const config::Config& cfg, int exit_code) const {
  std::string s;
  if (!active()) return s;
  for (std::size_t i = 0; i < features_.size(); ++i) {
    const FeatureMeasure& m = features_[i];
    const auto& f = cfg.terrain[i];
    std::string line =
        fmt::format("terrain[{}].{} ({}): ", i, m.gap ? "gap" : "step",
                    m.gap ? fmt::format("{:.3f} m wide at {:.2f} m", f.size_m, f.at_m)
                          : fmt::format("{:.3f} m {} at {:.2f} m", std::fabs(f.size_m),
                                        f.size_m > 0 ? "up" : "down", f.at_m));
    if (m.across) {
      line += fmt::format("crossed at {:.2f} s (head across at {:.2f} s)", m.across_t_s,
                          m.head_across_t_s);
      // What a crossing.stride that times this crossing's end would be: the head's mean travel
      // per wave period from the start until the tail was across.
      if (period_s_ > 0 && m.across_t_s > 0) {
        line += fmt::format("; the head's mean stride until then {:.4f} m per wave cycle",
                            (m.head_at_across_m - head_start_m_) / m.across_t_s * period_s_);
      }
    } else if (m.head_across) {
      line += fmt::format("not crossed (head across at {:.2f} s, tail not yet)", m.head_across_t_s);
    } else {
      line += m.reached ? "not crossed (head not across)" : "not reached";
    }
    if (m.reached) {
      line += fmt::format(
          "; lowest body point over it {:.3f} m; peak measured load {:.3f} N·m "
          "(joint {})",
          std::isfinite(m.lowest_z_m) ? m.lowest_z_m : 0.0, m.peak_load_nm, m.peak_joint);
    }
    if (m.touched_bottom) {
      line += fmt::format("; FAILED: the body touched the gap's bottom at {:.2f} s", m.bottom_t_s);
    }
    if (exit_code == kExitFault && m.engaged_at_end) {
      line += "; FAILED: the run stopped on a fault during it";
    }
    s += line + "\n";
  }
  return s;
}

LiftProbe::LiftProbe([[maybe_unused]] Connection& conn, const config::Config& cfg) {
#if defined(SNAKE3_HAVE_PHYSICS)
  model_ = conn.physics();
#endif
  axis_height_m_ = cfg.robot.joint_axis_height_m;
  const auto& ms = cfg.maneuvers;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    if (ms[i].kind != config::ManeuverConfig::Kind::kLiftHead) continue;
    LiftMeasure m;
    m.index = static_cast<int>(i);
    m.links = ms[i].links;
    m.from_s = ms[i].at_s + ms[i].ramp_s;
    m.to_s = i + 1 < ms.size() ? ms[i + 1].at_s : std::numeric_limits<double>::infinity();
    lifts_.push_back(m);
  }
}

void LiftProbe::on_tick([[maybe_unused]] double t_s) {
#if defined(SNAKE3_HAVE_PHYSICS)
  if (!active()) return;
  auto& w = model_->world();
  for (auto& m : lifts_) {
    if (t_s < m.from_s || t_s > m.to_s) continue;
    const double head = w.axis_point(0).z - axis_height_m_;
    double lifted = head;
    for (int p = 1; p < m.links; ++p) lifted = std::min(lifted, w.axis_point(p).z - axis_height_m_);
    if (!m.seen) {
      m.seen = true;
      m.head_min_m = m.head_max_m = head;
      m.lifted_min_m = lifted;
    }
    m.head_min_m = std::min(m.head_min_m, head);
    m.head_max_m = std::max(m.head_max_m, head);
    m.lifted_min_m = std::min(m.lifted_min_m, lifted);
  }
#endif
}

std::string LiftProbe::summary() const {
  std::string s;
  if (!active()) return s;
  for (const auto& m : lifts_) {
    if (!m.seen) {
      s += fmt::format("physics: head lift maneuvers[{}]: never held (the run ended before)\n",
                       m.index);
      continue;
    }
    s += fmt::format(
        "physics: head lift maneuvers[{}]: over the hold the head tip {:.3f}..{:.3f} m above the "
        "floor, the lifted links at least {:.3f} m\n",
        m.index, m.head_min_m, m.head_max_m, m.lifted_min_m);
  }
  return s;
}

std::string physics_summary([[maybe_unused]] Connection& conn,
                            [[maybe_unused]] const PhysicsProbe* probe) {
#if defined(SNAKE3_HAVE_PHYSICS)
  sim::physics::PhysicsLoadModel* p = conn.physics();
  if (p == nullptr) return {};
  const sim::physics::Vec3 c = p->com();
  const double travel = c.x - p->start_com().x;
  const double t = p->time_s();
  // +x is head first: the words follow the sign, the distance is a magnitude.
  const char* const way = travel > 0.0 ? "head first" : travel < 0.0 ? "tail first" : "nowhere";
  std::string s =
      fmt::format("physics: CoM travelled {:.1f} mm {} in {:.2f} s simulated (mean {:.1f} mm/s)\n",
                  std::fabs(travel) * 1e3, way, t, t > 0 ? std::fabs(travel) / t * 1e3 : 0.0);
  if (probe != nullptr && probe->active() && probe->measure().t1_s > probe->measure().t0_s) {
    const SteadyMeasure& m = probe->measure();
    const double cot = m.cost_of_transport();
    s += fmt::format(
        "physics: steady speed {:.1f} mm/s over gait time {:.2f}..{:.2f} s (CoM x {:+.1f} mm; "
        "cost of transport {}){}\n",
        m.speed_mps() * 1e3, m.t0_s, m.t1_s, m.travel_m * 1e3,
        std::isfinite(cot) ? fmt::format("{:.3f}", cot) : std::string("- (no head-first travel)"),
        m.complete ? "" : " (run ended before the window's end)");
    if (m.period_s > 0) {
      s += fmt::format(
          "physics: stride {:.4f} m per wave cycle (the steady speed x the {:.2f} s wave period; "
          "crossing.stride)\n",
          m.speed_mps() * m.period_s, m.period_s);
    }
  }
  return s;
#else
  return {};
#endif
}

}  // namespace snake3::app
