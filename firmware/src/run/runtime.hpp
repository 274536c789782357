#pragma once
// The firmware runtime: safe start-up, the fixed-rate gait loop, fault monitoring and policies,
// telemetry and the run summary. Library-like: it runs on whatever port, clock and direction
// pin it is given, so the same code drives a real TTY (hal::TtyPort + LinuxClock), dxl-sim
// over a pty, and the in-process sim::VirtualBus on its SimClock (tests, --sim).
//
// Lifecycle (configure -> activate -> cyclic -> deactivate), one file a stage:
//   plan_gait()         the run's options validated (exit 2), the planner's bounded check
//                       with the configured limits (refused: exit 4), all before the bus
//                       (runtime_plan.cpp)
//   open_and_check()    ping every configured ID, check the model       (fails: exit 5)
//   configure_servos()  EEPROM written only where it differs, verified  (fails: exit 5)
//                       (servo_setup.cpp)
//   activate()          goals = present pose, torque on                 (fails: exit 5)
//   begin_loop(); while (tick()) {}    approach to the first pose, then the gait
//                       (runtime_loop.cpp)
//   finish()            rest/fault policy (fault_policy.cpp), telemetry flushed, summary
//                       (run_summary.cpp) -> exit code
// run() does all of it (runtime.cpp). tick() neither allocates nor throws nor logs (counters
// only).
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "run/console_link.hpp"
#include "run/fault_monitor.hpp"
#include "run/loop_scheduler.hpp"
#include "run/realtime.hpp"
#include "run/run_summary.hpp"
#include "run/servo_setup.hpp"
#include "run/signals.hpp"
#include "run/telemetry.hpp"
#include "snake3/config/config.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/joint_map.hpp"
#include "snake3/gait/live_gait.hpp"
#include "snake3/gait/params.hpp"
#include "snake3/gait/plan.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/hal/clock.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::app {

inline constexpr int kMaxServos = 32;

struct RunOptions {
  std::string port_path = "sim:";  // passed to SerialPort::open
  std::uint32_t baud = 0;          // 0: the configuration's bus.baud
  double duration_s = -1;          // run length (s of gait); < 0: the configuration's
  std::string telemetry_path;      // "" = no telemetry file
  // The run's input files (what names each, its path): the telemetry file may be none of them.
  std::vector<TelemetryInput> telemetry_inputs;
  bool lossless_telemetry = false;  // simulated time: the tick may wait for the writer
  bool realtime_priority = true;    // try SCHED_FIFO + mlockall for the loop
  bool status_line = true;          // the once-a-second console status line
  bool handle_signals = true;       // the stop signals end the gait (see signals.hpp)
  // Round-robin feedback when full feedback does not fit the period. Off only to measure how
  // fast full feedback can go (the wire-timing benchmark).
  bool adapt_feedback = true;
  // Columns the backend appends to the telemetry (sim.backend: physics: the body's CoM).
  TelemetryExtra telemetry_extra;
  // false (`snake3 run --no-plan-check`): a gait the planner refuses for torque, joint speed or
  // stability runs anyway (logged), so the servos' own limits and the fault rules meet it - how
  // an overload is shown on the physics-backed bus. A joint-range refusal still stands (exit 4),
  // and the last-line range check before every goal is never skipped.
  bool plan_check = true;
  // Called at the end of every tick with its gait time (s; negative during the approach), after
  // the feedback reads: the physics run's steady-speed probe (physics_run.hpp). It runs inside
  // the tick: it must not allocate, block or throw.
  std::function<void(double)> on_tick;
  // The operator console's hand-offs (`snake3 run --http`, docs/console.md), or none. The tick
  // publishes its state there and takes the console's commands; it never waits for either.
  ConsoleLink* console = nullptr;
  // `--wait-for-start`: after torque on, hold the present pose until the console's
  // POST /api/start, then the approach and the gait.
  bool wait_for_start = false;
};

// RunOptions::duration_s when no --duration was given (the configuration's run length).
inline constexpr double kConfiguredDuration = -1;
// The loop rates a run accepts (--rate, loop.rate_hz).
inline constexpr double kMinRunRateHz = 1;
inline constexpr double kMaxRunRateHz = 1000;

