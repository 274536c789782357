#pragma once
// The fault monitor of the gait loop. Fed once a tick with what the bus
// reported; latches the first fault, which the loop turns into its fault policy (hold/relax) and
// exit 3. Pure bookkeeping: no I/O, no allocation, no logging (describe() is for after the loop).
//
// A fault is any of:
//  - a status error bit among kFaultErrorMask (input voltage, angle limit, overheating,
//    overload) in a reply of any servo;
//  - kMissingRepliesLimit consecutive missing (or unusable: checksum, wrong ID, truncated)
//    replies from one servo;
//  - a bus error (the port gone or failing);
//  - the missed-deadline budget exceeded (loop.missed_deadline_budget late ticks in a row);
//  - a measured load above the torque limit (limits.max_torque_nm) for longer than
//    loop.overload_time_s: an overload before the servo's own alarm trips;
//  - a goal outside the joint range reaching the last-line check (an internal fault: whatever
//    computed it, it is never sent), or one further from the last goal sent to that servo than
//    the joint speed limit allows in the time between them (the driver's rate guard);
//  - a tracking error (present against commanded position, less what the servo's lag explains)
//    above loop.max_tracking_error_deg for longer than loop.tracking_fault_s: a servo that does
//    not follow (limp, blocked, slipping);
//  - Torque Enable read back 0 from a servo the loop drives: another master turned it off, or
//    the servo reset (a brown-out: its RAM powers up with the torque off);
//  - a telemetry write that failed (the record of the run is no longer complete: a full disk,
//    a file size limit, a reader of standard output that went away);
//  - a stall of the loop: a tick that started more than loop.max_stall_s after its slot (the
//    process stopped or the host stalled); the trajectory is never resumed where the clock
//    jumped to;
//  - a servo left unsupervised: no read of its feedback (or of its Torque Enable) finished,
//    answered or missing, for longer than its bound (set_supervision_bounds()): the bus had no
//    time for it in the ticks since, so nothing is known of it.
#include <array>
#include <cstdint>
#include <string>

namespace snake3::app {

inline constexpr int kMonitorMaxJoints = 32;
inline constexpr int kMissingRepliesLimit = 3;
// Error byte bits: 0 input voltage, 1 angle
// limit, 2 overheating, 5 overload. Range (3), checksum (4) and instruction (6) describe the
// instruction a servo received, not the robot: they are counted, not faults.
inline constexpr std::uint8_t kFaultErrorMask = 0x01 | 0x02 | 0x04 | 0x20;

enum class FaultKind {
  kNone,
  kServoError,      // error bit in a status packet
  kNoReply,         // kMissingRepliesLimit consecutive missing replies
  kBusError,        // port or bus failure
  kDeadlines,       // missed-deadline budget exceeded
  kOverload,        // measured load above the limit for too long
  kGoalOutOfRange,  // last-line limit check refused a goal (internal)
  kTracking,        // present position does not follow the commanded one
  kTorqueOff,       // Torque Enable read back 0 while the loop drives the servo
  kTelemetry,       // writing the telemetry file failed
  kStall,           // a tick started more than loop.max_stall_s after its slot
  kGoalTooFast,     // the driver's rate guard refused a goal (internal)
  kUnsupervised,    // a servo not read within its supervision bound (no time on the bus)
};

// Which reads a kUnsupervised fault is about (Fault::code).
enum class ReadKind : std::uint8_t { kFeedback = 0, kTorqueEnable = 1 };

[[nodiscard]] const char* to_string(FaultKind k);

struct Fault {
  FaultKind kind = FaultKind::kNone;
  int joint = 0;  // 1-based joint, 0 when not one servo's (bus, deadlines)
  int id = -1;    // servo ID, -1 when not one servo's
  std::uint8_t error_bits = 0;
  double t_s = 0;  // gait time of detection
  // load N·m (overload), goal rad (out of range), late ticks (deadlines), tracking error rad,
  // the gap in s (stall), the step in rad (too fast), seconds since the last read
  // (unsupervised)
  double value = 0;
  int code = 0;        // the bus error code (BusError as int) when kind == kBusError; the
                       // ReadKind when kind == kUnsupervised
  double bound_s = 0;  // the bound exceeded (unsupervised)
  std::string detail;  // filled by describe() after the loop, never in the tick
};

struct MonitorConfig {
  int joints = 0;
  std::array<int, kMonitorMaxJoints> ids{};
  double load_limit_nm = 1.5;
  double overload_time_s = 0.5;
  double tracking_limit_rad = 0.26;
  double tracking_time_s = 0.2;
};

class FaultMonitor {
 public:
  explicit FaultMonitor(const MonitorConfig& cfg) : cfg_(cfg) {}

