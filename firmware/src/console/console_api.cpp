#include "console/console_api.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>

#include "run/signals.hpp"
#include "snake3/config/maneuver_plan.hpp"
#include "snake3/config/plan_advice.hpp"
#include "snake3/config/terrain_plan.hpp"
#include "snake3/gait/crossing.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::app {
namespace {

using json = nlohmann::ordered_json;

const char* json_type(const json& v) {
  return v.type_name();
}

// A number, or null for NaN/infinity (JSON has neither).
json num(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

const char* direction_name(double wave_speed) {
  return wave_speed < 0 ? "tail_first" : "head_first";
}

const char* kind_name(gait::Violation::Kind k) {
  switch (k) {
    case gait::Violation::Kind::kJointRange:
      return "joint_range";
    case gait::Violation::Kind::kJointSpeed:
      return "joint_speed";
    case gait::Violation::Kind::kJointTorque:
      return "joint_torque";
    case gait::Violation::Kind::kStability:
      return "stability";
    case gait::Violation::Kind::kUnchecked:
      return "unchecked";
  }
  return "?";
}

ApiError error(int status, std::string message) {
  return ApiError{status, std::move(message), std::nullopt};
}

// The JSON object of a body, or the 413/400 it gets.
Result<json, ApiError> parse_object(std::string_view body) {
  if (body.size() > kMaxBodyBytes) {
    return fail(error(413, "the body is " + std::to_string(body.size()) + " bytes, more than " +
                               std::to_string(kMaxBodyBytes)));
  }
  json v = json::parse(body.begin(), body.end(), nullptr, /*allow_exceptions=*/false);
  if (v.is_discarded()) return fail(error(400, "the body is not JSON"));
  if (!v.is_object()) {
    return fail(error(400, std::string("expected a JSON object, got ") + json_type(v)));
  }
  return v;
}

}  // namespace

GaitRanges gait_ranges(const gait::RobotParams& robot, const gait::GaitParams& gait,
                       const gait::Limits& limits) {
  constexpr double kPi = 3.14159265358979323846;
  GaitRanges r;
  r.alpha_max_rad = limits.joint_range_deg / 2 * kPi / 180;
  r.kn_max = std::max(1, robot.links) / 2.0;
  const double body = gait.body_length_m > 0 ? gait.body_length_m : robot.total_length_m();
  const double link = robot.links > 0 ? body / robot.links : body;
  const double c = body > 0 ? 2 * kPi * gait.kn / body : 0;
  // The steady serpenoid's joint swing is 2 alpha |sin(c l / 2)|, turning at c * s-dot rad/s.
  const double swing = 2 * gait.alpha_rad * std::abs(std::sin(c * link / 2));
  const double omega = limits.max_joint_speed_dps * kPi / 180;
  const double at_limit = c > 0 && swing > 0 ? omega / (c * swing) : 0;
  r.wave_speed_max_mps = std::max(2 * at_limit, 2 * std::abs(gait.wave_speed_mps));
  if (!(r.wave_speed_max_mps > 0) || !std::isfinite(r.wave_speed_max_mps)) {
    r.wave_speed_max_mps = 1.0;
  }
  return r;
}

std::string ApiError::json() const {
  nlohmann::ordered_json j{{"error", message}};
  if (violation) {
    j["kind"] = kind_name(violation->kind);
    j["joint"] = violation->joint;
    j["t"] = num(violation->t_s);
    j["value"] = num(violation->value);
    j["limit"] = num(violation->limit);
  }
  return j.dump();
}

Result<GaitRequest, ApiError> parse_gait_request(std::string_view body) {
  auto obj = parse_object(body);
  if (!obj) return fail(obj.error());
  GaitRequest r;
  if (obj->empty()) {
    return fail(error(400, "nothing to change: give any of alpha, kn, wave_speed, direction"));
  }
  for (auto it = obj->begin(); it != obj->end(); ++it) {
    const std::string& key = it.key();
    const json& v = it.value();
    if (key == "direction") {
      if (!v.is_string()) {
        return fail(error(400, std::string("direction: expected \"head_first\" or "
                                           "\"tail_first\", got ") +
                                   json_type(v)));
      }
      const auto& d = v.get_ref<const std::string&>();
      if (d == "head_first") {
        r.direction = 1;
      } else if (d == "tail_first") {
        r.direction = -1;
      } else {
        return fail(
            error(400, "direction: expected \"head_first\" or \"tail_first\", got \"" + d + "\""));
      }
      continue;
    }
    std::optional<double>* field = key == "alpha"        ? &r.alpha_rad
                                   : key == "kn"         ? &r.kn
                                   : key == "wave_speed" ? &r.wave_speed_mps
                                                         : nullptr;
    if (field == nullptr) {
      return fail(error(400, "unknown field '" + key + "' (alpha, kn, wave_speed, direction)"));
    }
    if (!v.is_number()) {
      return fail(error(400, key + ": expected a number, got " + json_type(v)));
    }
    const double x = v.get<double>();
    if (!std::isfinite(x)) return fail(error(400, key + ": must be a finite number"));
    if (!(x > 0)) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%g", x);
      return fail(error(400, key + ": must be > 0, got " + buf +
                                 (key == "wave_speed" ? " (the sign is direction's)" : "")));
    }
    *field = x;
  }
  return r;
}

