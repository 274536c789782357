#pragma once
// The hand-offs between the control loop and the operator console's HTTP threads
// (docs/console.md). Both are fixed-size and non-blocking for the loop:
//  - TripleBuffer<ConsoleSnapshot>: the tick writes the whole state once a tick into its own
//    slot and publishes it with one atomic exchange; readers take the latest published slot.
//    The writer never waits, never sees a reader, and a reader never sees a torn snapshot.
//  - SpscRing<ConsoleCommand, 8>: the HTTP side pushes commands (stop, relax, start, a planned
//    gait change); the tick pops them at its start. Full: the request is answered 503, the loop
//    never waits.
// Every atomic is a 32-bit one: the ARM920T (ARMv4T) has no lock-free 64-bit atomics (a 64-bit
// std::atomic would need libatomic's locks). The mutexes below serialise the HTTP threads among
// themselves (several readers of the snapshot, several producers of commands); the tick never
// takes them.
#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <type_traits>

#include "run/fault_monitor.hpp"
#include "run/telemetry.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/gait/crossing_schedule.hpp"
#include "snake3/gait/live_gait.hpp"

namespace snake3::app {

// Single writer, single reader (readers serialised by the caller). The writer fills write_slot()
// and calls publish(); the reader calls acquire() and reads read_slot() until its next acquire().
template <class T>
class TripleBuffer {
 public:
  static_assert(std::is_trivially_copyable_v<T>, "the snapshot is copied as bytes");

  [[nodiscard]] T& write_slot() { return slots_[write_]; }
  // Hands write_slot() over; the writer then owns a slot no reader holds.
  void publish() {
    const std::uint32_t prev = middle_.exchange(write_ | kFresh, std::memory_order_acq_rel);
    write_ = prev & kIndex;
  }
  // Takes the latest published slot if there is a new one; true if it changed.
  bool acquire() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint32_t prev = middle_.exchange(read_, std::memory_order_acq_rel);
    read_ = prev & kIndex;
    return true;
  }
  [[nodiscard]] const T& read_slot() const { return slots_[read_]; }

 private:
  static constexpr std::uint32_t kIndex = 3;
  static constexpr std::uint32_t kFresh = 4;
  std::array<T, 3> slots_{};
  std::uint32_t write_ = 0;               // the writer's slot
  std::uint32_t read_ = 1;                // the reader's slot
  std::atomic<std::uint32_t> middle_{2};  // the slot in between, and whether it is fresh
};

// Single producer, single consumer (producers serialised by the caller); N a power of two.
template <class T, std::uint32_t N>
class SpscRing {
 public:
  static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>);

  // `start`: where the counters begin (tests start them just below 2^32 to see them wrap).
  explicit SpscRing(std::uint32_t start = 0) : head_(start), tail_(start) {}

  // False when full (nothing stored).
  bool push(const T& v) {
    const std::uint32_t h = head_.load(std::memory_order_relaxed);
    const std::uint32_t t = tail_.load(std::memory_order_acquire);
    if (h - t >= N) return false;
    items_[h & (N - 1)] = v;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  // False when empty.
  bool pop(T& out) {
    const std::uint32_t t = tail_.load(std::memory_order_relaxed);
    const std::uint32_t h = head_.load(std::memory_order_acquire);
    if (t == h) return false;
    out = items_[t & (N - 1)];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }
  [[nodiscard]] std::uint32_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  std::array<T, N> items_{};
  std::atomic<std::uint32_t> head_{0};  // wraps at 2^32: differences stay right
  std::atomic<std::uint32_t> tail_{0};
};

// What the run is doing, as GET /api/state names it.
enum class RunState : std::uint8_t {
  kStartup,   // before the loop (start-up, or waiting for POST /api/start)
  kApproach,  // moving to the first pose
  kGait,
  kStopping,  // ramping to rest
  kHolding,   // at rest (or where a fault left it), torque on: the hold policy ran
  kRelaxed,   // torque off on every servo (relax policy, POST /api/relax)
  kFault,     // a fault stopped the loop (the policy is being applied)
  kDone,      // over
};
[[nodiscard]] const char* to_string(RunState s);

inline constexpr std::uint32_t kConsoleQueueSlots = 8;
inline constexpr std::size_t kFaultTextChars = 240;