  // A usable reply from joint (0-based index) with its error byte and measured |load|.
  void on_reply(int joint, std::uint8_t error_bits, double load_nm, double t_s);
  // No usable reply from joint this tick.
  void on_missing(int joint, double t_s);
  void on_bus_error(int code, double t_s);
  void on_deadlines_exceeded(int consecutive, double t_s);
  void on_goal_out_of_range(int joint, double goal_rad, double t_s);
  // The driver's rate guard refused the tick's goals; `step_rad`: joint's step from its last
  // goal sent (the largest of the tick's).
  void on_goal_too_fast(int joint, double step_rad, double t_s);
  // The joint's tracking error this tick (rad, already less what its lag explains; <= 0: on
  // track).
  void on_tracking(int joint, double excess_rad, double t_s);
  // Torque Enable as read back from the joint's servo.
  void on_torque_enable(int joint, bool on, double t_s);
  void on_telemetry_failed(double t_s) { trip(FaultKind::kTelemetry, -1, t_s); }
  // The loop was away `gap_s` (more than loop.max_stall_s) before this tick.
  void on_stall(double gap_s, double t_s);

  // Supervision bounds (s): every servo's feedback and Torque Enable must each be read (the
  // read finished: a reply or a missing one) at least this often. 0: not checked.
  void set_supervision_bounds(double feedback_s, double torque_s);
  // A read of `kind` of joint finished this tick (answered or counted missing).
  void on_read(int joint, ReadKind kind, double t_s);
  // Once a tick: trips kUnsupervised for the first servo past a bound. The first call starts
  // every servo's clock.
  void check_supervision(double t_s);

  [[nodiscard]] bool tripped() const { return fault_.kind != FaultKind::kNone; }
  [[nodiscard]] const Fault& fault() const { return fault_; }
  // Per-joint: is this servo itself at fault (so `hold` relaxes it, keeps the others)?
  [[nodiscard]] bool joint_faulted(int joint) const;
  [[nodiscard]] std::int64_t missing_total() const { return missing_total_; }
  [[nodiscard]] std::int64_t other_error_bits_total() const { return other_bits_total_; }
  [[nodiscard]] std::uint8_t error_bits_seen(int joint) const {
    return bits_seen_[static_cast<std::size_t>(joint)];
  }

 private:
  void trip(FaultKind k, int joint, double t_s);

  MonitorConfig cfg_;
  Fault fault_{};
  std::array<int, kMonitorMaxJoints> missing_run_{};
  std::array<double, kMonitorMaxJoints> over_since_s_{};  // < 0: not above the limit
  std::array<bool, kMonitorMaxJoints> over_{};
  std::array<double, kMonitorMaxJoints> off_track_since_s_{};
  std::array<bool, kMonitorMaxJoints> off_track_{};
  std::array<std::uint8_t, kMonitorMaxJoints> bits_seen_{};
  std::int64_t missing_total_ = 0;
  std::int64_t other_bits_total_ = 0;
  double bound_s_[2] = {0, 0};  // by ReadKind
  bool supervising_ = false;
  std::array<std::array<double, kMonitorMaxJoints>, 2> last_read_s_{};  // by ReadKind
};

}  // namespace snake3::app
