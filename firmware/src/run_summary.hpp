#pragma once
// The run summary `snake3 run` prints on stdout at the end (issue 5, "Main job"): duration,
// ticks, achieved loop rate against the target, worst lateness, per-joint peak commanded angle,
// peak predicted torque and peak measured load, packets, timeouts, checksum errors, bus time
// per tick against the period, and where the telemetry went.
#include <string>
#include <vector>

#include "runtime.hpp"

namespace snake3::app {

[[nodiscard]] std::string format_summary(const RunSummary& s, const std::vector<JointMap>& joints,
                                         const std::string& title);

}  // namespace snake3::app
