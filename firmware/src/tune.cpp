// snake3 tune's evaluation and search (tune.hpp, docs/tuner.md); the box is tune_box.cpp's.
#include "tune.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <thread>

#include "connection.hpp"
#include "exit_codes.hpp"
#include "physics_run.hpp"
#include "runtime.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/plan_advice.hpp"
#include "snake3/gait/plan.hpp"

#if defined(SNAKE3_HAVE_PHYSICS) && defined(SNAKE3_HAVE_NLOPT)
#include <nlopt.hpp>
#define SNAKE3_TUNE 1
#endif

namespace snake3::app {

#if defined(SNAKE3_TUNE)

bool tune_available() {
  return true;
}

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

}  // namespace

TuneEvaluation tune_evaluate(const config::Config& base, const TuneVector& x,
                             TuneObjective objective) {
  TuneEvaluation e;
  e.x = x;
  config::Config cfg = base;
  cfg.gait.alpha_rad = x[0];
  cfg.gait.kn = x[1];
  cfg.gait.wave_speed_mps = x[2];
  cfg.sim.backend = config::SimBackend::kPhysics;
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
    set_objective(e, objective);
    return e;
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
    set_objective(e, objective);
    return e;
  }
  e.planner_ok = true;

  // The physics run: what `snake3 run --sim --set sim.backend=physics --duration D` does.
  ConnectionFlags flags;
  flags.sim = true;
  std::string error;
  int code = kExitUsage;
  std::unique_ptr<Connection> conn;
  {
    const std::lock_guard lock(model_build_mutex());
    conn = Connection::from_flags(flags, cfg, error, code);
  }
  if (!conn) {
    e.note = error;
    e.binding = TuneLimit::kServoAlarm;
    e.broken |= 1U << static_cast<unsigned>(e.binding);
    e.constraint = std::max(e.constraint, kFeasibleSlack);
    set_objective(e, objective);
    return e;
  }
  RunOptions opt;
  opt.duration_s = duration;
  opt.port_path = conn->path();
  opt.baud = conn->baud();
  opt.lossless_telemetry = true;
  opt.realtime_priority = false;
  opt.status_line = false;
  opt.handle_signals = false;
  PhysicsProbe probe(*conn, cfg, duration);
  opt.on_tick = probe.hook();
  Robot robot(conn->port(), conn->clock(), conn->pin(), cfg, opt);
  e.run_exit = robot.run();
  e.ran = true;
  const RunSummary& s = robot.summary();
  double load = 0;
  for (const auto& j : s.joints) {
    e.peak_load_nm.push_back(j.peak_load_nm);
    load = std::max(load, j.peak_load_nm);
  }
  e.load_margin_nm = usable - load;
  bind(e, load / usable - 1.0, TuneLimit::kMeasuredLoad);
  const SteadyMeasure& m = probe.measure();
  e.speed_mps = m.speed_mps();
  e.travel_m = m.travel_m;
  e.cost_of_transport = m.cost_of_transport();
  if (e.run_exit != kExitOk || !m.complete) {
    e.constraint = std::max(e.constraint, kFeasibleSlack);
    e.binding = TuneLimit::kServoAlarm;
    e.broken |= 1U << static_cast<unsigned>(e.binding);
    e.note = !s.fault_text.empty()
                 ? s.fault_text
                 : fmt::format("the run ended with exit {} ({})", e.run_exit, s.outcome);
  } else if (objective == TuneObjective::kCostOfTransport && !std::isfinite(e.cost_of_transport)) {
    e.constraint = std::max(e.constraint, kFeasibleSlack);
    e.binding = TuneLimit::kNoTravel;
    e.broken |= 1U << static_cast<unsigned>(e.binding);
  }
  e.feasible = e.constraint <= 0.0;
  if (e.feasible) {
    e.binding = TuneLimit::kNone;
    e.broken = 0;
  }
  set_objective(e, objective);
  return e;
}