// The run's options against the configuration, before anything touches the bus: the loop rate
// in kMinRunRateHz..kMaxRunRateHz, --duration finite and > 0 (or kConfiguredDuration), the
// continuous gait's ramps fitting twice in the run. The message (exit 2), or empty.
[[nodiscard]] std::optional<std::string> validate_run(const config::Config& cfg,
                                                      const RunOptions& opt);

// The console's head lifts the run's summary keeps (more are run, not summarised).
inline constexpr std::size_t kMaxConsoleLifts = 16;

class Robot {
 public:
  Robot(hal::SerialPort& port, hal::Clock& clock, hal::DirectionPin& pin, config::Config cfg,
        RunOptions options);
  ~Robot();
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;

  // Opens the telemetry file (refused: exit 2, before the first byte on the bus), then the
  // port, and pings every configured ID.
  StartupStatus open_and_check();
  StartupStatus configure_servos();
  StartupStatus plan_gait();
  StartupStatus activate();
  // Works out the wire budget, enters real time, starts the schedule.
  StartupStatus begin_loop();
  // One tick. False once the loop is over (gait done, stopped at rest, or a fault).
  bool tick();
  // Fault policy (or rest policy after a finish/stop), telemetry flushed; the exit code.
  int finish();
  // All of the above; logs each step and the start-up failures.
  int run();

  [[nodiscard]] const RunSummary& summary() const { return summary_; }
  [[nodiscard]] dxl::Bus& bus() { return bus_; }
  [[nodiscard]] const config::Config& config() const { return cfg_; }
  [[nodiscard]] const std::vector<JointMap>& joints() const { return joints_; }
  [[nodiscard]] const FaultMonitor& monitor() const { return monitor_; }
  [[nodiscard]] const gait::Trajectory* trajectory() const { return trajectory_.get(); }
  // Gait time of the tick just run (s; negative during the approach).
  [[nodiscard]] double gait_time_s() const { return last_t_s_; }
  // Gait time at which the approach ended and the gait began, on the run's clock.
  [[nodiscard]] hal::Nanos gait_start() const { return gait_t0_; }
  // Asks the loop to ramp the gait to rest (what SIGINT does).
  void request_stop() { stop_requested_ = true; }
  // The gait the loop samples (the configured one, with the console's changes).
  [[nodiscard]] const gait::LiveGait& live_gait() const { return live_; }

 private:
  enum class Phase { kWaiting, kApproach, kGait, kStopping, kDone, kFault };
  // How a stop request ended the loop: the ramp to rest (one signal, or a stop by request),
  // during the approach (held where it was), or at once (a second signal during the ramp).
  enum class StopKind { kNone, kRamp, kDuringApproach, kWhileWaiting, kAtOnce };

  void sample_goals(const TickTiming& timing);
  bool send_goals();
  void read_feedback(double t_s);
  void check_torque(double t_s);
  void read_back_final_state();
  void status_line_if_due();
  StartupStatus open_telemetry();
  void install_signals();
  void apply_policy(bool fault);
  [[nodiscard]] std::string describe_fault() const;
  // The console's end of the tick (runtime_console.cpp): its commands at the start, the state
  // at the end; publish_final() after the policy.
  void take_console_commands(const TickTiming& timing);
  void publish_console(const TickTiming& timing, hal::Nanos busy);
  void publish_final();
  void start_approach(hal::Nanos at);
  // The head lift (runtime_maneuver.cpp): the scheduled maneuvers started one tick ahead of
  // their time (so the blend begins on it), and what the servos measure while a lift is held.
  // Neither allocates (summary_.lifts is reserved in plan_gait()).
  void run_maneuvers(double period_s);
  void measure_lift();
  // Starts a lift (`source` names it in the summary) or a lowering on live_ at t0; the refusal.
  gait::RetargetRefusal start_lift(double t0_s, int links, double angle_rad, double ramp_s,
                                   const char* source, int index);
  gait::RetargetRefusal start_lowering(double t0_s, double ramp_s);

  hal::SerialPort& port_;
  hal::Clock& clock_;
  hal::DirectionPin& pin_;
  config::Config cfg_;
  RunOptions opt_;
  dxl::Bus bus_;
  std::vector<JointMap> joints_;
  int n_ = 0;

