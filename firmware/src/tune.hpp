#pragma once
// `snake3 tune`: the search for the fastest (or cheapest) feasible gait on the physics body
// (docs/tuner.md). One candidate = gait.alpha, gait.kn, gait.wave_speed; its evaluation is the
// planner's check with the configured limits, then - if it passes - a whole `snake3 run --sim`
// with sim.backend: physics (the same Connection, Robot and PhysicsProbe as the run command) of
// tune.duration s of gait. The search is NLopt's GN_ISRES then LN_COBYLA on independent islands,
// one per job (tune_search()).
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
// "joint torque (limits.max_torque_nm x (1 - limits.torque_margin))" and the like.
[[nodiscard]] std::string describe(TuneLimit l);
// The CSV word: none, joint_range, joint_speed, joint_torque, stability, measured_load, ...
[[nodiscard]] const char* csv_name(TuneLimit l);

struct TuneEvaluation {
  int index = 0;       // 0-based, in the order of the CSV (island by island, then as evaluated)
  int island = 0;      // the job whose search evaluated it
  bool local = false;  // LN_COBYLA refinement (false: GN_ISRES global phase)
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

// One candidate: `base` with the gait keys `x`, through the planner and the physics run.
// Thread-safe: every call builds its own bus, MuJoCo model and data.
[[nodiscard]] TuneEvaluation tune_evaluate(const config::Config& base, const TuneVector& x,
                                           TuneObjective objective);

struct TuneOptions {
  TuneObjective objective = TuneObjective::kSpeed;
  int evals = 0;        // total evaluations (> 0), or 0 with budget_s
  double budget_s = 0;  // wall-clock budget (> 0), or 0 with evals
  int jobs = 1;         // islands, one thread each
  std::uint64_t seed = 1;
};

// Shared with the progress line while the search runs (written by the islands). The best
// objective is behind a mutex, not a std::atomic<double>: the ARM920T has no lock-free 64-bit
// atomics (the cross link would need libatomic), and this is no tick.
class TuneProgress {
 public:
  std::atomic<int> done{0};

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
};

// The search (docs/tuner.md, "Method"). Deterministic for a given seed and jobs with `evals`.
[[nodiscard]] TuneResult tune_search(const config::Config& base, const TuneBox& box,
                                     const TuneOptions& opt, TuneProgress& progress);

}  // namespace snake3::app