std::optional<ApiError> check_empty_request(std::string_view body) {
  bool blank = true;
  for (const char c : body) blank = blank && (c == ' ' || c == '\n' || c == '\r' || c == '\t');
  if (blank) return std::nullopt;
  auto obj = parse_object(body);
  if (!obj) return obj.error();
  if (!obj->empty()) {
    return error(400, "unknown field '" + obj->begin().key() + "' (this request takes none)");
  }
  return std::nullopt;
}

bool token_ok(std::string_view authorization, std::string_view token) {
  constexpr std::string_view kBearer = "Bearer ";
  if (token.empty() || authorization.size() != kBearer.size() + token.size()) return false;
  if (authorization.substr(0, kBearer.size()) != kBearer) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < token.size(); ++i) {
    diff |= static_cast<unsigned>(static_cast<unsigned char>(authorization[kBearer.size() + i]) ^
                                  static_cast<unsigned char>(token[i]));
  }
  return diff == 0;
}

Result<ConsoleCommand, ApiError> plan_gait_change(const ConsoleSetup& setup,
                                                  const GaitRequest& request,
                                                  const std::function<ConsoleSnapshot()>& latest) {
  ConsoleSnapshot snap = latest();
  const auto can_change = [&](const ConsoleSnapshot& s) -> std::optional<ApiError> {
    if (s.state != RunState::kGait) {
      return error(409, std::string("the gait can change only while it runs (state: ") +
                            to_string(s.state) + ")");
    }
    if (s.gait.base().gait().profile != gait::Profile::kContinuous) {
      return error(409,
                   "gait.profile paper drives the wave by eq. 49: its parameters cannot change "
                   "at run time (use profile: continuous)");
    }
    if (s.blending) {
      char buf[96];
      std::snprintf(buf, sizeof buf,
                    "a change is blending until the run's t = %.2f s; try again then",
                    s.gait.blend_end_s());
      return error(409, buf);
    }
    return std::nullopt;
  };
  if (auto e = can_change(snap)) return fail(*e);

  const gait::LiveParams from = snap.gait.target();
  gait::LiveParams to = from;
  if (request.alpha_rad) to.alpha_rad = *request.alpha_rad;
  if (request.kn) to.kn = *request.kn;
  const int dir = request.direction.value_or(from.wave_speed_mps < 0 ? -1 : 1);
  to.wave_speed_mps = request.wave_speed_mps.value_or(std::abs(from.wave_speed_mps)) * dir;

  // The new steady gait, as `snake3 plan` and the run's own start-up check it.
  const gait::GaitParams steady = snap.gait.steady_gait(to);
  // The ranges of a real snake first (named by key): they also bound the check's time.
  if (auto e = gait::validate_ranges(setup.robot, steady)) return fail(error(422, *e));
  // Bounded by the ranges and the planner's own sample bounds; a stop signal (the run ending)
  // cuts it short too.
  const gait::Check c = gait::check(setup.robot, steady, setup.contact, setup.limits, setup.span,
                                    [] { return stop_requests() > 0; });
  if (c.cancelled) return fail(error(503, "the run is stopping: the change was not planned"));
  if (c.violation) {
    char when[128];
    std::snprintf(when, sizeof when,
                  " (t is the time in the new gait as the planner checks it from its start; "
                  "the run is at t = %.2f s)",
                  snap.t_s);
    return fail(ApiError{422, config::describe(*c.violation) + when, c.violation});
  }

  // The blend from the gait in use, from a snapshot taken after the (slow) steady check.
  snap = latest();
  if (auto e = can_change(snap)) return fail(*e);
  const gait::LiveParams now = snap.gait.target();
  if (now.alpha_rad != from.alpha_rad || now.kn != from.kn ||
      now.wave_speed_mps != from.wave_speed_mps) {
    return fail(error(409, "the gait changed while this change was planned; try again"));
  }
  gait::LiveGait planned = snap.gait;
  const double t0 = std::max(snap.t_s, 0.0) + setup.lead_s;
  if (planned.retarget(t0, to, setup.ramp_s) != gait::RetargetRefusal::kNone) {
    return fail(error(409, "the gait cannot change now (a stop or another change)"));
  }
  if (auto v = gait::check_blend(planned, setup.limits)) {
    std::string text = config::describe(*v);
    text = text.substr(0, text.find("; "));
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "; during the %.2f s blend (gait.ramp) to the new parameters: lengthen "
                  "gait.ramp or change less at once",
                  setup.ramp_s);
    return fail(ApiError{422, text + buf, v});
  }
  ConsoleCommand cmd;
  cmd.kind = ConsoleCommand::Kind::kGait;
  cmd.t0_s = t0;
  cmd.ramp_s = setup.ramp_s;
  cmd.to = to;
  cmd.base_changes = snap.gait.changes();
  return cmd;
}

