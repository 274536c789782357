#pragma once
// `snake3 tune`: the search for the fastest (or cheapest) feasible gait on the physics body
// (docs/tuner.md). One candidate = gait.alpha, gait.kn, gait.wave_speed; its evaluation is the
// planner's check with the configured limits, then - if it passes - a `snake3 run --sim` with
// sim.backend: physics (the same Connection, Robot and PhysicsProbe as the run command) on one
// body or, robust, on several bodies sampled around the model. The search (tune_search()) maps
// the box onto the planner's feasible region, fits a model of speed and load to short physics
// runs and refines along the load limit; the chosen gait is confirmed by a run of tune.duration.
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"

namespace snake3::app {

// Whether this build can tune: MuJoCo (the physics backend) and NLopt were both found.
[[nodiscard]] bool tune_available();

enum class TuneObjective { kSpeed, kCostOfTransport };

// The three tuned keys, in this order everywhere (CSV, bounds, --set).
inline constexpr int kTuneParams = 3;
inline constexpr std::array<const char*, kTuneParams> kTuneKeys{"gait.alpha", "gait.kn",
                                                                "gait.wave_speed"};
using TuneVector = std::array<double, kTuneParams>;  // alpha (rad), K_n, wave speed (m/s)

// What bound a candidate: the worst of its limits (None: feasible).
enum class TuneLimit {
  kNone,
  kJointRange,    // planner: limits.joint_range_deg
  kJointSpeed,    // planner: limits.max_joint_speed_dps
  kJointTorque,   // planner: limits.max_torque_nm x (1 - limits.torque_margin)
  kStability,     // planner: limits.check_stability (CoM outside the supports)
  kMeasuredLoad,  // physics run: a servo's measured peak load above the usable torque
  kServoAlarm,    // physics run: a servo alarm or bus fault (the run's exit 3)
  kNoTravel,      // physics run: the body did not go head first (cost of transport undefined)
};
inline constexpr unsigned kTuneLimits = static_cast<unsigned>(TuneLimit::kNoTravel) + 1;
// "joint torque (limits.max_torque_nm x (1 - limits.torque_margin))" and the like.
[[nodiscard]] std::string describe(TuneLimit l);
// The CSV word: none, joint_range, joint_speed, joint_torque, stability, measured_load, ...
[[nodiscard]] const char* csv_name(TuneLimit l);

// A body the candidates run on: the model's, or one sampled around it (docs/tuner.md, "Robust
// tuning"). The servo's torque constant scales its stall torque, hence what it can deliver and
// the usable torque its load is judged against.
struct TuneBody {
  std::string name;           // "nominal", "heavy, mu 0.5, weak servo", ...
  double mass_scale = 1.0;    // robot.link_mass x
  double mu = 0.0;            // contact.mu
  double torque_scale = 1.0;  // the servos' torque constant (stall torque) x
};
// The nominal body alone, or (robust) the nominal one and the corners of link mass +-10 %,
// contact.mu 0.2 and 0.5 with servos 10 % weaker, the heavier first.
[[nodiscard]] std::vector<TuneBody> tune_bodies(const config::Config& cfg, bool robust);

// One body's physics run of a candidate.
struct TuneBodyRun {
  int run_exit = 0;
  bool feasible = false;
  double speed_mps = 0;
  double travel_m = 0;
  double cost_of_transport = 0;
  double usable_nm = 0;  // what this body's servos may carry: torque_scale x the usable torque
  std::vector<double> peak_load_nm;
  std::string note;
};

// What a candidate is (the CSV's phase).
enum class TunePhase {
  kOwn,      // the configuration's own gait
  kDesign,   // the initial design over the planner's feasible region
  kModel,    // the best of the fitted model inside the trust region
  kRefine,   // along the active limit (the load): at the incumbent's shape, or a line search
  kConfirm,  // a run of tune.duration of a finalist
  kSingle,   // a one-off evaluation (tune_evaluate() outside the search)
};
[[nodiscard]] const char* csv_name(TunePhase p);

struct TuneEvaluation {
  int index = 0;   // 0-based, in the order of the CSV (as evaluated)
  int island = 0;  // the slot in its batch (batches are evaluated on --jobs threads)
  TunePhase phase = TunePhase::kSingle;
  TuneVector x{};
  double period_s = 0;  // wave period L / (K_n v)
  bool planner_ok = false;
  bool ran = false;  // the physics run was made (the planner passed)
  int run_exit = 0;  // the run's exit code (0, 3 fault, ...)
  bool feasible = false;
  TuneLimit binding = TuneLimit::kNone;  // the worst limit (when infeasible: the one broken)
  unsigned broken = 0;                   // every limit broken: bit 1 << TuneLimit
  [[nodiscard]] bool breaks(TuneLimit l) const {
    return (broken & (1U << static_cast<unsigned>(l))) != 0;
  }
  double constraint = 0;  // worst limit ratio - 1 over every limit (<= 0: within all)
  double objective = 0;   // what is minimised: -speed (mm/s) or the cost of transport
  double speed_mps = 0;   // steady speed (physics_run.hpp), + head first
  double cost_of_transport = 0;
  double travel_m = 0;
  std::vector<double> peak_load_nm;       // measured, per joint (the run summary's)
  std::vector<double> peak_predicted_nm;  // the planner's, per joint
  // Margins to each limit (limit - peak; negative = broken). Load: the usable torque minus the
  // largest measured peak load.
  double angle_margin_deg = 0, speed_margin_dps = 0, torque_margin_nm = 0, load_margin_nm = 0;
  double stability_margin_m = 0;
  std::string note;  // the planner's refusal or the run's fault, in its words
  // The runs: their gait time (s), the bodies run (robust: stops at the first that fails) and
  // the one that bound the candidate (its worst body; -1 before any run).
  double run_s = 0;
  std::vector<TuneBodyRun> bodies;
  int worst_body = -1;
  // Running totals when this candidate was done (the CSV's physics_runs, planner_checks).
  int physics_runs_total = 0;
  long long planner_checks_total = 0;
};

// The box searched: per key [lo, hi]; a key fixed by --set has lo == hi and is not searched.
struct TuneBox {
  TuneVector lo{}, hi{};
  std::array<bool, kTuneParams> fixed{};
};

// The box of `cfg` (tune.bounds, else the defaults of docs/tuner.md) with the keys `fixed`
// pinned to the configuration's value. Empty error when it lies within the limits; otherwise a
// message naming the key and the limit (exit 2).
[[nodiscard]] TuneBox tune_box(const config::Config& cfg,
                               const std::array<bool, kTuneParams>& fixed, std::string& error);

// The planner's check alone of `base` with the gait keys `x` (microseconds): fills the planner's
// part of `e` (peaks, margins, constraint, binding, note). True when the planner passes it.
bool tune_plan(const config::Config& base, const TuneVector& x, TuneEvaluation& e);

// One candidate: `base` with the gait keys `x`, through the planner and, when it passes, the
// physics run of `run_s` s of gait (<= 0: tune.duration) on every body of `bodies` (empty: the
// nominal one) until one fails. Thread-safe: every run builds its own bus, MuJoCo model, data.
[[nodiscard]] TuneEvaluation tune_evaluate(const config::Config& base, const TuneVector& x,
                                           TuneObjective objective, double run_s = 0,
                                           const std::vector<TuneBody>& bodies = {});

// One body's physics run of `base` with the gait keys `x` for `run_s` s of gait: the world of
// `body` behind the bus, the firmware with `base` (the robot does not know its body is not the
// model). No planner check: tune_plan()'s.
[[nodiscard]] TuneBodyRun tune_run_body(const config::Config& base, const TuneVector& x,
                                        const TuneBody& body, double run_s,
                                        TuneObjective objective);
// The candidate's figures from its bodies' runs (e.bodies, after tune_plan()): the worst case
// counts - the first body that failed, else the slowest - and the least load margin.
void tune_combine(TuneEvaluation& e, TuneObjective objective);

// The gait time of a candidate's short (screening) run: the ramps, tune.settle and a whole
// number of wave periods covering at least kScreenWindowS (never more than tune.duration).
inline constexpr double kScreenWindowS = 3.0;
[[nodiscard]] double screen_duration(const config::Config& cfg, const TuneVector& x);

struct TuneOptions {
  TuneObjective objective = TuneObjective::kSpeed;
  int evals = 0;        // physics runs in all (> 0), or 0 with budget_s
  double budget_s = 0;  // wall-clock budget (> 0), or 0 with evals
  int jobs = 1;         // threads the batches' runs are spread over
  std::uint64_t seed = 1;
  bool robust = false;  // every candidate on tune_bodies(cfg, true), the worst case counting
  bool screen = true;   // short runs while searching, tune.duration for the finalists
};

// Shared with the progress line while the search runs (written by the search). The best
// objective is behind a mutex, not a std::atomic<double>: the ARM920T has no lock-free 64-bit
// atomics (the cross link would need libatomic), and this is no tick.
class TuneProgress {
 public:
  std::atomic<int> done{0};          // candidates
  std::atomic<int> physics_runs{0};  // runs on the physics body (a robust candidate: several)
  std::atomic<long long> planner_checks{0};
  // Set (by SIGINT/SIGTERM) to end the search after the runs in flight.
  std::atomic<bool> stop{false};