namespace {

// One island: its own NLopt runs (GN_ISRES, then LN_COBYLA from its best), evaluations kept in
// the order NLopt asked for them. No state is shared with the other islands but `progress`.
class Island {
 public:
  Island(const config::Config& base, const TuneBox& box, const TuneOptions& opt, int index,
         int evals, TuneProgress& progress)
      : base_(base), box_(box), opt_(opt), index_(index), evals_(evals), progress_(progress) {
    for (int k = 0; k < kTuneParams; ++k) {
      if (!box.fixed[static_cast<std::size_t>(k)] &&
          box.hi[static_cast<std::size_t>(k)] > box.lo[static_cast<std::size_t>(k)]) {
        free_.push_back(k);
      }
    }
  }

  void run() {
    // NLopt's random numbers are per thread (its Mersenne Twister is thread-local): one seed an
    // island, derived from --seed, makes the island's sequence independent of the others.
    const std::uint64_t island = static_cast<unsigned>(index_);
    nlopt::srand(static_cast<unsigned long>(opt_.seed * 1'000'003U + island));
    const auto d = static_cast<unsigned>(free_.size());
    const int global_evals = evals_ > 0 ? std::max(1, (evals_ * 7 + 9) / 10) : 0;
    const int local_evals = evals_ > 0 ? evals_ - global_evals : 0;
    const double global_s = opt_.budget_s * 0.7;
    const double local_s = opt_.budget_s * 0.3;

    std::vector<double> u(d, 0.5);
    {
      nlopt::opt g(nlopt::GN_ISRES, d);
      configure(g, global_evals, global_s);
      // Generations of about a tenth of the phase's evaluations, within ISRES' usual range.
      const int pop = evals_ > 0 ? std::clamp(global_evals / 10, 4 * static_cast<int>(d + 1),
                                              20 * static_cast<int>(d + 1))
                                 : 10 * static_cast<int>(d + 1);
      g.set_population(static_cast<unsigned>(pop));
      optimize(g, u);
    }
    if (local_evals > 0 || (evals_ == 0 && local_s > 0)) {
      if (const auto b = best_local()) {
        u = to_unit(evaluations_[*b].x);
        nlopt::opt l(nlopt::LN_COBYLA, d);
        configure(l, local_evals, local_s);
        l.set_initial_step(std::vector<double>(d, 0.05));
        l.set_xtol_rel(1e-4);
        local_ = true;
        optimize(l, u);
      }
    }
  }

  std::vector<TuneEvaluation>& evaluations() { return evaluations_; }

 private:
  void configure(nlopt::opt& o, int evals, double seconds) {
    o.set_lower_bounds(std::vector<double>(free_.size(), 0.0));
    o.set_upper_bounds(std::vector<double>(free_.size(), 1.0));
    if (evals > 0) o.set_maxeval(evals);
    if (evals == 0 && seconds > 0) o.set_maxtime(seconds);
    o.set_min_objective(&Island::objective_cb, this);
    o.add_inequality_constraint(&Island::constraint_cb, this, 0.0);
  }

  void optimize(nlopt::opt& o, std::vector<double>& u) {
    double f = 0;
    try {
      (void)o.optimize(u, f);
    } catch (const std::exception&) {
      // roundoff_limited, forced_stop and the like: the evaluations made so far stand.
    }
  }

  TuneVector to_x(const double* u) const {
    TuneVector x = box_.lo;
    for (std::size_t i = 0; i < free_.size(); ++i) {
      const auto k = static_cast<std::size_t>(free_[i]);
      x[k] = box_.lo[k] + std::clamp(u[i], 0.0, 1.0) * (box_.hi[k] - box_.lo[k]);
    }
    return x;
  }
  std::vector<double> to_unit(const TuneVector& x) const {
    std::vector<double> u;
    for (int k : free_) {
      const auto i = static_cast<std::size_t>(k);
      u.push_back((x[i] - box_.lo[i]) / (box_.hi[i] - box_.lo[i]));
    }
    return u;
  }