Result<ManeuverRequest, ApiError> parse_maneuver_request(std::string_view body) {
  auto obj = parse_object(body);
  if (!obj) return fail(obj.error());
  const auto kind_it = obj->find("kind");
  if (kind_it == obj->end() || !kind_it->is_string()) {
    return fail(error(400,
                      "kind: expected \"lift_head\", \"lower_head\", \"cross_gap\" or "
                      "\"climb_step\""));
  }
  const auto& kind = kind_it->get_ref<const std::string&>();
  ManeuverRequest r;
  std::vector<std::string> fields;
  if (kind == "lift_head") {
    r.kind = ManeuverRequest::Kind::kLiftHead;
    fields = {"links", "angle_deg"};
  } else if (kind == "lower_head") {
    r.kind = ManeuverRequest::Kind::kLowerHead;
  } else if (kind == "cross_gap") {
    r.kind = ManeuverRequest::Kind::kCrossGap;
    fields = {"ahead_m", "width_m"};
  } else if (kind == "climb_step") {
    r.kind = ManeuverRequest::Kind::kClimbStep;
    fields = {"ahead_m", "height_m"};
  } else {
    return fail(error(400,
                      "kind: expected \"lift_head\", \"lower_head\", \"cross_gap\" or "
                      "\"climb_step\", got \"" +
                          kind + "\""));
  }
  for (auto it = obj->begin(); it != obj->end(); ++it) {
    const std::string& key = it.key();
    if (key == "kind") continue;
    if (std::find(fields.begin(), fields.end(), key) == fields.end()) {
      std::string known;
      for (const auto& f : fields) known += (known.empty() ? "" : ", ") + f;
      return fail(error(400, "unknown field '" + key + "' for " + kind + " (" +
                                 (known.empty() ? std::string("none") : known) + ")"));
    }
    const json& v = it.value();
    if (!v.is_number()) return fail(error(400, key + ": expected a number, got " + json_type(v)));
    const double x = v.get<double>();
    if (!std::isfinite(x)) return fail(error(400, key + ": must be a finite number"));
    if (key == "links") {
      if (!v.is_number_integer() || x < 1) {
        return fail(error(400, "links: expected a whole number >= 1"));
      }
      r.links = static_cast<int>(std::min(x, 1000.0));
    } else if (key == "height_m") {
      if (x == 0) return fail(error(400, "height_m: must be != 0 (+ up, - down)"));
      r.height_m = x;
    } else {
      if (!(x > 0)) return fail(error(400, key + ": must be > 0"));
      (key == "angle_deg" ? r.angle_deg : key == "ahead_m" ? r.ahead_m : r.width_m) = x;
    }
  }
  for (const auto& f : fields) {
    if (f != "angle_deg" && !obj->contains(f)) {
      return fail(error(400, kind + " needs " + f));
    }
  }
  return r;
}

