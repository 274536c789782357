#pragma once
// What the runtime does once the loop is over: the fault in words (servo, fault, time) and the
// policy that leaves the robot safe - hold (the healthy servos keep the last pose with torque
// on, a faulted servo is relaxed) or relax (torque off on all). Runs after the tick, so it may
// allocate and log.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "run/fault_monitor.hpp"
#include "snake3/config/config.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/joint_map.hpp"

namespace snake3::app {

// The limits a fault's text names.
struct FaultContext {
  std::span<const dxl::JointMap> joints;
  int missed_deadline_budget = 0;
  double max_torque_nm = 0;
  double overload_time_s = 0;
  double max_tracking_error_deg = 0;
  double tracking_fault_s = 0;
  double max_stall_s = 0;
  double max_joint_speed_dps = 0;
  std::string port_error;       // the port's last error, for a bus fault of the port (kPort)
  std::string echo_error;       // what the failed echo check heard, for a collision
  std::string telemetry_error;  // what failed, for a telemetry fault
};

// What a failed echo check heard, in words: "12 of 48 bytes of the SYNC_WRITE's echo heard
// back by its deadline, 980 us after the send (a late echo: every byte heard matched)" or
// "byte 5 of 8 of the PING's echo heard back as 0x03 where 0x02 was sent".
[[nodiscard]] std::string describe_echo_fault(const dxl::EchoFault& e);

// "servo 3 (joint 3): no reply: 3 consecutive missing replies at t = 3.105 s".
[[nodiscard]] std::string describe_fault(const Fault& f, const FaultContext& ctx);

struct PolicyInput {
  config::OnFault policy = config::OnFault::kHold;
  bool fault = false;  // a fault ended the loop (hold then relaxes the faulted servos)
  std::span<const dxl::JointMap> joints;
  const FaultMonitor* monitor = nullptr;
  std::span<const std::uint16_t> hold_units;  // last goals sent; empty: none sent yet
  double hold_speed_radps = 0;
};

// Applies the policy on the bus and logs what it did.
void apply_policy(dxl::Bus& bus, const PolicyInput& in);

}  // namespace snake3::app
