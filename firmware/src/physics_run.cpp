#include "physics_run.hpp"

#include <fmt/format.h>

#include <cmath>

#if defined(SNAKE3_HAVE_PHYSICS)
#include "snake3/physics/physics_load_model.hpp"
#endif

namespace snake3::app {

TelemetryExtra physics_telemetry([[maybe_unused]] Connection& conn) {
  TelemetryExtra e;
#if defined(SNAKE3_HAVE_PHYSICS)
  sim::physics::PhysicsLoadModel* p = conn.physics();
  if (p == nullptr) return e;
  e.columns = {"com_x_m", "com_z_m"};
  e.sample = [p](std::span<double> out) {
    const sim::physics::Vec3 c = p->com();
    out[0] = c.x;
    out[1] = c.z;
  };
#endif
  return e;
}

std::string physics_summary([[maybe_unused]] Connection& conn) {
#if defined(SNAKE3_HAVE_PHYSICS)
  sim::physics::PhysicsLoadModel* p = conn.physics();
  if (p == nullptr) return {};
  const sim::physics::Vec3 c = p->com();
  const double travel = c.x - p->start_com().x;
  const double t = p->time_s();
  // +x is head first: the words follow the sign, the distance is a magnitude.
  const char* const way = travel > 0.0 ? "head first" : travel < 0.0 ? "tail first" : "nowhere";
  return fmt::format(
      "physics: CoM travelled {:.1f} mm {} in {:.2f} s simulated (mean {:.1f} mm/s)\n",
      std::fabs(travel) * 1e3, way, t, t > 0 ? std::fabs(travel) / t * 1e3 : 0.0);
#else
  return {};
#endif
}

}  // namespace snake3::app
