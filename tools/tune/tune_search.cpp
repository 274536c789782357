// snake3 tune's search (tune.hpp, docs/tuner.md "Method"): the planner's survey of the box, a
// map of the unit cube onto the planner's feasible region, an initial design of short physics
// runs, quadratic models of speed and load in a trust region (NLopt's COBYLA on the model), a
// refinement along the load limit at the incumbent's shape, a line search along the load limit
// over the shapes, and the finalists' confirmation by a run of tune.duration.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <thread>

#include "tune/tune.hpp"

#if defined(SNAKE3_HAVE_NLOPT)
#include <nlopt.hpp>
#endif

namespace snake3::app {

#if defined(SNAKE3_HAVE_NLOPT)

bool tune_available() {
  return true;
}

namespace {

constexpr int kSurveyPerAxis = 7;       // the planner's grid over the box, corners included
constexpr int kBisections = 12;         // the planner's limit along a key, to 1/4096 of its range
constexpr int kDesignPoints = 10;       // the initial design (short runs)
constexpr double kDesignSpeedLo = 0.6;  // ... its wave speeds: from 60 % of the planner's limit
constexpr int kConfirmMax = 3;          // finalists confirmed by a run of tune.duration
constexpr double kLoadTarget = 0.99;    // the refinement aims at this fraction of usable torque
constexpr double kChainTarget = 0.97;   // ... the line search's chains at this one
// A whole run's peak load lies up to about 0.5 % above its short run's (more periods, more
// chances of the largest contact): finalists at or under this ratio are confirmed first.
constexpr double kConfirmRatio = 0.995;
constexpr double kRhoStart = 0.5, kRhoMax = 0.5, kRhoMin = 0.01;  // trust region (unit cube)
constexpr double kDeltaStart = 0.02, kDeltaMax = 0.1;             // the model's load safety margin
constexpr int kRestarts = 2;  // trust regions widened again after the search stalled
constexpr double kRhoRestart = 0.3;
constexpr double kSame = 1e-4;  // unit distance under which two candidates are one
// The line search along the active constraint: steps in the cube along K_n and alpha from the
// incumbent, the wave speed's cube coordinate kept (on the joint-speed limit it stays there).
constexpr double kLineStart = 0.03, kLineMax = 0.12, kLineMin = 0.004;
constexpr int kChainMax = 4;         // runs of one chain (the step and its way to the load limit)
constexpr double kLineBound = 0.97;  // the incumbent's load ratio from which its limit is active

using Unit = std::vector<double>;

double dist2(const Unit& a, const Unit& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

// A full quadratic in up to 3 variables: 1, u_i, u_i u_j (i <= j), fitted by weighted ridge least
// squares. Fixed size (10 terms): fewer variables leave their terms at zero.
class Quadratic {
 public:
  static constexpr int kTerms = 10;
  using Vec = Eigen::Matrix<double, kTerms, 1>;
  using Mat = Eigen::Matrix<double, kTerms, kTerms>;

  [[nodiscard]] static Vec features(const Unit& v) {
    std::array<double, 3> u{};
    for (std::size_t i = 0; i < v.size() && i < u.size(); ++i) u[i] = v[i];
    Vec f;
    f << 1.0, u[0], u[1], u[2], u[0] * u[0], u[0] * u[1], u[0] * u[2], u[1] * u[1], u[1] * u[2],
        u[2] * u[2];
    return f;
  }
  void fit(const std::vector<Unit>& u, const std::vector<double>& y, const std::vector<double>& w) {
    Mat a = Mat::Zero();
    Vec b = Vec::Zero();
    double wsum = 0;
    for (std::size_t p = 0; p < u.size(); ++p) {
      const Vec f = features(u[p]);
      a += w[p] * f * f.transpose();
      b += w[p] * y[p] * f;
      wsum += w[p];
    }
    // A little ridge on everything but the constant: with fewer points than terms the
    // curvature it cannot see stays near zero instead of anywhere.
    const double ridge = 1e-3 * std::max(wsum, 1e-9);
    for (int i = 1; i < kTerms; ++i) a(i, i) += ridge;
    beta_ = a.ldlt().solve(b);
  }
  [[nodiscard]] double operator()(const Unit& u) const { return features(u).dot(beta_); }

 private:
  Vec beta_ = Vec::Zero();
};

struct Pending {
  TuneVector x{};
  std::optional<Unit> u;
  TunePhase phase = TunePhase::kDesign;
  double run_s = 0;
};

// The model's sub-problem for COBYLA: maximise the merit model under the load model's bound.
struct SubProblem {
  const Quadratic* merit;
  const Quadratic* load;
  double cap;
};
double sub_objective(const std::vector<double>& u, std::vector<double>& /*grad*/, void* data) {
  const auto* s = static_cast<const SubProblem*>(data);
  return -(*s->merit)(u);
}
double sub_constraint(const std::vector<double>& u, std::vector<double>& /*grad*/, void* data) {
  const auto* s = static_cast<const SubProblem*>(data);
  return (*s->load)(u)-s->cap;
}

class Search {
 public:
  Search(const config::Config& base, const TuneBox& box, const TuneOptions& opt,
         TuneProgress& progress)
      : base_(base),
        box_(box),
        opt_(opt),
        progress_(progress),
        bodies_(tune_bodies(base, opt.robust)),
        t0_(std::chrono::steady_clock::now()) {
    // Resolution order: K_n, then alpha (its planner limit depends on K_n), then the wave speed
    // (its limit depends on both).
    for (int k : {1, 0, 2}) {
      const auto i = static_cast<std::size_t>(k);
      if (!box.fixed[i] && box.hi[i] > box.lo[i]) free_.push_back(k);
    }
    budget_ = opt.evals > 0 ? opt.evals : std::numeric_limits<int>::max();
  }

  TuneResult run() {
    survey();
    const auto body_count = static_cast<int>(bodies_.size());
    // The configuration's own gait, always a candidate, run as long as a finalist.
    const TuneVector own{base_.gait.alpha_rad, base_.gait.kn, base_.gait.wave_speed_mps};
    evaluate({Pending{own, unmap(own), TunePhase::kOwn, base_.tune.duration_s}});
    const bool search = r_.survey_ok > 0 && !free_.empty();
    const int reserve = opt_.screen ? kConfirmMax * body_count : 0;  // the finalists' confirmation
    if (search && go(reserve + body_count)) design(reserve);
    if (search) {
      for (int iter = 0; iter < 500 && go(reserve + body_count); ++iter) {
        if (!step(reserve)) break;
      }
    }
    confirm();
    choose();
    r_.interrupted = progress_.stop.load();
    r_.bodies = bodies_;
    r_.physics_runs = runs_;
    r_.planner_checks = checks_;
    return std::move(r_);
  }

 private:
  // --- the planner ---------------------------------------------------------------------------
  // The planner's verdict on x (cached: the model's proposals land on points the map checked).
  const TuneEvaluation& plan(const TuneVector& x) {
    for (const auto& [y, e] : plan_cache_) {
      if (y == x) return e;
    }
    ++checks_;
    progress_.planner_checks.fetch_add(1);
    TuneEvaluation e;
    tune_plan(base_, x, e);
    if (plan_cache_.size() > 4096) plan_cache_.clear();
    plan_cache_.emplace_back(x, std::move(e));
    return plan_cache_.back().second;
  }
  bool plan_ok(const TuneVector& x) { return plan(x).planner_ok; }

  // The limits the planner's kinematics give in closed form: the joints' peak angle
  // 2 alpha sin(pi K_n / n) within the range, their peak speed 2 alpha sin(pi K_n / n) x
  // 2 pi K_n v / L within the joint speed. Bits 1 << TuneLimit of those x breaks.
  [[nodiscard]] unsigned kinematic_breaks(const TuneVector& x) const {
    unsigned b = 0;
    if (x[0] > alpha_cap(x[1]) * (1 + 1e-9))
      b |= 1U << static_cast<unsigned>(TuneLimit::kJointRange);
    if (x[2] > wave_cap(x[0], x[1]) * (1 + 1e-9)) {
      b |= 1U << static_cast<unsigned>(TuneLimit::kJointSpeed);
    }
    return b;
  }
  [[nodiscard]] double amplitude_per_alpha(double kn) const {
    return 2.0 * std::sin(std::numbers::pi * kn / base_.robot.links);
  }
  [[nodiscard]] double alpha_cap(double kn) const {
    const double range = base_.limits.joint_range_deg / 2.0 * std::numbers::pi / 180.0;
    return range / std::max(1e-12, amplitude_per_alpha(kn));
  }
  [[nodiscard]] double wave_cap(double alpha, double kn) const {
    const double speed = base_.limits.max_joint_speed_dps * std::numbers::pi / 180.0;
    return speed * base_.gait.body_length_m /
           (2.0 * std::numbers::pi * kn * std::max(1e-12, alpha * amplitude_per_alpha(kn)));
  }

  // The planner's grid over the plain box: which limits bind where, before any physics run.
  // The kinematic limits of every point come in closed form; the planner itself is asked, from
  // the middle of the box outwards, only until one point passes it - then no limit binds
  // everywhere, which is all the survey has to tell.
  void survey() {
    const auto d = free_.size();
    std::size_t points = 1;
    for (std::size_t i = 0; i < d; ++i) points *= kSurveyPerAxis;
    std::vector<TuneVector> grid;
    for (std::size_t p = 0; p < points; ++p) {
      TuneVector x = box_.lo;
      std::size_t rest = p;
      for (std::size_t i = 0; i < d; ++i) {
        const auto k = static_cast<std::size_t>(free_[i]);
        const auto step = static_cast<double>(rest % kSurveyPerAxis);
        rest /= kSurveyPerAxis;
        x[k] = box_.lo[k] + step / (kSurveyPerAxis - 1) * (box_.hi[k] - box_.lo[k]);
      }
      grid.push_back(x);
    }
    // Nearest the box's middle first (ties in grid order).
    TuneVector mid;
    for (std::size_t k = 0; k < mid.size(); ++k) mid[k] = 0.5 * (box_.lo[k] + box_.hi[k]);
    const auto far = [&](const TuneVector& x) {
      double s2 = 0;
      for (std::size_t k = 0; k < x.size(); ++k) {
        const double w = box_.hi[k] - box_.lo[k];
        if (w > 0) s2 += (x[k] - mid[k]) * (x[k] - mid[k]) / (w * w);
      }
      return s2;
    };
    std::stable_sort(grid.begin(), grid.end(),
                     [&](const TuneVector& a, const TuneVector& b) { return far(a) < far(b); });
    std::vector<unsigned> broken(grid.size());
    for (std::size_t p = 0; p < grid.size(); ++p) {
      broken[p] = kinematic_breaks(grid[p]);
      if (broken[p] == 0 && r_.survey_ok == 0) {
        const TuneEvaluation& e = plan(grid[p]);
        if (e.planner_ok) {
          ++r_.survey_ok;
          survey_pass_ = grid[p];
        }
        broken[p] = e.broken;
      }
    }
    if (r_.survey_ok == 0) {
      // Nothing passes: the planner's word on every point, so that a limit is said to bind
      // everywhere only where it does.
      for (std::size_t p = 0; p < grid.size(); ++p) broken[p] |= plan(grid[p]).broken;
    }
    r_.survey_points = static_cast<int>(grid.size());
    for (unsigned b : broken) {
      for (unsigned l = 0; l < kTuneLimits; ++l) {
        if ((b & (1U << l)) != 0) ++r_.survey_broken[l];
      }
    }
  }

  // The largest value of key `k` (alpha or the wave speed) within the box and its kinematic
  // limit at x's other keys, that the planner passes: the closed form when the planner agrees
  // there (the usual case: one check), else a bisection kept on the passing side.
  double top(int k, TuneVector x) {
    const auto i = static_cast<std::size_t>(k);
    const double cap = k == 0 ? alpha_cap(x[1]) : wave_cap(x[0], x[1]);
    double lo = box_.lo[i], hi = std::max(lo, std::min(box_.hi[i], cap));
    x[i] = hi;
    if (plan_ok(x)) return hi;
    x[i] = lo;
    if (!plan_ok(x)) return lo;
    for (int b = 0; b < kBisections; ++b) {
      const double m = 0.5 * (lo + hi);
      x[i] = m;
      (plan_ok(x) ? lo : hi) = m;
    }
    return lo;
  }

  // The unit cube (free keys in resolution order) onto the planner's feasible region: K_n over
  // its range, alpha from its bottom to its joint-range limit at that K_n, the wave speed from
  // its bottom to the joint-speed limit at that shape - the planner's own limits where its
  // torque or stability check binds first (then found by bisection).
  TuneVector map(const Unit& u) {
    TuneVector x = box_.lo;
    std::array<double, kTuneParams> hi = box_.hi;
    for (std::size_t j = 0; j < free_.size(); ++j) {
      const int k = free_[j];
      const auto i = static_cast<std::size_t>(k);
      if (k == 0) hi[i] = std::max(box_.lo[i], std::min(box_.hi[i], alpha_cap(x[1])));
      if (k == 2) hi[i] = std::max(box_.lo[i], std::min(box_.hi[i], wave_cap(x[0], x[1])));
      x[i] = box_.lo[i] + std::clamp(u[j], 0.0, 1.0) * (hi[i] - box_.lo[i]);
    }
    if (plan_ok(x)) return x;
    // The planner refuses it for torque or stability: the same cube point over the region the
    // planner passes, key by key.
    x = box_.lo;
    for (std::size_t j = 0; j < free_.size(); ++j) {
      const int k = free_[j];
      const auto i = static_cast<std::size_t>(k);
      const double h = k == 1 ? box_.hi[i] : top(k, x);
      x[i] = box_.lo[i] + std::clamp(u[j], 0.0, 1.0) * (h - box_.lo[i]);
    }
    return x;
  }

  // The inverse of map() for a point of the box (the configuration's gait), if it lies inside
  // the planner's region.
  std::optional<Unit> unmap(const TuneVector& x) {
    if (free_.empty()) return std::nullopt;
    TuneVector y = box_.lo;
    for (int k = 0; k < kTuneParams; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (box_.fixed[i]) y[i] = box_.lo[i];
      if (box_.fixed[i] && std::fabs(x[i] - box_.lo[i]) > 1e-12) return std::nullopt;
    }
    Unit u;
    for (int k : free_) {
      const auto i = static_cast<std::size_t>(k);
      const double hi = k == 1   ? box_.hi[i]
                        : k == 0 ? std::min(box_.hi[i], alpha_cap(y[1]))
                                 : std::min(box_.hi[i], wave_cap(y[0], y[1]));
      if (!(hi > box_.lo[i])) return std::nullopt;
      const double v = (x[i] - box_.lo[i]) / (hi - box_.lo[i]);
      if (v < -1e-9 || v > 1 + 1e-9) return std::nullopt;
      u.push_back(std::clamp(v, 0.0, 1.0));
      y[i] = x[i];
    }
    return u;
  }

  // --- the budget ----------------------------------------------------------------------------
  [[nodiscard]] bool out_of_time() const {
    if (!(opt_.budget_s > 0)) return false;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    return el > 0.85 * opt_.budget_s;
  }
  // Whether `runs` more physics runs fit (and the search may go on).
  [[nodiscard]] bool go(int runs) const {
    return !progress_.stop.load() && !out_of_time() && runs_ + runs <= budget_;
  }

  // --- evaluation ----------------------------------------------------------------------------
  // The batch: the planner first (a refused candidate costs no run), then the first body of
  // every candidate the planner passed, then the other bodies of those that kept the margin,
  // each stage spread over --jobs threads. The results do not depend on the threads.
  void evaluate(std::vector<Pending> batch) {
    struct Item {
      Pending p;
      TuneEvaluation e;
    };
    std::vector<Item> items;
    for (auto& p : batch) {
      TuneEvaluation checked = plan(p.x);
      Item it{std::move(p), std::move(checked)};
      it.e.run_s = it.p.run_s;
      items.push_back(std::move(it));
    }
    const auto nb = bodies_.size();
    const int runs_before = runs_;
    for (int stage = 0; stage < 2; ++stage) {
      struct Task {
        std::size_t item;
        std::size_t body;
      };
      std::vector<Task> tasks;
      for (std::size_t i = 0; i < items.size(); ++i) {
        const auto& e = items[i].e;
        if (!e.planner_ok) continue;
        if (stage == 0) {
          tasks.push_back({i, 0});
        } else if (!e.bodies.empty() && e.bodies.front().feasible) {
          for (std::size_t b = 1; b < nb; ++b) tasks.push_back({i, b});
        }
      }
      if (tasks.empty()) continue;
      std::vector<TuneBodyRun> out(tasks.size());
      std::atomic<std::size_t> next{0};
      const auto worker = [&] {
        for (std::size_t t = next.fetch_add(1); t < tasks.size(); t = next.fetch_add(1)) {
          const Item& it = items[tasks[t].item];
          out[t] = tune_run_body(base_, it.p.x, bodies_[tasks[t].body], it.p.run_s, opt_.objective);
          progress_.physics_runs.fetch_add(1);
        }
      };
      const auto threads =
          std::min<std::size_t>(static_cast<std::size_t>(std::max(1, opt_.jobs)), tasks.size());
      if (threads <= 1) {
        worker();
      } else {
        std::vector<std::thread> pool;
        for (std::size_t k = 0; k < threads; ++k) pool.emplace_back(worker);
        for (auto& t : pool) t.join();
      }
      for (std::size_t t = 0; t < tasks.size(); ++t) {
        items[tasks[t].item].e.bodies.push_back(std::move(out[t]));
        ++runs_;
      }
    }
    int total = runs_before;
    for (std::size_t i = 0; i < items.size(); ++i) {
      Item& it = items[i];
      TuneEvaluation& e = it.e;
      total += static_cast<int>(e.bodies.size());
      if (e.planner_ok) {
        tune_combine(e, opt_.objective);
      } else {
        e.objective = opt_.objective == TuneObjective::kSpeed ? 0.0 : 1e6;
      }
      e.index = static_cast<int>(r_.evaluations.size());
      e.island = static_cast<int>(i);
      e.phase = it.p.phase;
      e.physics_runs_total = total;
      e.planner_checks_total = checks_;
      progress_.done.fetch_add(1);
      if (e.feasible) progress_.offer(e.objective);
      r_.evaluations.push_back(std::move(e));
      unit_.push_back(it.p.u);
    }
  }

  // Load over usable torque of a run candidate (its worst body); an alarm counts as beyond.
  static double load_ratio(const TuneEvaluation& e) {
    double r = 0;
    for (const auto& b : e.bodies) {
      const double load = b.peak_load_nm.empty()
                              ? 0.0
                              : *std::max_element(b.peak_load_nm.begin(), b.peak_load_nm.end());
      if (b.usable_nm > 0) r = std::max(r, load / b.usable_nm);
      if (b.run_exit != 0 || !b.note.empty()) r = std::max(r, 1.05);
    }
    return r;
  }
  // What the model maximises: the speed (mm/s) or minus the cost of transport.
  [[nodiscard]] double merit(const TuneEvaluation& e) const { return -e.objective; }
  // A candidate whose figure is known: every body ran to the end.
  [[nodiscard]] bool complete(const TuneEvaluation& e) const {
    return e.ran && e.bodies.size() == bodies_.size() &&
           std::all_of(e.bodies.begin(), e.bodies.end(),
                       [](const TuneBodyRun& b) { return b.run_exit == 0 && b.note.empty(); }) &&
           std::fabs(e.objective) < 1e5;
  }

  [[nodiscard]] std::optional<std::size_t> incumbent() const {
    std::optional<std::size_t> b;
    for (std::size_t i = 0; i < r_.evaluations.size(); ++i) {
      const auto& e = r_.evaluations[i];
      if (!unit_[i] || !e.ran) continue;
      if (!b) {
        b = i;
        continue;
      }
      const auto& c = r_.evaluations[*b];
      if (e.feasible != c.feasible) {
        if (e.feasible) b = i;
      } else if (e.feasible ? e.objective < c.objective : e.constraint < c.constraint) {
        b = i;
      }
    }
    return b;
  }
  [[nodiscard]] bool seen(const Unit& u) const {
    for (const auto& v : unit_) {
      if (v && dist2(*v, u) < kSame * kSame) return true;
    }
    return false;
  }

  // --- the phases ----------------------------------------------------------------------------
  // A Latin hypercube over the cube (the seed's) - with the survey's first point that passed the
  // planner when the configuration's gait did not - wave speeds from kDesignSpeedLo of the
  // planner's limit: speed grows with the wave speed, a gait far below the limit tells little.
  void design(int reserve) {
    const auto d = free_.size();
    const auto nb = static_cast<int>(bodies_.size());
    const int n = std::min(kDesignPoints, (budget_ - runs_ - reserve) / std::max(1, nb));
    if (n <= 0) return;
    std::mt19937_64 rng(opt_.seed * 0x9E3779B97F4A7C15ULL + 12345U);
    std::uniform_real_distribution<double> unif(0.0, 1.0);
    std::vector<std::vector<double>> axis(d);
    for (std::size_t j = 0; j < d; ++j) {
      std::vector<int> perm(static_cast<std::size_t>(n));
      for (int k = 0; k < n; ++k) perm[static_cast<std::size_t>(k)] = k;
      std::shuffle(perm.begin(), perm.end(), rng);
      for (int k = 0; k < n; ++k) {
        double v = (perm[static_cast<std::size_t>(k)] + unif(rng)) / n;
        if (free_[j] == 2) v = kDesignSpeedLo + (1.0 - kDesignSpeedLo) * v;
        axis[j].push_back(v);
      }
    }
    std::vector<Pending> batch;
    const double screen = base_.tune.duration_s;
    const bool own_ok = !r_.evaluations.empty() && r_.evaluations.front().planner_ok;
    if (!own_ok && survey_pass_) {
      const TuneVector x = *survey_pass_;
      batch.push_back(
          {x, unmap(x), TunePhase::kDesign, opt_.screen ? screen_duration(base_, x) : screen});
    }
    for (int k = static_cast<int>(batch.size()); k < n; ++k) {
      Unit u(d);
      for (std::size_t j = 0; j < d; ++j) u[j] = axis[j][static_cast<std::size_t>(k)];
      const TuneVector x = map(u);
      batch.push_back({x, u, TunePhase::kDesign, opt_.screen ? screen_duration(base_, x) : screen});
    }
    evaluate(std::move(batch));
  }

  // One iteration: the model's best in the trust region and the refinement along the load
  // limit at the incumbent's shape. False when there is nothing left worth a run.
  bool step(int reserve) {
    const auto inc = incumbent();
    if (!inc) return false;
    const Unit ui = *unit_[*inc];
    const auto d = free_.size();
    const double before = best_merit();
    std::vector<Pending> batch;

    // The models, weighted towards the incumbent.
    std::vector<Unit> us_m, us_l;
    std::vector<double> ym, yl, wm, wl;
    const double sigma = std::max(2.0 * rho_, 0.25);
    for (std::size_t i = 0; i < r_.evaluations.size(); ++i) {
      const auto& e = r_.evaluations[i];
      if (!unit_[i] || !e.ran) continue;
      const double w = std::exp(-dist2(*unit_[i], ui) / (2 * sigma * sigma));
      us_l.push_back(*unit_[i]);
      yl.push_back(load_ratio(e));
      wl.push_back(w);
      if (complete(e)) {
        us_m.push_back(*unit_[i]);
        ym.push_back(merit(e));
        wm.push_back(w);
      }
    }
    Quadratic qm, ql;
    std::optional<Unit> proposal;
    if (us_m.size() >= d + 2 && us_l.size() >= d + 2) {
      qm.fit(us_m, ym, wm);
      ql.fit(us_l, yl, wl);
      proposal = model_best(qm, ql, ui);
      if (proposal && seen(*proposal)) proposal.reset();
    }
    const double screen = base_.tune.duration_s;
    auto add = [&](const Unit& u, TunePhase phase) {
      const TuneVector x = map(u);
      batch.push_back({x, u, phase, opt_.screen ? screen_duration(base_, x) : screen});
    };
    if (proposal) add(*proposal, TunePhase::kModel);
    if (auto r = refine(*inc, ql); r && !seen(*r) && (!proposal || dist2(*r, *proposal) > 1e-8)) {
      add(*r, TunePhase::kRefine);
    }
    if (auto r = back_off(ql); r && !seen(*r)) add(*r, TunePhase::kRefine);
    std::optional<std::size_t> line_at;  // the line search's candidate in the batch
    if (auto r = line(*inc, ql); r && !seen(*r)) {
      line_at = batch.size();
      add(*r, TunePhase::kRefine);
    }
    if (batch.empty()) {
      rho_ *= 0.5;
      if (rho_ >= kRhoMin) return true;
      if (restarts_ == kRestarts) return false;
      ++restarts_;
      rho_ = kRhoRestart;
      delta_ = kDeltaStart;
      return true;
    }
    // What the budget allows (each candidate up to one run a body).
    const auto nb = static_cast<int>(bodies_.size());
    while (!batch.empty() && runs_ + static_cast<int>(batch.size()) * nb + reserve > budget_) {
      batch.pop_back();
    }
    if (batch.empty()) return false;
    if (line_at && *line_at >= batch.size()) line_at.reset();
    const std::size_t first = r_.evaluations.size();
    const bool had_model = batch.front().phase == TunePhase::kModel;
    evaluate(std::move(batch));
    if (line_at) line_ran(first + *line_at);
    if (had_model) {
      const auto& e = r_.evaluations[first];
      delta_ = e.ran && load_ratio(e) > 1.0 ? std::min(kDeltaMax, delta_ + 0.02)
                                            : std::max(0.005, delta_ * 0.7);
    }
    const double after = best_merit();
    rho_ = after > before + 5e-4 * std::fabs(before) ? std::min(kRhoMax, rho_ * 1.5) : rho_ * 0.5;
    if (rho_ < kRhoMin) {
      // The model has nothing left inside a tiny region: only the refinement may still pay.
      // Then, while the budget lasts, a wider region again (the ridge of the load limit is long
      // and the model fitted close to one point of it sees little of the rest).
      rho_ = kRhoMin;
      if (++stalls_ < 3) return true;
      if (restarts_ == kRestarts) return false;
      ++restarts_;
      stalls_ = 0;
      rho_ = kRhoRestart;
      delta_ = kDeltaStart;
      return true;
    }
    stalls_ = 0;
    return true;
  }

  [[nodiscard]] double best_merit() const {
    double m = -std::numeric_limits<double>::infinity();
    for (const auto& e : r_.evaluations) {
      if (e.feasible) m = std::max(m, merit(e));
    }
    return m;
  }

  // The best of the models inside the trust region around `ui`: a grid, then COBYLA from the
  // grid's best under the load model's bound 1 - delta.
  std::optional<Unit> model_best(const Quadratic& qm, const Quadratic& ql, const Unit& ui) {
    const auto d = free_.size();
    Unit lo(d), hi(d);
    for (std::size_t j = 0; j < d; ++j) {
      lo[j] = std::max(0.0, ui[j] - rho_);
      hi[j] = std::min(1.0, ui[j] + rho_);
    }
    constexpr int kGrid = 11;
    std::size_t points = 1;
    for (std::size_t j = 0; j < d; ++j) points *= kGrid;
    const double cap = 1.0 - delta_;
    std::optional<Unit> best;
    double best_m = -std::numeric_limits<double>::infinity();
    double best_viol = std::numeric_limits<double>::infinity();
    for (std::size_t p = 0; p < points; ++p) {
      Unit u(d);
      std::size_t rest = p;
      for (std::size_t j = 0; j < d; ++j) {
        u[j] = lo[j] + static_cast<double>(rest % kGrid) / (kGrid - 1) * (hi[j] - lo[j]);
        rest /= kGrid;
      }
      const double viol = std::max(0.0, ql(u) - cap);
      const double m = qm(u);
      if (viol < best_viol - 1e-12 || (viol <= best_viol + 1e-12 && m > best_m)) {
        best_viol = viol;
        best_m = m;
        best = u;
      }
    }
    if (!best) return std::nullopt;
    if (best_viol > 0) return best;  // the model sees no feasible point: its least violation
    nlopt::opt o(nlopt::LN_COBYLA, static_cast<unsigned>(d));
    o.set_lower_bounds(lo);
    o.set_upper_bounds(hi);
    SubProblem sp{&qm, &ql, cap};
    o.set_min_objective(&sub_objective, &sp);
    o.add_inequality_constraint(&sub_constraint, &sp, 0.0);
    o.set_maxeval(400);
    o.set_xtol_rel(1e-7);
    o.set_initial_step(std::vector<double>(d, std::max(0.01, rho_ / 4)));
    Unit u = *best;
    double f = 0;
    try {
      (void)o.optimize(u, f);
    } catch (const std::exception&) {
      // roundoff_limited and the like: the point reached stands if the model says so.
    }
    if (ql(u) <= cap + 1e-9 && qm(u) >= best_m) return u;
    return best;
  }

  // Along the active limit: at the incumbent's shape (K_n and alpha), the wave speed whose
  // load is kLoadTarget of the usable torque - a secant through the nearest run of the same
  // shape when there is one, else the load model's slope. Speed grows with the wave speed, so
  // this is the best the shape can do until the planner's limit (u = 1).
  std::optional<Unit> refine(std::size_t inc, const Quadratic& ql) {
    if (free_.empty() || free_.back() != 2) return std::nullopt;
    const auto& e = r_.evaluations[inc];
    if (!e.feasible) return std::nullopt;
    const Unit ui = *unit_[inc];
    const std::size_t w = free_.size() - 1;
    const double r0 = load_ratio(e);
    if (r0 >= kLoadTarget - 0.003 || ui[w] >= 1.0 - 1e-6) return std::nullopt;
    // The nearest other run of the same shape.
    double slope = std::numeric_limits<double>::quiet_NaN();
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < r_.evaluations.size(); ++i) {
      if (i == inc || !unit_[i] || !r_.evaluations[i].ran) continue;
      const Unit& v = *unit_[i];
      bool same = true;
      for (std::size_t j = 0; j < w; ++j) same = same && std::fabs(v[j] - ui[j]) < 1e-12;
      if (!same || std::fabs(v[w] - ui[w]) < 1e-9) continue;
      if (std::fabs(v[w] - ui[w]) < nearest) {
        nearest = std::fabs(v[w] - ui[w]);
        slope = (load_ratio(r_.evaluations[i]) - r0) / (v[w] - ui[w]);
      }
    }
    if (!std::isfinite(slope)) {
      Unit a = ui, b = ui;
      a[w] = std::max(0.0, ui[w] - 0.02);
      b[w] = std::min(1.0, ui[w] + 0.02);
      slope = (ql(b) - ql(a)) / (b[w] - a[w]);
    }
    Unit u = ui;
    u[w] = slope > 1e-3 ? std::clamp(ui[w] + (kLoadTarget - r0) / slope, ui[w] + 1e-3, 1.0) : 1.0;
    return u;
  }

  // The other side of the load limit: the fastest shape (K_n, alpha) whose runs all overloaded
  // but went faster than the best feasible gait, brought down to the limit - the wave speed whose
  // load is kLoadTarget of the usable torque (a secant through its runs on either side, else
  // the load model's slope). A fast shape the model's region never reaches is not lost.
  std::optional<Unit> back_off(const Quadratic& ql) {
    if (free_.empty() || free_.back() != 2) return std::nullopt;
    const std::size_t w = free_.size() - 1;
    const double best = best_merit();
    const auto same_shape = [&](const Unit& a, const Unit& b) {
      for (std::size_t j = 0; j < w; ++j) {
        if (std::fabs(a[j] - b[j]) > 1e-12) return false;
      }
      return true;
    };
    std::optional<std::size_t> pick;
    for (std::size_t i = 0; i < r_.evaluations.size(); ++i) {
      const auto& e = r_.evaluations[i];
      if (!unit_[i] || !e.ran || e.feasible || load_ratio(e) <= 1.0) continue;
      if (merit(e) <= best) continue;
      // This shape's runs: resolved when one is feasible; given up after three.
      int tries = 0;
      bool resolved = false;
      for (std::size_t k = 0; k < r_.evaluations.size(); ++k) {
        if (!unit_[k] || !same_shape(*unit_[k], *unit_[i])) continue;
        ++tries;
        resolved = resolved || r_.evaluations[k].feasible;
      }
      if (resolved || tries >= 3) continue;
      if (!pick || merit(e) > merit(r_.evaluations[*pick])) pick = i;
    }
    if (!pick) return std::nullopt;
    const Unit ui = *unit_[*pick];
    // The lowest overloaded and the highest feasible run of the shape.
    double w_hi = ui[w], r_hi = load_ratio(r_.evaluations[*pick]);
    std::optional<std::pair<double, double>> lo;
    for (std::size_t k = 0; k < r_.evaluations.size(); ++k) {
      if (!unit_[k] || !r_.evaluations[k].ran || !same_shape(*unit_[k], ui)) continue;
      const double wk = (*unit_[k])[w], rk = load_ratio(r_.evaluations[k]);
      if (rk > 1.0 && wk < w_hi) {
        w_hi = wk;
        r_hi = rk;
      }
      if (rk <= 1.0 && (!lo || wk > lo->first)) lo = std::make_pair(wk, rk);
    }
    double slope = lo && w_hi > lo->first ? (r_hi - lo->second) / (w_hi - lo->first) : 0.0;
    if (!(slope > 1e-3)) {
      Unit a = ui, b = ui;
      a[w] = std::max(0.0, w_hi - 0.02);
      b[w] = std::min(1.0, w_hi + 0.02);
      slope = (ql(b) - ql(a)) / std::max(1e-9, b[w] - a[w]);
    }
    Unit u = ui;
    u[w] = slope > 1e-3 ? w_hi - (r_hi - kLoadTarget) / slope : 0.85 * w_hi;
    u[w] = std::clamp(u[w], lo ? lo->first + 1e-3 : 0.0, w_hi - 1e-3);
    if (u[w] < 0.0) return std::nullopt;
    return u;
  }

  // The line search along the active constraint. The optimum lies where the load limit meets
  // the joint-speed limit (or on the load limit alone): a ridge over the shapes that the trust
  // region's model, fitted close to one point of it, follows badly. When the incumbent's load is
  // at its limit, a chain of runs starts from it: a step along K_n (up and down in turn), the
  // cube's other coordinates kept, then that shape brought to the load limit by secant steps -
  // along the wave speed below the joint-speed limit, along alpha on it (the wave speed then
  // follows the limit: speed grows with both). A chain that improves on the incumbent doubles
  // its direction's step and the same direction goes on from the new incumbent; one that does
  // not halves it and the other direction is tried.
  std::optional<Unit> line(std::size_t inc, const Quadratic& ql) {
    if (free_.size() < 3 || free_[1] != 0 || free_[2] != 2) return std::nullopt;
    if (chain_) {
      if (auto u = chain_next(ql)) return u;
      chain_end();
    }
    const auto& e = r_.evaluations[inc];
    if (!e.feasible || load_ratio(e) < kLineBound) return std::nullopt;
    const Unit ui = *unit_[inc];
    for (int tries = 0; tries < 2; ++tries) {
      const std::size_t d = line_dir_;
      if (line_step_[d] >= kLineMin) {
        Unit u = ui;
        u[0] = std::clamp(ui[0] + (d == 0 ? 1.0 : -1.0) * line_step_[d], 0.0, 1.0);
        if (std::fabs(u[0] - ui[0]) > 1e-9 && !seen(u)) {
          chain_start_ = best_merit();
          chain_.emplace();
          chain_len_ = 0;
          return u;
        }
        line_step_[d] *= 0.5;
      }
      line_dir_ = 1 - d;
    }
    return std::nullopt;
  }
  // Records the chain's run (its index in the evaluations).
  void line_ran(std::size_t i) {
    if (!chain_) return;
    chain_->push_back(i);
    ++chain_len_;
  }
  // The chain's next run: its last shape brought towards the load limit.
  std::optional<Unit> chain_next(const Quadratic& ql) {
    if (chain_->empty() || chain_len_ >= kChainMax) return std::nullopt;
    const std::size_t last = chain_->back();
    const auto& e = r_.evaluations[last];
    if (!e.ran) return std::nullopt;
    const Unit ul = *unit_[last];
    const double r0 = load_ratio(e);
    if (e.feasible && r0 >= kChainTarget - 0.01) return std::nullopt;  // at the limit: done
    const std::size_t k = ul[2] < 1.0 - 1e-6 ? 2 : 1;                  // the key to move
    // A secant through the chain's other run of the same K_n, else the load model's slope.
    double slope = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t i : *chain_) {
      if (i == last || !r_.evaluations[i].ran) continue;
      const Unit& v = *unit_[i];
      if (std::fabs(v[0] - ul[0]) > 1e-12 || std::fabs(v[k] - ul[k]) < 1e-9) continue;
      slope = (load_ratio(r_.evaluations[i]) - r0) / (v[k] - ul[k]);
    }
    if (!(slope > 1e-3)) {
      Unit a = ul, b = ul;
      a[k] = std::max(0.0, ul[k] - 0.02);
      b[k] = std::min(1.0, ul[k] + 0.02);
      slope = (ql(b) - ql(a)) / std::max(1e-9, b[k] - a[k]);
    }
    if (!(slope > 0.3)) slope = 0.3;  // load grows with both: never a step beyond 1/0.3 of the gap
    Unit u = ul;
    u[k] = std::clamp(ul[k] + (kChainTarget - r0) / slope, 0.0, 1.0);
    if (std::fabs(u[k] - ul[k]) < 1e-3 || seen(u)) return std::nullopt;
    return u;
  }
  void chain_end() {
    const bool better = best_merit() > chain_start_ + 5e-4 * std::fabs(chain_start_);
    if (better) {
      line_step_[line_dir_] = std::min(kLineMax, 2.0 * line_step_[line_dir_]);
    } else {
      line_step_[line_dir_] *= 0.5;
      line_dir_ = 1 - line_dir_;
    }
    chain_.reset();
  }

