#include "run/fault_monitor.hpp"

#include <cmath>

namespace snake3::app {

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kNone:
      return "none";
    case FaultKind::kServoError:
      return "servo error";
    case FaultKind::kNoReply:
      return "no reply";
    case FaultKind::kBusError:
      return "bus error";
    case FaultKind::kDeadlines:
      return "missed-deadline budget exceeded";
    case FaultKind::kOverload:
      return "measured overload";
    case FaultKind::kGoalOutOfRange:
      return "goal outside the joint range (internal)";
    case FaultKind::kTracking:
      return "tracking error";
    case FaultKind::kTorqueOff:
      return "torque found off";
    case FaultKind::kTelemetry:
      return "telemetry write failed";
    case FaultKind::kStall:
      return "loop stalled";
    case FaultKind::kGoalTooFast:
      return "goal faster than the joint speed limit (internal)";
    case FaultKind::kUnsupervised:
      return "not supervised";
  }
  return "unknown";
}

void FaultMonitor::on_stall(double gap_s, double t_s) {
  if (tripped()) return;
  trip(FaultKind::kStall, -1, t_s);
  fault_.value = gap_s;
}

void FaultMonitor::on_goal_too_fast(int joint, double step_rad, double t_s) {
  if (tripped()) return;
  trip(FaultKind::kGoalTooFast, joint, t_s);
  fault_.value = step_rad;
}

void FaultMonitor::trip(FaultKind k, int joint, double t_s) {
  if (tripped()) return;  // the first fault is the one reported
  fault_.kind = k;
  fault_.joint = joint < 0 ? 0 : joint + 1;
  fault_.id = joint < 0 ? -1 : cfg_.ids[static_cast<std::size_t>(joint)];
  fault_.t_s = t_s;
}

void FaultMonitor::on_reply(int joint, std::uint8_t error_bits, double load_nm, double t_s) {
  const auto j = static_cast<std::size_t>(joint);
  missing_run_[j] = 0;
  bits_seen_[j] = static_cast<std::uint8_t>(bits_seen_[j] | error_bits);
  if ((error_bits & kFaultErrorMask) != 0) {
    trip(FaultKind::kServoError, joint, t_s);
    if (fault_.joint == joint + 1 && fault_.kind == FaultKind::kServoError) {
      fault_.error_bits = error_bits;
    }
  } else if (error_bits != 0) {
    ++other_bits_total_;
  }
  if (std::fabs(load_nm) > cfg_.load_limit_nm) {
    if (!over_[j]) {
      over_[j] = true;
      over_since_s_[j] = t_s;
    } else if (t_s - over_since_s_[j] > cfg_.overload_time_s) {
      trip(FaultKind::kOverload, joint, t_s);
      if (fault_.kind == FaultKind::kOverload && fault_.joint == joint + 1) {
        fault_.value = load_nm;
      }
    }
  } else {
    over_[j] = false;
  }
}

void FaultMonitor::on_missing(int joint, double t_s) {
  const auto j = static_cast<std::size_t>(joint);
  ++missing_total_;
  if (++missing_run_[j] >= kMissingRepliesLimit) {
    trip(FaultKind::kNoReply, joint, t_s);
    if (fault_.kind == FaultKind::kNoReply && fault_.joint == joint + 1) {
      fault_.value = missing_run_[j];
    }
  }
}

void FaultMonitor::on_bus_error(int code, double t_s) {
  trip(FaultKind::kBusError, -1, t_s);
  if (fault_.kind == FaultKind::kBusError) fault_.code = code;
}

void FaultMonitor::on_deadlines_exceeded(int consecutive, double t_s) {
  trip(FaultKind::kDeadlines, -1, t_s);
  if (fault_.kind == FaultKind::kDeadlines) fault_.value = consecutive;
}

void FaultMonitor::on_goal_out_of_range(int joint, double goal_rad, double t_s) {
  trip(FaultKind::kGoalOutOfRange, joint, t_s);
  if (fault_.kind == FaultKind::kGoalOutOfRange && fault_.joint == joint + 1) {
    fault_.value = goal_rad;
  }
}

void FaultMonitor::on_tracking(int joint, double excess_rad, double t_s) {
  const auto j = static_cast<std::size_t>(joint);
  if (!(excess_rad > cfg_.tracking_limit_rad)) {  // NaN counts as off track
    if (!std::isnan(excess_rad)) {
      off_track_[j] = false;
      return;
    }
  }
  if (!off_track_[j]) {
    off_track_[j] = true;
    off_track_since_s_[j] = t_s;
  } else if (t_s - off_track_since_s_[j] > cfg_.tracking_time_s) {
    trip(FaultKind::kTracking, joint, t_s);
    if (fault_.kind == FaultKind::kTracking && fault_.joint == joint + 1) {
      fault_.value = excess_rad;
    }
  }
}

void FaultMonitor::on_torque_enable(int joint, bool on, double t_s) {
  if (!on) trip(FaultKind::kTorqueOff, joint, t_s);
}

void FaultMonitor::set_supervision_bounds(double feedback_s, double torque_s) {
  bound_s_[static_cast<int>(ReadKind::kFeedback)] = feedback_s;
  bound_s_[static_cast<int>(ReadKind::kTorqueEnable)] = torque_s;
}

void FaultMonitor::on_read(int joint, ReadKind kind, double t_s) {
  last_read_s_[static_cast<std::size_t>(kind)][static_cast<std::size_t>(joint)] = t_s;
}

void FaultMonitor::check_supervision(double t_s) {
  if (!supervising_) {
    for (auto& k : last_read_s_) k.fill(t_s);
    supervising_ = true;
    return;
  }
  for (std::size_t kind = 0; kind < last_read_s_.size(); ++kind) {
    const double bound = bound_s_[kind];
    if (!(bound > 0)) continue;
    for (int j = 0; j < cfg_.joints && j < kMonitorMaxJoints; ++j) {
      const double since = t_s - last_read_s_[kind][static_cast<std::size_t>(j)];
      if (since > bound) {
        trip(FaultKind::kUnsupervised, j, t_s);
        if (fault_.kind == FaultKind::kUnsupervised && fault_.joint == j + 1) {
          fault_.code = static_cast<int>(kind);
          fault_.value = since;
          fault_.bound_s = bound;
        }
        return;
      }
    }
  }
}

bool FaultMonitor::joint_faulted(int joint) const {
  if (!tripped() || fault_.joint == 0) return false;
  if (fault_.joint == joint + 1) return true;
  // Any servo that reported an alarm bit has cut (or should cut) its own torque.
  return (bits_seen_[static_cast<std::size_t>(joint)] & kFaultErrorMask) != 0;
}

}  // namespace snake3::app
