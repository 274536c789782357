#include "console_api.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "snake3/config/plan_advice.hpp"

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
      std::snprintf(buf, sizeof buf, "a change is blending until t = %.2f s; try again then",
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
  if (auto e = gait::validate(setup.robot, steady)) return fail(error(422, *e));
  const gait::Check c = gait::check(setup.robot, steady, setup.contact, setup.limits, setup.span);
  if (c.violation) {
    return fail(ApiError{422, config::describe(*c.violation), c.violation});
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