Result<ConsoleCommand, ApiError> plan_maneuver(const ConsoleSetup& setup,
                                               const ManeuverRequest& request,
                                               const std::function<ConsoleSnapshot()>& latest) {
  using K = ManeuverRequest::Kind;
  if (request.kind == K::kCrossGap || request.kind == K::kClimbStep) {
    const bool gap = request.kind == K::kCrossGap;
    gait::Terrain t;
    t.features.push_back(
        {gap ? gait::TerrainFeature::Kind::kGap : gait::TerrainFeature::Kind::kStep,
         request.ahead_m, gap ? request.width_m : request.height_m});
    if (auto why = gait::validate(t)) return fail(error(422, *why));
    const gait::CrossingCheck c = gait::check_crossing(setup.robot, setup.contact, setup.limits, t);
    char buf[400];
    if (c.violation) {
      const auto& v = *c.violation;
      const double best = gap ? gait::widest_gap_m(setup.robot, setup.contact, setup.limits)
                              : gait::tallest_step_m(setup.robot, setup.contact, setup.limits,
                                                     request.height_m > 0);
      std::snprintf(
          buf, sizeof buf,
          "%s refused by the planner: phase %s, %s at joint %d (value %.3f, limit "
          "%.3f); the %s this body crosses within the limits is %.3f m",
          gap ? "cross_gap" : "climb_step", std::string(gait::to_string(v.phase)).c_str(),
          kind_name(v.kind), v.joint, v.value, v.limit,
          gap ? "widest gap" : (request.height_m > 0 ? "tallest step up" : "tallest step down"),
          best);
      ApiError e = error(422, buf);
      return fail(e);
    }
    const char* kind = gap ? "cross_gap" : "climb_step";
    if (!setup.crossing) {
      std::snprintf(buf, sizeof buf,
                    "planned feasible (peak %.3f N·m), but crossing.stride is not set: the loop "
                    "cannot tell where the head is (calibrate it: docs/terrain.md)",
                    c.features.empty() ? 0.0 : c.features.front().peak_torque_nm);
      return fail(error(501, buf));
    }
    const ConsoleSnapshot snap = latest();
    if (snap.state != RunState::kGait) {
      return fail(error(409, std::string(kind) + " can start only while the gait runs (state: " +
                                 to_string(snap.state) + ")"));
    }
    const double t_now = std::max(snap.t_s, 0.0);
    const double t0 = t_now + setup.lead_s;
    if (!snap.gait.crossing().empty() && t0 < snap.gait.crossing_end_s()) {
      std::snprintf(buf, sizeof buf, "%s: a crossing is under way until %.2f s", kind,
                    snap.gait.crossing_end_s());
      return fail(error(409, buf));
    }
    if (snap.gait.head_lifted() || t0 < snap.gait.lift_end_s()) {
      return fail(error(409, std::string(kind) + ": the head is lifted (lower it first)"));
    }
    // Where the head is now by the loop's own estimate, and the feature ahead of it.
    const gait::HeadOdometry odo(snap.gait, setup.crossing->stride_m, t_now + 1.0);
    const double head_m = odo.at(t_now);
    gait::Terrain here;
    here.features.push_back({t.features[0].kind, head_m + request.ahead_m, t.features[0].size_m});
    gait::CrossingRunOptions o = *setup.crossing;
    o.earliest_s = t0;
    const config::GaitInputs in{setup.robot, snap.gait.base().gait(), setup.contact, setup.limits};
    const config::CrossingRunPlan cp =
        config::plan_crossing_run(in, o, snap.gait, here, {std::string(kind)});
    if (cp.refusal) {
      std::string msg = *cp.refusal;
      if (cp.schedule.error == gait::ScheduleError::kTooNear) {
        std::snprintf(buf, sizeof buf, " (ahead_m at least %.3f)", cp.schedule.value - head_m);
        msg += buf;
      }
      return fail(error(422, msg));
    }
    ConsoleCommand cmd;
    cmd.kind = ConsoleCommand::Kind::kCross;
    cmd.t0_s = cp.schedule.schedule.begin_s();
    cmd.ramp_s = o.ramp_s;
    cmd.base_changes = snap.gait.changes();
    cmd.base_lifts = snap.gait.lifts();
    cmd.base_crossings = snap.gait.crossings();
    cmd.schedule = cp.schedule.schedule;
    cmd.ahead_m = request.ahead_m;
    cmd.head_m = head_m;
    return cmd;
  }
  const ConsoleSnapshot snap = latest();
  if (snap.state != RunState::kGait) {
    return fail(error(409, std::string("the head can lift only while the gait runs (state: ") +
                               to_string(snap.state) + ")"));
  }
  const double t0 = std::max(snap.t_s, 0.0) + setup.lead_s;
  const double ramp = std::max(setup.ramp_s, 0.5);
  ConsoleCommand cmd;
  cmd.t0_s = t0;
  cmd.ramp_s = ramp;
  cmd.base_lifts = snap.gait.lifts();
  gait::LiveGait planned = snap.gait;
  if (request.kind == K::kLowerHead) {
    const gait::RetargetRefusal r = planned.lower_head(t0, ramp);
    if (r != gait::RetargetRefusal::kNone) return fail(error(409, config::describe(r)));
    if (auto v = gait::check_lift_blend(planned, setup.limits)) {
      return fail(error(422, "lower_head: " + config::describe_blend(*v)));
    }
    cmd.kind = ConsoleCommand::Kind::kLowerHead;
    return cmd;
  }
  const double angle = request.angle_deg * std::numbers::pi / 180.0;
  if (const auto r = snap.gait.can_lift_head(t0, std::max(request.links, 1), angle, ramp);
      r != gait::RetargetRefusal::kNone && r != gait::RetargetRefusal::kBadParams) {
    return fail(error(409, config::describe(r)));
  }
  const config::GaitInputs in{setup.robot, snap.gait.base().gait(), setup.contact, setup.limits};
  const config::LiftPlan lp =
      config::plan_lift(in, snap.gait, t0, request.links, request.angle_deg, ramp);
  if (lp.refusal) return fail(error(422, *lp.refusal));
  cmd.kind = ConsoleCommand::Kind::kLiftHead;
  cmd.links = request.links;
  cmd.angle_rad = angle;
  return cmd;
}

