#pragma once
// The operator console's API without the sockets (docs/console.md): the request rules (body
// size, JSON, fields, types), the token check, the JSON of GET /api/state and of a telemetry
// sample, and the planning of a gait change (POST /api/gait) against the limits. Runs on the HTTP
// threads, never in the tick; it allocates freely. Built with SNAKE3_WITH_HTTP (nlohmann-json).
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "console_link.hpp"
#include "snake3/core/result.hpp"
#include "snake3/gait/live_gait.hpp"
#include "snake3/gait/params.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::app {

// Largest request body any endpoint takes (bytes).
inline constexpr std::size_t kMaxBodyBytes = 4096;

// An answer other than 200: the status and the message of {"error": "..."}; a planner refusal
// also carries the violation (joint, limit, value) as fields.
struct ApiError {
  int status = 400;
  std::string message;
  std::optional<gait::Violation> violation;
  [[nodiscard]] std::string json() const;
};

// What the HTTP side knows of the run besides the snapshots, fixed at start.
struct ConsoleSetup {
  gait::RobotParams robot;
  gait::ContactParams contact;
  gait::Limits limits;
  gait::RunSpan span;   // as the run's own check (its cut and stop ramp)
  double ramp_s = 2.0;  // gait.ramp: a change blends over it
  double lead_s = 0.1;  // a change starts this long after the latest tick's time
  bool wait_for_start = false;
  std::string token;                           // Authorization: Bearer <token>
  double stream_hz = 25.0;                     // GET /api/telemetry
  std::vector<std::string> telemetry_columns;  // as the CSV header (t, goal1, ..., com_z_m)
  std::vector<std::string> extra_columns;      // the backend's (com_x_m, com_z_m) or none
  std::string robot_name;
};

// POST /api/gait's body: any of alpha (rad), kn, wave_speed (m/s, > 0), direction.
struct GaitRequest {
  std::optional<double> alpha_rad;
  std::optional<double> kn;
  std::optional<double> wave_speed_mps;
  std::optional<int> direction;  // +1 head_first, -1 tail_first
};

// The body rules: at most kMaxBodyBytes, a JSON object, only the known fields, numbers finite
// and > 0, direction head_first | tail_first, at least one field. 413 or 400 otherwise.
[[nodiscard]] Result<GaitRequest, ApiError> parse_gait_request(std::string_view body);
// The control endpoints without fields (stop, relax, start): an empty body or {}.
[[nodiscard]] std::optional<ApiError> check_empty_request(std::string_view body);

// "Bearer <token>" against the token, in time independent of where they differ.
[[nodiscard]] bool token_ok(std::string_view authorization, std::string_view token);

// Plans a change: the new steady gait through gait::check() (the run's span) and the blend from
// the gait in use through gait::check_blend(), starting lead_s after the latest snapshot's time.
// `latest` gives a fresh snapshot (the steady check takes a while). 409 when the gait cannot
// change now (not running the gait, stopping, a blend under way, the paper profile), 422 with
// the planner's words ("joint 4 bends 72.0° at t = ...") when refused. On success the command
// for the loop.
[[nodiscard]] Result<ConsoleCommand, ApiError> plan_gait_change(
    const ConsoleSetup& setup, const GaitRequest& request,
    const std::function<ConsoleSnapshot()>& latest);

// GET /api/state's object.
[[nodiscard]] std::string state_json(const ConsoleSetup& setup, const ConsoleSnapshot& s);
// One telemetry sample: the fields of a telemetry row named as in the CSV header (null for a
// servo not read that tick).
[[nodiscard]] std::string telemetry_json(const ConsoleSetup& setup, const ConsoleSnapshot& s);

// 128 random bits as 32 hex digits (from /dev/urandom); empty if it cannot be read.
[[nodiscard]] std::string random_token();

}  // namespace snake3::app
