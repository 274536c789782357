// The operator console's end of the tick (docs/console.md): at its start the tick pops the
// commands the HTTP side queued (stop, relax, start, a planned gait change) and answers each in
// the snapshot's acks; at its end it writes the state into the triple buffer's free slot and
// publishes it. Neither waits, allocates, throws or logs: the ring and the buffer are fixed
// storage and their atomics are 32-bit.
#include <algorithm>
#include <cstring>

#include "run/runtime.hpp"

namespace snake3::app {
namespace {

double micros(hal::Nanos d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

}  // namespace

const char* to_string(RunState s) {
  switch (s) {
    case RunState::kStartup:
      return "startup";
    case RunState::kApproach:
      return "approach";
    case RunState::kGait:
      return "gait";
    case RunState::kStopping:
      return "stopping";
    case RunState::kHolding:
      return "holding";
    case RunState::kRelaxed:
      return "relaxed";
    case RunState::kFault:
      return "fault";
    case RunState::kDone:
      return "done";
  }
  return "done";
}

void Robot::take_console_commands(const TickTiming& timing) {
  ConsoleCommand c;
  while (opt_.console->pop_command(c)) {
    CommandResult r = CommandResult::kApplied;
    switch (c.kind) {
      case ConsoleCommand::Kind::kStop:
        if (!stop_requested_) {
          console_stop_ = true;
          console_from_ = c.from;
        }
        stop_requested_ = true;
        break;
      case ConsoleCommand::Kind::kRelax:
        if (!relax_requested_) console_from_ = c.from;
        relax_requested_ = true;
        break;
      case ConsoleCommand::Kind::kStart:
        if (phase_ == Phase::kWaiting && !stop_requested_) {
          start_approach(timing.scheduled);
          phase_ = Phase::kApproach;
          last_t_s_ = std::chrono::duration<double>(timing.scheduled - gait_t0_).count();
        } else {
          r = CommandResult::kConflict;
        }
        break;
      case ConsoleCommand::Kind::kGait:
        // The planner checked this change on a copy of live_ with base_changes changes; it
        // stands only if nothing changed since and its start is still ahead.
        if (phase_ != Phase::kGait || stop_requested_ || live_.changes() != c.base_changes) {
          r = CommandResult::kConflict;
        } else if (c.t0_s < last_t_s_) {
          r = CommandResult::kTooLate;
        } else if (live_.retarget(c.t0_s, c.to, c.ramp_s) != gait::RetargetRefusal::kNone) {
          r = CommandResult::kConflict;
        }
        break;
      case ConsoleCommand::Kind::kLiftHead:
      case ConsoleCommand::Kind::kLowerHead:
        // Planned on a copy of live_ with base_lifts lifts: stands if none was made since.
        if (phase_ != Phase::kGait || stop_requested_ || live_.lifts() != c.base_lifts) {
          r = CommandResult::kConflict;
        } else if (c.t0_s < last_t_s_) {
          r = CommandResult::kTooLate;
        } else if ((c.kind == ConsoleCommand::Kind::kLiftHead
                        ? start_lift(c.t0_s, c.links, c.angle_rad, c.ramp_s, "console", -1)
                        : start_lowering(c.t0_s, c.ramp_s)) != gait::RetargetRefusal::kNone) {
          r = CommandResult::kConflict;
        }
        break;
      case ConsoleCommand::Kind::kCross:
        // Planned on a copy of live_: stands if no change, lift or crossing was made since.
        if (phase_ != Phase::kGait || stop_requested_ || live_.changes() != c.base_changes ||
            live_.lifts() != c.base_lifts || live_.crossings() != c.base_crossings) {
          r = CommandResult::kConflict;
        } else if (c.t0_s < last_t_s_) {
          r = CommandResult::kTooLate;
        } else if (live_.cross(c.schedule) != gait::RetargetRefusal::kNone) {
          r = CommandResult::kConflict;
        }
        break;
    }
    console_acks_[c.seq % kConsoleQueueSlots] = CommandAck{c.seq, r};
  }
}

void Robot::publish_console(const TickTiming& timing, hal::Nanos busy) {
  // Rate and worst lateness over the last whole second of the schedule.
  ++console_window_ticks_;
  console_window_late_ = std::max(console_window_late_, timing.late);
  const hal::Nanos window = timing.scheduled - console_window_start_;
  if (window >= std::chrono::seconds(1)) {
    console_rate_hz_ =
        static_cast<double>(console_window_ticks_) / std::chrono::duration<double>(window).count();
    console_worst_late_us_ = micros(console_window_late_);
    console_window_ticks_ = 0;
    console_window_late_ = hal::Nanos{0};
    console_window_start_ = timing.scheduled;
  }

  ConsoleSnapshot& s = opt_.console->write_slot();
  s.tick = static_cast<std::uint32_t>(sched_.ticks());
  switch (phase_) {
    case Phase::kWaiting:
      s.state = RunState::kStartup;
      break;
    case Phase::kApproach:
      s.state = RunState::kApproach;
      break;
    case Phase::kGait:
      s.state = RunState::kGait;
      break;
    case Phase::kStopping:
      s.state = RunState::kStopping;
      break;
    case Phase::kDone:
      s.state = RunState::kDone;
      break;
    case Phase::kFault:
      s.state = RunState::kFault;
      break;
  }
  if (monitor_.tripped()) s.state = RunState::kFault;
  s.waiting_for_start = phase_ == Phase::kWaiting;
  s.t_s = last_t_s_;
  s.params = live_.params_at(std::max(last_t_s_, 0.0));
  s.blending = live_.blending(last_t_s_);
  s.rate_hz = console_rate_hz_;
  s.worst_late_us = console_worst_late_us_;
  s.tick_us = micros(busy);
  s.late_us = micros(timing.late);
  s.bus = bus_.stats();
  s.missing_replies = monitor_.missing_total();
  s.joints = n_;
  for (int j = 0; j < n_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    JointState& js = s.joint[k];
    js.id = joints_[k].id;
    js.goal_rad = goal_rad_[k];
    js.have_feedback = row_.have_feedback[k];
    if (js.have_feedback) {
      // A servo not read this tick keeps its last reading (round-robin feedback).
      js.pos_rad = row_.pos_rad[k];
      js.speed_radps = row_.speed_radps[k];
      js.load_nm = row_.load_nm[k];
      js.err = row_.err[k];
      js.read_once = true;
    }
  }
  s.extra_columns = static_cast<int>(extra_columns_);
  s.extra = row_.extra;
  if (!console_extra_started_ && extra_columns_ > 0 && phase_ != Phase::kWaiting) {
    console_extra_start_ = row_.extra;
    console_extra_started_ = true;
  }
  s.have_extra_start = console_extra_started_;
  s.extra_start = console_extra_start_;
  const Fault& f = monitor_.fault();
  s.fault_kind = f.kind;
  s.fault_joint = f.joint;
  s.fault_t_s = f.t_s;
  s.fault_text[0] = '\0';
  s.gait = live_;
  s.acks = console_acks_;
  s.final = false;
  opt_.console->publish();
}

void Robot::publish_final() {
  // After the policy (outside the tick): the state the robot was left in, the fault in words.
  ConsoleSnapshot& s = opt_.console->write_slot();
  // The write slot holds a snapshot two publications old; start from the loop's last state.
  s = opt_.console->latest();
  if (monitor_.tripped()) {
    s.state = RunState::kFault;
  } else if (relax_requested_ || cfg_.loop.on_fault == config::OnFault::kRelax) {
    s.state = RunState::kRelaxed;
  } else if (stop_requested_ || phase_ == Phase::kDone) {
    s.state = RunState::kHolding;
  } else {
    s.state = RunState::kDone;
  }
  if (!loop_begun_) s.state = RunState::kDone;
  s.waiting_for_start = false;
  const Fault& f = monitor_.fault();
  s.fault_kind = f.kind;
  s.fault_joint = f.joint;
  s.fault_t_s = f.t_s;
  const std::size_t n = std::min(summary_.fault_text.size(), kFaultTextChars - 1);
  std::memcpy(s.fault_text.data(), summary_.fault_text.data(), n);
  s.fault_text[n] = '\0';
  s.bus = bus_.stats();
  s.acks = console_acks_;
  s.final = true;
  opt_.console->publish();
}

}  // namespace snake3::app
