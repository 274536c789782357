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

#include "run/console_link.hpp"
#include "snake3/core/result.hpp"
#include "snake3/gait/crossing_schedule.hpp"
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

// POST /api/gait's body: any of alpha (rad), kn, wave_speed (m/s, > 0), direction.
struct GaitRequest {
  std::optional<double> alpha_rad;
  std::optional<double> kn;
  std::optional<double> wave_speed_mps;
  std::optional<int> direction;  // +1 head_first, -1 tail_first
};

struct ConsoleSetup;
// Plans a gait change (plan_gait_change below; a test injects one that never returns).
using GaitPlanner = std::function<Result<ConsoleCommand, ApiError>(
    const ConsoleSetup&, const GaitRequest&, const std::function<ConsoleSnapshot()>&)>;

// The page's ranges for the gait fields, from the configuration's limits (GET /api/state's
// "ranges"): alpha up to half the joint range, K_n up to half the links (one wave per two
// links), the wave speed up to twice the one at which the configured alpha and K_n turn the
// joints at limits.max_joint_speed_dps (and never below twice the configured speed).
struct GaitRanges {
  double alpha_max_rad = 0;
  double kn_max = 0;
  double wave_speed_max_mps = 0;
};
[[nodiscard]] GaitRanges gait_ranges(const gait::RobotParams& robot, const gait::GaitParams& gait,
                                     const gait::Limits& limits);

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
  GaitRanges ranges;
  std::string run_id;  // this run's (the server makes one when empty)
  // The configuration's `terrain:` (GET /api/state's "terrain"): metres from the head tip's
  // start. (Not gait::Terrain: its header brings Eigen, whose parameter names clash with
  // <resolv.h>'s macros where httplib is included first.)
  struct TerrainFeature {
    bool gap = true;
    double at_m = 0;
    double size_m = 0;  // gap: width; step: height (+ up, - down)
  };
  std::vector<TerrainFeature> terrain;
  GaitPlanner planner;  // empty: plan_gait_change
  // The crossing the loop runs (crossing: of the configuration); empty without crossing.stride,
  // when a cross_gap / climb_step is planned but cannot be placed (501).
  std::optional<gait::CrossingRunOptions> crossing;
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

// POST /api/maneuver's body (docs/terrain.md): {"kind": "lift_head", "links": N} (optional
// "angle_deg"), {"kind": "lower_head"}, {"kind": "cross_gap", "ahead_m": D, "width_m": W},
// {"kind": "climb_step", "ahead_m": D, "height_m": H} (H != 0: + up, - down).
struct ManeuverRequest {
  enum class Kind { kLiftHead, kLowerHead, kCrossGap, kClimbStep };
  Kind kind = Kind::kLiftHead;
  int links = 0;
  double angle_deg = 30;
  double ahead_m = 0, width_m = 0, height_m = 0;
};
[[nodiscard]] Result<ManeuverRequest, ApiError> parse_maneuver_request(std::string_view body);

// Plans a maneuver. lift_head / lower_head like a gait change: the held pose through
// check_head_lift() and the blend over setup.ramp_s through check_lift_blend() on a copy of the
// loop's gait, starting lead_s after the latest snapshot; 409 when it cannot start now (not
// running the gait, stopping, a lift under way or already lifted / not lifted), 422 naming the
// limit and the most links this body lifts. cross_gap / climb_step: the crossing planner on a
// terrain of that one feature (422 naming the limit and the widest gap / tallest step), then the
// crossing the loop will run: the feature ahead_m ahead of the head's present estimated position
// (the odometry of crossing.stride), scheduled on a copy of the loop's gait from lead_s after the
// latest snapshot and checked (422 naming the limit, or the nearest ahead_m the blends have time
// for); 409 when it cannot start now; 501 without crossing.stride (the loop cannot place it). On
// success the loop's command.
[[nodiscard]] Result<ConsoleCommand, ApiError> plan_maneuver(
    const ConsoleSetup& setup, const ManeuverRequest& request,
    const std::function<ConsoleSnapshot()>& latest);

// GET /api/state's object.
[[nodiscard]] std::string state_json(const ConsoleSetup& setup, const ConsoleSnapshot& s);
// One telemetry sample: the fields of a telemetry row named as in the CSV header (null for a
// servo not read that tick).
[[nodiscard]] std::string telemetry_json(const ConsoleSetup& setup, const ConsoleSnapshot& s);

// 128 random bits as 32 hex digits (from /dev/urandom); empty if it cannot be read.
[[nodiscard]] std::string random_token();

}  // namespace snake3::app
