// snake3 tune's evaluation (tune.hpp, docs/tuner.md); the box is tune_box.cpp's, the search
// tune_search.cpp's.
#include "tune/tune.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>

#include "cli/connection.hpp"
#include "cli/exit_codes.hpp"
#include "run/physics_run.hpp"
#include "run/runtime.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/plan_advice.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::app {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kFeasibleSlack = 1e-3;     // a broken limit counts at least this much
constexpr double kNoTravelObjective = 1e6;  // cost of transport of a body that did not go

// MuJoCo's XML loader (mj_loadXML, inside make_physics_load_model) is not documented as
// thread-safe in 2.2.2: the models are built one at a time, then each evaluation steps its own.
std::mutex& model_build_mutex() {
  static std::mutex m;
  return m;
}

void set_objective(TuneEvaluation& e, TuneObjective objective) {
  if (objective == TuneObjective::kSpeed) {
    e.objective = 0.0 - e.speed_mps * 1e3;  // mm/s, minimised (0 - 0 = +0 in the CSV)
  } else {
    e.objective = std::isfinite(e.cost_of_transport) ? e.cost_of_transport : kNoTravelObjective;
  }
}

// Raises the constraint to `g` with `limit` as the binding one when it is the worst so far.
void bind(TuneEvaluation& e, double g, TuneLimit limit) {
  if (g > 0) e.broken |= 1U << static_cast<unsigned>(limit);
  if (g > e.constraint || e.binding == TuneLimit::kNone) {
    if (g > e.constraint) e.constraint = g;
    if (g > 0) e.binding = limit;
  }
}

void mark(TuneEvaluation& e, TuneLimit limit) {
  e.constraint = std::max(e.constraint, kFeasibleSlack);
  e.binding = limit;
  e.broken |= 1U << static_cast<unsigned>(limit);
}

config::Config with_gait(const config::Config& base, const TuneVector& x) {
  config::Config cfg = base;
  cfg.gait.alpha_rad = x[0];
  cfg.gait.kn = x[1];
  cfg.gait.wave_speed_mps = x[2];
  cfg.sim.backend = config::SimBackend::kPhysics;
  return cfg;
}

// One body's run: the physics world of `body` (its link masses, floor friction and servo
// strength) behind the bus, the firmware with the nominal configuration `cfg` - the robot does
// not know its body is not the model - for `duration` s of gait.
}  // namespace

TuneBodyRun tune_run_body(const config::Config& base, const TuneVector& x, const TuneBody& body,
                          double duration, TuneObjective objective) {
  const config::Config cfg = with_gait(base, x);
  TuneBodyRun b;
  config::Config world = cfg;
  for (auto& m : world.robot.link_mass_kg) m *= body.mass_scale;
  for (auto& i : world.robot.inertia_kgm2) i *= body.mass_scale;  // a uniformly heavier link
  world.contact.mu = body.mu;
  // The physics motor's stall torque is limits.max_torque_nm (from_config): a weaker torque
  // constant is a servo that delivers less for the same duty.
  world.limits.max_torque_nm *= body.torque_scale;
  b.usable_nm = cfg.limits.max_torque_nm * (1.0 - cfg.limits.torque_margin) * body.torque_scale;

  ConnectionFlags flags;
  flags.sim = true;
  std::string error;
  int code = kExitUsage;
  std::unique_ptr<Connection> conn;
  {
    const std::lock_guard lock(model_build_mutex());
    conn = Connection::from_flags(flags, world, error, code);
  }
  if (!conn) {
    b.note = error;
    b.run_exit = code;
    return b;
  }
  RunOptions opt;
  opt.duration_s = duration;
  opt.port_path = conn->path();
  opt.baud = conn->baud();
  opt.lossless_telemetry = true;
  opt.realtime_priority = false;
  opt.status_line = false;
  opt.handle_signals = false;
  PhysicsProbe probe(*conn, world, duration);
  opt.on_tick = probe.hook();
  Robot robot(conn->port(), conn->clock(), conn->pin(), cfg, opt);
  b.run_exit = robot.run();
  const RunSummary& s = robot.summary();
  double load = 0;
  for (const auto& j : s.joints) {
    b.peak_load_nm.push_back(j.peak_load_nm);
    load = std::max(load, j.peak_load_nm);
  }
  const SteadyMeasure& m = probe.measure();
  b.speed_mps = m.speed_mps();
  b.travel_m = m.travel_m;
  b.cost_of_transport = m.cost_of_transport();
  if (b.run_exit != kExitOk || !m.complete) {
    b.note = !s.fault_text.empty()
                 ? s.fault_text
                 : fmt::format("the run ended with exit {} ({})", b.run_exit, s.outcome);
  }
  b.feasible = b.run_exit == kExitOk && m.complete && load <= b.usable_nm &&
               (objective != TuneObjective::kCostOfTransport || std::isfinite(b.cost_of_transport));
  return b;
}

