#pragma once
// sim.backend: physics in `snake3 run --sim`: the body's centre of mass as telemetry
// columns, and the travel line of the run summary. Both are empty on the simple backend, on a
// port, and in a build without MuJoCo.
#include <string>

#include "connection.hpp"
#include "telemetry.hpp"

namespace snake3::app {

// The telemetry columns com_x_m,com_z_m: the body's CoM in the physics world at the end of each
// tick's bus transactions (m; x forward, so head-first progress is +x; z up from the floor).
// The sampler neither allocates nor throws (MuJoCo's kinematics on its own buffers).
[[nodiscard]] TelemetryExtra physics_telemetry(Connection& conn);

// "physics: CoM travelled 61.3 mm head first in 7.32 s simulated (mean 8.4 mm/s)\n", or "".
[[nodiscard]] std::string physics_summary(Connection& conn);

}  // namespace snake3::app