  // The finalists not yet run for tune.duration, best first, until one keeps every limit.
  void confirm() {
    if (!opt_.screen) return;
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < r_.evaluations.size(); ++i) {
      if (r_.evaluations[i].feasible) idx.push_back(i);
    }
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
      const auto& x = r_.evaluations[a];
      const auto& y = r_.evaluations[b];
      const bool xs = load_ratio(x) <= kConfirmRatio || full(x);
      const bool ys = load_ratio(y) <= kConfirmRatio || full(y);
      if (xs != ys) return xs;
      return x.objective < y.objective;
    });
    const auto nb = static_cast<int>(bodies_.size());
    double best_full = std::numeric_limits<double>::infinity();
    for (std::size_t i : idx) {
      if (full(r_.evaluations[i])) best_full = std::min(best_full, r_.evaluations[i].objective);
    }
    int tried = 0;
    // How much higher a whole run's peak load came out than its short run's, learned from the
    // finalists confirmed so far: a finalist whose short load times that would overload is
    // passed over (its whole run would fail too).
    double inflation = 1.0;
    for (std::size_t i : idx) {
      const TuneEvaluation e = r_.evaluations[i];
      // A whole run already stands; a finalist no better than the best of those needs none.
      if (full(e) || e.objective >= best_full) continue;
      if (load_ratio(e) * inflation > 1.0) continue;
      if (tried == kConfirmMax || progress_.stop.load() || runs_ + nb > budget_) return;
      ++tried;
      evaluate({Pending{e.x, unit_[i], TunePhase::kConfirm, base_.tune.duration_s}});
      const auto& c = r_.evaluations.back();
      if (c.feasible) return;
      if (c.ran && load_ratio(e) > 0)
        inflation = std::max(inflation, load_ratio(c) / load_ratio(e));
    }
  }

  [[nodiscard]] bool full(const TuneEvaluation& e) const {
    return e.ran && e.run_s >= base_.tune.duration_s - 1e-9;
  }

  // The chosen gait: the best feasible whole run (the configuration's gait is one); a
  // screening run only when no whole run is feasible (an interrupted search, a tiny budget).
  void choose() {
    for (int pass = 0; pass < 2 && !r_.best; ++pass) {
      for (std::size_t i = 0; i < r_.evaluations.size(); ++i) {
        const auto& e = r_.evaluations[i];
        if (!e.feasible || (pass == 0 && !full(e))) continue;
        if (!r_.best || e.objective < r_.evaluations[*r_.best].objective) r_.best = i;
      }
      if (r_.best) r_.confirmed = pass == 0;
    }
  }

  const config::Config& base_;
  const TuneBox& box_;
  const TuneOptions& opt_;
  TuneProgress& progress_;
  std::vector<TuneBody> bodies_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<int> free_;
  int budget_ = 0;
  int runs_ = 0;
  long long checks_ = 0;
  double rho_ = kRhoStart;
  double delta_ = kDeltaStart;
  int stalls_ = 0;
  int restarts_ = 0;
  std::array<double, 2> line_step_{kLineStart, kLineStart};  // the line search's K_n steps
  std::size_t line_dir_ = 0;                                 // its direction: 0 up, 1 down
  std::optional<std::vector<std::size_t>> chain_;            // the current chain's runs
  int chain_len_ = 0;
  double chain_start_ = 0;                 // the best merit when the chain began
  std::optional<TuneVector> survey_pass_;  // the survey's point that passed the planner
  TuneResult r_;
  std::vector<std::optional<Unit>> unit_;  // each evaluation's point of the cube, if any
  std::vector<std::pair<TuneVector, TuneEvaluation>> plan_cache_;
};

}  // namespace

TuneResult tune_search(const config::Config& base, const TuneBox& box, const TuneOptions& opt,
                       TuneProgress& progress) {
  Search s(base, box, opt, progress);
  return s.run();
}

#else

bool tune_available() {
  return false;
}

TuneResult tune_search(const config::Config& /*base*/, const TuneBox& /*box*/,
                       const TuneOptions& /*opt*/, TuneProgress& /*progress*/) {
  return {};
}

#endif

}  // namespace snake3::app