const char* csv_name(TunePhase p) {
  switch (p) {
    case TunePhase::kOwn:
      return "own";
    case TunePhase::kDesign:
      return "design";
    case TunePhase::kModel:
      return "model";
    case TunePhase::kRefine:
      return "refine";
    case TunePhase::kConfirm:
      return "confirm";
    case TunePhase::kSingle:
      return "single";
  }
  return "?";
}

std::vector<TuneBody> tune_bodies(const config::Config& cfg, bool robust) {
  const double mu = cfg.contact.mu;
  if (!robust) return {TuneBody{"nominal", 1.0, mu, 1.0}};
  // The corners of the box around the model, servos 10 % weaker in each (an ageing servo only
  // loses torque), the heavier bodies first: they fail first, and a candidate stops at the
  // first body that fails. The nominal body last, for the comparison.
  return {
      TuneBody{"links +10 %, mu 0.5, servo -10 %", 1.1, 0.5, 0.9},
      TuneBody{"links +10 %, mu 0.2, servo -10 %", 1.1, 0.2, 0.9},
      TuneBody{"links -10 %, mu 0.5, servo -10 %", 0.9, 0.5, 0.9},
      TuneBody{"links -10 %, mu 0.2, servo -10 %", 0.9, 0.2, 0.9},
      TuneBody{"nominal", 1.0, mu, 1.0},
  };
}

double screen_duration(const config::Config& cfg, const TuneVector& x) {
  const double period = cfg.gait.body_length_m / (x[1] * x[2]);
  const double k = std::max(1.0, std::ceil(kScreenWindowS / period - 1e-9));
  const double d = 2.0 * cfg.gait.ramp_s + cfg.tune.settle_s + k * period;
  return std::min(cfg.tune.duration_s, d);
}

bool tune_plan(const config::Config& base, const TuneVector& x, TuneEvaluation& e) {
  e.x = x;
  const config::Config cfg = with_gait(base, x);
  const double duration = cfg.tune.duration_s;
  e.period_s = cfg.gait.body_length_m / (cfg.gait.kn * cfg.gait.wave_speed_mps);
  e.constraint = -std::numeric_limits<double>::infinity();
  e.cost_of_transport = std::numeric_limits<double>::infinity();

  // The planner's check as `snake3 run --duration tune.duration` makes it (runtime_plan.cpp).
  auto inputs = config::to_gait(cfg);
  if (!inputs) {
    e.note = inputs.error().describe();
    e.binding = TuneLimit::kJointRange;
    e.broken |= 1U << static_cast<unsigned>(e.binding);
    e.constraint = 1.0;
    return false;
  }
  inputs->gait.duration_s = duration;
  gait::RunSpan span;
  span.stop_ramp_s = std::min(1.0, inputs->gait.ramp_s);
  const gait::Limits& lim = inputs->limits;
  const gait::Check c = gait::check(inputs->robot, inputs->gait, inputs->contact, lim, span);
  const double range_rad = lim.joint_range_deg / 2.0 / kDegPerRad;
  const double speed_radps = lim.max_joint_speed_dps / kDegPerRad;
  const double usable = lim.usable_torque_nm();
  double angle = 0, speed = 0, torque = 0;
  e.peak_predicted_nm.clear();
  for (const auto& p : c.peaks) {
    angle = std::max(angle, p.angle_rad);
    speed = std::max(speed, p.speed_radps);
    torque = std::max(torque, p.torque_nm);
    e.peak_predicted_nm.push_back(p.torque_nm);
  }
  e.angle_margin_deg = (range_rad - angle) * kDegPerRad;
  e.speed_margin_dps = (speed_radps - speed) * kDegPerRad;
  e.torque_margin_nm = usable - torque;
  e.stability_margin_m = c.min_stability_margin_m;
  bind(e, angle / range_rad - 1.0, TuneLimit::kJointRange);
  bind(e, speed / speed_radps - 1.0, TuneLimit::kJointSpeed);
  bind(e, torque / usable - 1.0, TuneLimit::kJointTorque);
  const double length = cfg.gait.body_length_m;
  if (lim.check_stability) {
    // Scaled by a tenth of the body: a margin of L/10 counts as much as a limit's full value.
    bind(e, -c.min_stability_margin_m / (0.1 * length), TuneLimit::kStability);
  }
  if (c.violation) {
    using K = gait::Violation::Kind;
    const TuneLimit l = c.violation->kind == K::kJointRange   ? TuneLimit::kJointRange
                        : c.violation->kind == K::kJointSpeed ? TuneLimit::kJointSpeed
                        : c.violation->kind == K::kStability  ? TuneLimit::kStability
                                                              : TuneLimit::kJointTorque;
    const double ratio = c.violation->limit > 0 && c.violation->kind != K::kStability
                             ? c.violation->value / c.violation->limit - 1.0
                             : 0.0;
    e.constraint = std::max({e.constraint, ratio, kFeasibleSlack});
    e.binding = l;
    e.broken |= 1U << static_cast<unsigned>(l);
    e.note = config::describe(*c.violation);
    return false;
  }
  e.planner_ok = true;
  return true;
}