std::string state_json(const ConsoleSetup& setup, const ConsoleSnapshot& s) {
  json j;
  j["state"] = to_string(s.state);
  j["t"] = num(s.t_s);
  const gait::LiveParams p = s.tick > 0 ? s.params : s.gait.target();
  j["alpha"] = num(p.alpha_rad);
  j["kn"] = num(p.kn);
  j["wave_speed"] = num(std::abs(p.wave_speed_mps));
  j["direction"] = direction_name(p.wave_speed_mps);
  j["rate_hz"] = num(s.rate_hz);
  j["worst_late_us"] = num(s.worst_late_us);
  j["bus"] = {
      {"packets_sent", s.bus.packets_sent},
      {"packets_received", s.bus.packets_received},
      {"timeouts", s.bus.timeouts},
      {"checksum_errors", s.bus.checksum_errors},
      {"wrong_ids", s.bus.wrong_ids},
      {"truncated", s.bus.truncated},
      {"collisions", s.bus.collisions},
      {"retries", s.bus.retries},
      {"refused", s.bus.refused},
      {"port_errors", s.bus.port_errors},
      {"missing_replies", s.missing_replies},
  };
  json joints = json::array();
  for (int k = 0; k < s.joints; ++k) {
    const JointState& js = s.joint[static_cast<std::size_t>(k)];
    json o{{"id", js.id}, {"goal", num(js.goal_rad)}};
    if (js.read_once) {
      o["pos"] = num(js.pos_rad);
      o["speed"] = num(js.speed_radps);
      o["load"] = num(js.load_nm);
      o["err"] = js.err;
    } else {
      o["pos"] = o["speed"] = o["load"] = o["err"] = nullptr;
    }
    joints.push_back(std::move(o));
  }
  j["joints"] = std::move(joints);
  if (s.fault_kind != FaultKind::kNone) {
    j["fault"] = {{"joint", s.fault_joint},
                  {"kind", app::to_string(s.fault_kind)},
                  {"text", std::string(s.fault_text.data())},
                  {"t", num(s.fault_t_s)}};
  } else {
    j["fault"] = nullptr;
  }
  for (std::size_t c = 0; c < setup.extra_columns.size() && c < s.extra.size(); ++c) {
    j[setup.extra_columns[c]] =
        static_cast<int>(c) < s.extra_columns ? num(s.extra[c]) : json(nullptr);
  }
  if (s.have_extra_start && !setup.extra_columns.empty()) {
    json start = json::object();
    for (std::size_t c = 0; c < setup.extra_columns.size() && c < s.extra_start.size(); ++c) {
      start[setup.extra_columns[c]] = num(s.extra_start[c]);
    }
    j["start"] = std::move(start);  // the extra columns at the loop's first tick
  }
  // Beyond the contract's fields: what the page needs to draw and to offer.
  j["tick"] = s.tick;
  j["final"] = s.final;
  j["waiting_for_start"] = s.waiting_for_start;
  j["can_start"] = setup.wait_for_start && s.waiting_for_start;
  j["blending"] = s.blending;
  j["tick_us"] = num(s.tick_us);
  j["late_us"] = num(s.late_us);
  j["robot"] = setup.robot_name;
  j["link_length_m"] = setup.robot.link_length_m;
  j["max_torque_nm"] = setup.limits.max_torque_nm;
  j["ramp_s"] = setup.ramp_s;
  // The torque the run enforces (limits.max_torque_nm less limits.torque_margin), the fields'
  // ranges, this run's id and which clock `t` is.
  j["usable_torque_nm"] = setup.limits.usable_torque_nm();
  j["ranges"] = {{"alpha_max", setup.ranges.alpha_max_rad},
                 {"kn_max", setup.ranges.kn_max},
                 {"wave_speed_max", setup.ranges.wave_speed_max_mps}};
  j["run_id"] = setup.run_id;
  // The head lift the loop's gait holds (docs/console.md): "down", "lifting" (its blend from the
  // wave), "lifted" (held) or "lowering" (its blend back), with the links, the angle and the
  // blend's times on the run's clock.
  {
    const gait::LiveGait& g = s.gait;
    const bool up = g.head_lifted();
    const bool in_blend = g.lifts() > 0 && s.t_s < g.lift_end_s();
    const char* lift_state = up         ? (in_blend ? "lifting" : "lifted")
                             : in_blend ? "lowering"
                                        : "down";
    json lift{{"state", lift_state}};
    if (g.lifts() > 0) {
      lift["links"] = g.lift_links();
      lift["angle_deg"] = num(g.lift_angle_rad() * 180.0 / std::numbers::pi);
      lift["t0"] = num(g.lift_start_s());
      lift["t_end"] = num(g.lift_end_s());
    }
    j["head_lift"] = std::move(lift);
  }
  // The configuration's terrain, as written there: metres ahead of the head tip's start.
  json terrain = json::array();
  for (const ConsoleSetup::TerrainFeature& f : setup.terrain) {
    if (f.gap) {
      terrain.push_back({{"gap", {{"at", num(f.at_m)}, {"width", num(f.size_m)}}}});
    } else {
      terrain.push_back({{"step", {{"at", num(f.at_m)}, {"height", num(f.size_m)}}}});
    }
  }
  j["terrain"] = std::move(terrain);
  return j.dump();
}

