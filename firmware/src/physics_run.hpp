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

#include "connection.hpp"
#include "telemetry.hpp"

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

// "physics: CoM travelled 61.3 mm head first in 7.32 s simulated (mean 8.4 mm/s)\n", or "";
// with a probe that measured its window, a second line with the steady speed and cost of
// transport.
[[nodiscard]] std::string physics_summary(Connection& conn, const PhysicsProbe* probe = nullptr);

}  // namespace snake3::app