TuneEvaluation tune_evaluate(const config::Config& base, const TuneVector& x,
                             TuneObjective objective, double run_s,
                             const std::vector<TuneBody>& bodies) {
  TuneEvaluation e;
  if (!tune_plan(base, x, e)) {
    set_objective(e, objective);
    return e;
  }
  const std::vector<TuneBody> nominal = tune_bodies(base, false);
  const std::vector<TuneBody>& list = bodies.empty() ? nominal : bodies;
  e.run_s = run_s > 0 ? run_s : base.tune.duration_s;
  for (const TuneBody& body : list) {
    e.bodies.push_back(tune_run_body(base, x, body, e.run_s, objective));
    if (!e.bodies.back().feasible) break;  // the candidate fails; the other bodies need no run
  }
  tune_combine(e, objective);
  return e;
}

void tune_combine(TuneEvaluation& e, TuneObjective objective) {
  e.ran = !e.bodies.empty();
  if (!e.ran) return;
  // The worst body: the first that failed, else the slowest (the costliest for that objective).
  int worst = 0;
  for (std::size_t i = 0; i < e.bodies.size(); ++i) {
    const TuneBodyRun& b = e.bodies[i];
    const TuneBodyRun& w = e.bodies[static_cast<std::size_t>(worst)];
    if (!b.feasible) {
      worst = static_cast<int>(i);
      break;
    }
    const bool worse = objective == TuneObjective::kSpeed
                           ? b.speed_mps < w.speed_mps
                           : b.cost_of_transport > w.cost_of_transport;
    if (worse) worst = static_cast<int>(i);
  }
  e.worst_body = worst;
  const TuneBodyRun& w = e.bodies[static_cast<std::size_t>(worst)];
  e.run_exit = w.run_exit;
  e.speed_mps = w.speed_mps;
  e.travel_m = w.travel_m;
  e.cost_of_transport = w.cost_of_transport;
  // The loads of the body nearest its servos' limit; the margin the least over the bodies.
  double ratio = -1;
  e.load_margin_nm = std::numeric_limits<double>::infinity();
  for (const TuneBodyRun& b : e.bodies) {
    const double load = b.peak_load_nm.empty()
                            ? 0.0
                            : *std::max_element(b.peak_load_nm.begin(), b.peak_load_nm.end());
    e.load_margin_nm = std::min(e.load_margin_nm, b.usable_nm - load);
    if (b.usable_nm > 0 && load / b.usable_nm > ratio) {
      ratio = load / b.usable_nm;
      e.peak_load_nm = b.peak_load_nm;
    }
  }
  bind(e, ratio - 1.0, TuneLimit::kMeasuredLoad);
  if (w.run_exit != kExitOk || !w.note.empty()) {
    mark(e, TuneLimit::kServoAlarm);
    e.note = e.bodies.size() > 1 ? fmt::format("body {}: {}", worst + 1, w.note) : w.note;
  } else if (objective == TuneObjective::kCostOfTransport && !std::isfinite(e.cost_of_transport)) {
    mark(e, TuneLimit::kNoTravel);
  }
  e.feasible = e.constraint <= 0.0 && std::all_of(e.bodies.begin(), e.bodies.end(),
                                                  [](const TuneBodyRun& b) { return b.feasible; });
  if (e.feasible) {
    e.binding = TuneLimit::kNone;
    e.broken = 0;
  } else if (e.constraint <= 0.0) {
    mark(e, TuneLimit::kMeasuredLoad);
  }
  set_objective(e, objective);
}

}  // namespace snake3::app