std::string telemetry_json(const ConsoleSetup& setup, const ConsoleSnapshot& s) {
  // The CSV header's order: t, goal*, pos*, speed*, load*, err*, tick_us, late_us, extras.
  json j = json::object();
  const auto& cols = setup.telemetry_columns;
  std::size_t c = 0;
  const auto put = [&](json v) {
    if (c < cols.size()) j[cols[c]] = std::move(v);
    ++c;
  };
  put(num(s.t_s));
  const auto n = static_cast<std::size_t>(s.joints);
  for (std::size_t k = 0; k < n; ++k) put(num(s.joint[k].goal_rad));
  for (std::size_t k = 0; k < n; ++k) {
    put(s.joint[k].have_feedback ? num(s.joint[k].pos_rad) : json(nullptr));
  }
  for (std::size_t k = 0; k < n; ++k) {
    put(s.joint[k].have_feedback ? num(s.joint[k].speed_radps) : json(nullptr));
  }
  for (std::size_t k = 0; k < n; ++k) {
    put(s.joint[k].have_feedback ? num(s.joint[k].load_nm) : json(nullptr));
  }
  for (std::size_t k = 0; k < n; ++k) {
    put(s.joint[k].have_feedback ? json(s.joint[k].err) : json(nullptr));
  }
  put(num(s.tick_us));
  put(num(s.late_us));
  for (std::size_t e = 0; e < setup.extra_columns.size(); ++e) {
    put(static_cast<int>(e) < s.extra_columns ? num(s.extra[e]) : json(nullptr));
  }
  return j.dump();
}

std::string random_token() {
  std::array<unsigned char, 16> b{};
  const int fd = ::open("/dev/urandom", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return {};
  std::size_t got = 0;
  while (got < b.size()) {
    const ssize_t n = ::read(fd, b.data() + got, b.size() - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got != b.size()) return {};
  static constexpr char kHex[] = "0123456789abcdef";
  std::string t;
  for (const unsigned char x : b) {
    t += kHex[x >> 4];
    t += kHex[x & 15];
  }
  return t;
}

}  // namespace snake3::app