  // NLopt asks for the objective, then the constraint, of the same point, and COBYLA may come
  // back to a point it has seen: each point is evaluated once (the model is deterministic).
  const TuneEvaluation& at(const double* u) {
    const TuneVector x = to_x(u);
    if (!evaluations_.empty() && evaluations_.back().x == x) return evaluations_.back();
    for (const auto& e : evaluations_) {
      if (e.x == x) return e;
    }
    TuneEvaluation e = tune_evaluate(base_, x, opt_.objective);
    e.island = index_;
    e.local = local_;
    evaluations_.push_back(std::move(e));
    progress_.done.fetch_add(1);
    const TuneEvaluation& r = evaluations_.back();
    if (r.feasible) progress_.offer(r.objective);
    return r;
  }

  // The best of this island: the feasible one with the least objective, else the least broken.
  std::optional<std::size_t> best_local() const {
    std::optional<std::size_t> b;
    for (std::size_t i = 0; i < evaluations_.size(); ++i) {
      const auto& e = evaluations_[i];
      if (!b) {
        b = i;
        continue;
      }
      const auto& c = evaluations_[*b];
      if (e.feasible != c.feasible) {
        if (e.feasible) b = i;
      } else if (e.feasible ? e.objective < c.objective : e.constraint < c.constraint) {
        b = i;
      }
    }
    return b;
  }

  static double objective_cb(unsigned /*n*/, const double* u, double* /*grad*/, void* self) {
    return static_cast<Island*>(self)->at(u).objective;
  }
  static double constraint_cb(unsigned /*n*/, const double* u, double* /*grad*/, void* self) {
    return static_cast<Island*>(self)->at(u).constraint;
  }

  const config::Config& base_;
  const TuneBox& box_;
  const TuneOptions& opt_;
  int index_;
  int evals_;
  TuneProgress& progress_;
  std::vector<int> free_;
  std::vector<TuneEvaluation> evaluations_;
  bool local_ = false;
};

}  // namespace

TuneResult tune_search(const config::Config& base, const TuneBox& box, const TuneOptions& opt,
                       TuneProgress& progress) {
  const int jobs = std::max(1, opt.jobs);
  std::vector<std::unique_ptr<Island>> islands;
  for (int k = 0; k < jobs; ++k) {
    const int share = opt.evals > 0 ? opt.evals / jobs + (k < opt.evals % jobs ? 1 : 0) : 0;
    islands.push_back(std::make_unique<Island>(base, box, opt, k, share, progress));
  }
  if (jobs == 1) {
    islands.front()->run();
  } else {
    std::vector<std::thread> threads;
    threads.reserve(islands.size());
    for (auto& i : islands) threads.emplace_back([&i] { i->run(); });
    for (auto& t : threads) t.join();
  }
  TuneResult r;
  for (auto& i : islands) {
    for (auto& e : i->evaluations()) {
      e.index = static_cast<int>(r.evaluations.size());
      r.evaluations.push_back(std::move(e));
    }
  }
  for (std::size_t i = 0; i < r.evaluations.size(); ++i) {
    const auto& e = r.evaluations[i];
    if (e.feasible && (!r.best || e.objective < r.evaluations[*r.best].objective)) r.best = i;
  }
  return r;
}

#else

bool tune_available() {
  return false;
}

TuneEvaluation tune_evaluate(const config::Config& /*base*/, const TuneVector& x,
                             TuneObjective /*objective*/) {
  TuneEvaluation e;
  e.x = x;
  e.note = "this snake3 was built without the physics backend";
  return e;
}

TuneResult tune_search(const config::Config& /*base*/, const TuneBox& /*box*/,
                       const TuneOptions& /*opt*/, TuneProgress& /*progress*/) {
  return {};
}

#endif

}  // namespace snake3::app