  // A feasible evaluation's objective: kept when it is the lowest so far.
  void offer(double objective) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!best_ || objective < *best_) best_ = objective;
  }
  [[nodiscard]] std::optional<double> best() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return best_;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<double> best_;
};

struct TuneResult {
  std::vector<TuneEvaluation> evaluations;  // every one, in CSV order
  std::optional<std::size_t> best;          // index of the chosen one (feasible), if any
  bool confirmed = false;    // `best` was run for tune.duration (false: a screening run only)
  bool interrupted = false;  // the search was stopped (TuneProgress::stop) before its end
  // The planner's survey of the box before any physics run: the grid's points and, per limit
  // (bit 1 << TuneLimit), how many of them broke it; planner_ok of them passed the planner.
  int survey_points = 0;
  int survey_ok = 0;
  std::array<int, kTuneLimits> survey_broken{};
  std::vector<TuneBody> bodies;  // the bodies every candidate was run on
  int physics_runs = 0;
  long long planner_checks = 0;
};

// The search (docs/tuner.md, "Method"). Deterministic for a given seed with `evals` (whatever
// --jobs: the batches do not depend on it).
[[nodiscard]] TuneResult tune_search(const config::Config& base, const TuneBox& box,
                                     const TuneOptions& opt, TuneProgress& progress);

}  // namespace snake3::app
