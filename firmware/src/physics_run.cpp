#include "physics_run.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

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
  }
  return s;
#else
  return {};
#endif
}

}  // namespace snake3::app