  std::unique_ptr<gait::Trajectory> trajectory_;
  gait::LiveGait live_{};  // what the tick samples: trajectory_'s gait with the console's changes
  double run_end_s_ = 0;   // gait time at which the run is over (at rest)
  double stop_ramp_s_ = 1.0;
  std::vector<double> predicted_peak_nm_;
  std::size_t next_maneuver_ = 0;  // of cfg_.maneuvers
  int lift_index_ = -1;            // summary_.lifts entry of the lift in effect

  LoopScheduler sched_;
  FaultMonitor monitor_;
  std::unique_ptr<TelemetryWriter> telemetry_;
  std::optional<RealtimeScope> realtime_;

  Phase phase_ = Phase::kApproach;
  bool stop_requested_ = false;
  StopKind stop_kind_ = StopKind::kNone;
  bool loop_begun_ = false;
  std::optional<StopSignalScope> signals_;  // our signal dispositions, while in place
  int signals_seen_ = 0;
  hal::Nanos approach_t0_{0};
  double approach_s_ = 0;
  hal::Nanos gait_t0_{0};
  std::int64_t approach_ticks_ = 1;
  double last_t_s_ = 0;
  // The console: an emergency relax asked for, a stop asked by it (the summary says who), the
  // answers to its last commands, the rate and lateness over the last whole second.
  bool relax_requested_ = false;
  bool console_stop_ = false;
  std::array<char, 48> console_from_{};  // the address the console's stop or relax came from
  bool console_extra_started_ = false;   // the extra columns of the first tick, kept
  std::array<double, kMaxExtraColumns> console_extra_start_{};
  std::array<CommandAck, kConsoleQueueSlots> console_acks_{};
  hal::Nanos console_window_start_{0};
  std::int64_t console_window_ticks_ = 0;
  hal::Nanos console_window_late_{0};
  double console_rate_hz_ = 0;
  double console_worst_late_us_ = 0;
  std::array<double, kMaxServos> approach_from_rad_{};
  std::array<double, kMaxServos> first_pose_rad_{};

  // Per-tick buffers (preallocated; the tick writes into them).
  gait::JointSample sample_{};
  std::array<double, kMaxServos> goal_rad_{};
  std::array<double, kMaxServos> speed_radps_{};
  std::array<std::uint16_t, kMaxServos> goal_units_{};
  std::array<std::uint16_t, kMaxServos> last_sent_units_{};
  bool any_goal_sent_ = false;
  std::array<std::array<std::uint8_t, 4>, kMaxServos> sync_data_{};
  std::array<dxl::SyncEntry, kMaxServos> sync_entries_{};
  TelemetryRow row_{};
  std::size_t extra_columns_ = 0;  // of opt_.telemetry_extra, when the telemetry is open
  int reads_per_tick_ = 0;
  int rr_next_ = 0;
  int torque_reads_per_tick_ = 1;
  int torque_every_ticks_ = 1;  // Torque Enable reads on one tick in this many
  int torque_tick_ = 0;
  int torque_rr_next_ = 0;
  bool out_of_time_ = false;     // a read of this tick had no time: no other read is tried
  bool torque_overdue_ = false;  // the last Torque Enable reads due had no time: next tick
  // The tick's reads end by read_limit_ = the slot's start + read_window_ (a share of the
  // period); a read that could not is not started (counted in the summary).
  // read_window_ when the read floor alone exceeds the tick's share (no bound at all: an hour).
  static constexpr hal::Nanos kUnboundedReadWindow{3'600'000'000'000};
  hal::Nanos read_window_{0};
  hal::Nanos read_limit_{hal::Nanos::max()};
  // Tracking supervision: what the servo's lag explains of |present - goal| this tick.
  double tracking_lag_s_ = 0;
  std::array<double, kMaxServos> track_allow_rad_{};
  std::array<double, kMaxServos> approach_offset_rad_{};  // |present - start| at activation
  std::array<double, kMaxServos> tracking_worst_rad_{};

  // Counters, reported outside the tick (status line, summary).
  RunSummary summary_{};
  hal::Nanos next_status_{0};
  hal::Nanos last_batch_{0};  // when the last telemetry batch went to the writer
  std::int64_t status_ticks_ = 0;
  hal::Nanos status_worst_late_{0};
  double status_peak_load_nm_ = 0;
  std::uint64_t eeprom_writes_ = 0;
};

}  // namespace snake3::app