struct ConsoleCommand {
  enum class Kind : std::uint8_t { kStop, kRelax, kStart, kGait, kLiftHead, kLowerHead, kCross };
  Kind kind = Kind::kStop;
  std::uint32_t seq = 0;  // the producer's number, echoed in the snapshot's acks
  // kGait: the change the console's planner checked on a copy of the loop's LiveGait with
  // `base_changes` changes made: it starts at t0_s (gait time) and blends over ramp_s.
  double t0_s = 0;
  double ramp_s = 0;
  gait::LiveParams to{};
  int base_changes = 0;
  // Who asked (the peer's address, for the log and the summary; NUL-terminated).
  std::array<char, 48> from{};
  // kLiftHead / kLowerHead: the lift (links, angle) planned on a copy of the loop's LiveGait
  // with `base_lifts` lifts made; it starts at t0_s and blends over ramp_s.
  int links = 0;
  double angle_rad = 0;
  int base_lifts = 0;
  // kCross: the crossing's schedule (POST /api/maneuver cross_gap / climb_step) planned on a copy
  // of the loop's LiveGait with base_changes changes, base_lifts lifts and `base_crossings`
  // crossings; its first blend at t0_s.
  int base_crossings = 0;
  double ahead_m = 0;  // asked: the feature this far ahead of the head's estimate ...
  double head_m = 0;   // ... which was this far from its start (m)
  gait::CrossingSchedule schedule{};
};

// How the tick answered a command.
enum class CommandResult : std::uint8_t {
  kNone,
  kApplied,
  kTooLate,   // a gait change whose start time had passed when the tick saw it: plan again
  kConflict,  // a change meanwhile, a stop under way, not running the gait, or already started
};
struct CommandAck {
  std::uint32_t seq = 0;
  CommandResult result = CommandResult::kNone;
};

struct JointState {
  int id = 0;
  double goal_rad = 0, pos_rad = 0, speed_radps = 0, load_nm = 0;
  std::uint8_t err = 0;
  bool have_feedback = false;  // pos/speed/load/err read this tick
  bool read_once = false;      // ever read (the values are the last reading)
};

// One tick's state, as the console shows it (GET /api/state, /api/telemetry).
struct ConsoleSnapshot {
  std::uint32_t tick = 0;  // ticks since the loop began (0: no tick yet)
  RunState state = RunState::kStartup;
  bool waiting_for_start = false;
  double t_s = 0;             // gait time (s; negative during the approach)
  gait::LiveParams params{};  // the gait in use (blended during a change)
  bool blending = false;
  double rate_hz = 0;        // ticks over the last whole second
  double worst_late_us = 0;  // over the last whole second
  double tick_us = 0, late_us = 0;
  dxl::BusStats bus{};
  std::int64_t missing_replies = 0;
  int joints = 0;
  std::array<JointState, kMaxJoints> joint{};
  int extra_columns = 0;  // the telemetry's extra columns (physics: com_x_m, com_z_m)
  std::array<double, kMaxExtraColumns> extra{};
  // The extra columns at the loop's first tick (the page counts travel from there).
  bool have_extra_start = false;
  std::array<double, kMaxExtraColumns> extra_start{};
  // The fault, once the monitor tripped (text only after the loop: describing it allocates).
  FaultKind fault_kind = FaultKind::kNone;
  int fault_joint = 0;
  double fault_t_s = 0;
  std::array<char, kFaultTextChars> fault_text{};
  // The loop's LiveGait (for the console's planner), and the answers to the last commands.
  gait::LiveGait gait{};
  std::array<CommandAck, kConsoleQueueSlots> acks{};
  bool final = false;  // the last snapshot of the run (after the policy)
};

// The loop's end and the HTTP threads' end of the hand-offs. Owned by `snake3 run` (outlives the
// Robot and the server).
class ConsoleLink {
 public:
  // --- the loop's side (one thread: the tick; never blocks) ---
  [[nodiscard]] ConsoleSnapshot& write_slot() { return snapshots_.write_slot(); }
  void publish() { snapshots_.publish(); }
  bool pop_command(ConsoleCommand& out) { return commands_.pop(out); }

  // --- the HTTP side (any thread; serialised here) ---
  // A copy of the latest published snapshot (a default one before the first).
  ConsoleSnapshot latest() {
    const std::lock_guard<std::mutex> lock(read_mutex_);
    snapshots_.acquire();
    return snapshots_.read_slot();
  }
  // Queues a command with the next sequence number (returned; 0 when the queue is full).
  std::uint32_t push_command(ConsoleCommand c) {
    const std::lock_guard<std::mutex> lock(write_mutex_);
    c.seq = ++next_seq_;
    if (next_seq_ == 0) c.seq = ++next_seq_;  // 0 means "not queued"
    return commands_.push(c) ? c.seq : 0;
  }
  [[nodiscard]] std::uint32_t queued() const { return commands_.size(); }

 private:
  TripleBuffer<ConsoleSnapshot> snapshots_;
  SpscRing<ConsoleCommand, kConsoleQueueSlots> commands_;
  std::mutex read_mutex_;   // HTTP readers among themselves
  std::mutex write_mutex_;  // HTTP producers among themselves
  std::uint32_t next_seq_ = 0;
};

}  // namespace snake3::app
