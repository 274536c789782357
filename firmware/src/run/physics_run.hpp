#pragma once
// sim.backend: physics in `snake3 run --sim`: the body's centre of mass as telemetry
// columns, and the travel line of the run summary. Both are empty on the simple backend, on a
// port, and in a build without MuJoCo.
//
// The steady speed (docs/tuner.md, "Objective"): the CoM's x travel over the window
// [gait.ramp + tune.settle, duration - gait.ramp] of gait time, divided by the window's length -
// the cruise at full amplitude once the start ramp has settled, up to where the stop ramp
// begins. `snake3 run` prints it and `snake3 tune` optimises it, both through PhysicsProbe.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cli/connection.hpp"
#include "run/telemetry.hpp"

namespace snake3::app {

// The telemetry columns com_x_m,com_z_m: the body's CoM in the physics world at the end of each
// tick's bus transactions (m; x forward, so head-first progress is +x; z up from the floor).
// The sampler neither allocates nor throws (MuJoCo's kinematics on its own buffers).
[[nodiscard]] TelemetryExtra physics_telemetry(Connection& conn);

// The steady-speed window of a continuous gait that runs `duration_s` s of gait (s of gait time).
struct SteadyWindow {
  double begin_s = 0;
  double end_s = 0;
};
// Empty for the paper profile, a run until stopped (duration <= 0) and a window of no length.
[[nodiscard]] std::optional<SteadyWindow> steady_window(const config::Config& cfg,
                                                        double duration_s);

// What the probe measured over the window: the ticks at its ends (the first at or after
// begin_s, the last at or before end_s) and the CoM travel and motor work between them.
struct SteadyMeasure {
  bool complete = false;  // both ends were reached (the run was not cut short)
  double t0_s = 0, t1_s = 0;
  double travel_m = 0;  // CoM x at t1 - at t0 (+ = head first)
  double work_j = 0;    // mechanical work of the motors in between (World::mechanical_work_j)
  double weight_n = 0;  // m g of the body
  double period_s = 0;  // the configured wave's period (body length / K_n / |wave speed|)
  [[nodiscard]] double speed_mps() const { return t1_s > t0_s ? travel_m / (t1_s - t0_s) : 0.0; }
  // Work over weight x distance (dimensionless); infinity when the body did not go head first.
  [[nodiscard]] double cost_of_transport() const;
};

// Samples the physics body at the window's ends, tick by tick (RunOptions::on_tick = hook()).
// Without a physics body or a window it measures nothing. Must outlive the run it is hooked to.
class PhysicsProbe {
 public:
  PhysicsProbe(Connection& conn, const config::Config& cfg, double duration_s);
  [[nodiscard]] bool active() const { return model_ != nullptr && window_.has_value(); }
  [[nodiscard]] std::function<void(double)> hook();
  [[nodiscard]] const SteadyMeasure& measure() const { return m_; }
  [[nodiscard]] const std::optional<SteadyWindow>& window() const { return window_; }

 private:
  void on_tick(double t_s);
  sim::physics::PhysicsLoadModel* model_ = nullptr;
  std::optional<SteadyWindow> window_;
  SteadyMeasure m_;
  bool started_ = false;
  double x0_ = 0, w0_ = 0;
  double tick_s_ = 0.01;  // the loop's period (s)
};

// The terrain's features on the physics body (docs/terrain.md), sampled every tick: per feature,
// when the head and when the whole body were across (its axis line past the far edge), the lowest
// point of the body over it (the axis line's lowest point over the feature minus
// robot.joint_axis_height, m), the peak load the servos measured while the body was at it, and
// whether a link touched a gap's bottom - a failure, exit 3. Inactive without a terrain or a
// physics body. The per-tick sample neither allocates nor throws.
struct FeatureMeasure {
  double begin_m = 0, end_m = 0;  // the stretch of x (m) the feature covers
  bool gap = false;
  bool head_across = false, across = false;
  double head_across_t_s = 0, across_t_s = 0;
  double head_at_across_m = 0;  // the head's x when the tail got across
  bool reached = false;         // some of the body was over the stretch
  double lowest_z_m = 0;
  double peak_load_nm = 0;
  int peak_joint = 0;  // our numbering
  bool touched_bottom = false;
  double bottom_t_s = 0;
  bool engaged_at_end = false;  // the body was at the feature when the run ended
};

class TerrainProbe {
 public:
  TerrainProbe(Connection& conn, const config::Config& cfg);
  [[nodiscard]] bool active() const { return model_ != nullptr && !features_.empty(); }
  void on_tick(double t_s);
  [[nodiscard]] const std::vector<FeatureMeasure>& features() const { return features_; }
  // A link touched a gap's bottom.
  [[nodiscard]] bool failed() const;
  // One line per feature (empty when inactive); `exit_code` is the run's (a fault during a
  // feature is named there).
  [[nodiscard]] std::string summary(const config::Config& cfg, int exit_code) const;

 private:
  sim::physics::PhysicsLoadModel* model_ = nullptr;
  std::vector<FeatureMeasure> features_;
  double axis_height_m_ = 0;
  int links_ = 0;
  double period_s_ = 0;  // the configured wave's period
  bool started_ = false;
  double head_start_m_ = 0;  // the head's x at the first tick
};

// The head lifts of cfg.maneuvers on the physics body (docs/terrain.md), sampled every tick of
// each hold (from the end of the lift's ramp to the lowering, or the run's end): the lowest the
// head tip and the lifted links' joints came above the floor (axis line minus
// robot.joint_axis_height, m). Inactive without maneuvers or a physics body; no allocation per
// tick.
struct LiftMeasure {
  int index = 0;  // into cfg.maneuvers
  int links = 0;
  double from_s = 0, to_s = 0;  // the hold
  bool seen = false;
  double head_min_m = 0, head_max_m = 0;
  double lifted_min_m = 0;  // the lowest of the points ahead of the holding joint
};

class LiftProbe {
 public:
  LiftProbe(Connection& conn, const config::Config& cfg);
  [[nodiscard]] bool active() const { return model_ != nullptr && !lifts_.empty(); }
  void on_tick(double t_s);
  [[nodiscard]] const std::vector<LiftMeasure>& lifts() const { return lifts_; }
  // "physics: head lift maneuvers[0]: over the hold the head tip 0.071..0.075 m above the floor,
  // the lifted links at least 0.035 m\n" per lift; empty when inactive.
  [[nodiscard]] std::string summary() const;

 private:
  sim::physics::PhysicsLoadModel* model_ = nullptr;
  std::vector<LiftMeasure> lifts_;
  double axis_height_m_ = 0;
};

// "physics: CoM travelled 61.3 mm head first in 7.32 s simulated (mean 8.4 mm/s)\n", or "";
// with a probe that measured its window, a second line with the steady speed and cost of
// transport, and a third with the stride per wave cycle (the steady speed times the wave's
// period: what crossing.stride is calibrated from, docs/terrain.md).
[[nodiscard]] std::string physics_summary(Connection& conn, const PhysicsProbe* probe = nullptr);

}  // namespace snake3::app
