// to_yaml(): the configuration as YAML through yaml-cpp's emitter, in the schema's order.
#include "snake3/config/emit.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <sstream>
#include <string>
#include <string_view>

namespace snake3::config {
namespace {

// The shortest decimal text that reads back to exactly `v` (std::to_chars' guarantee).
std::string num(double v) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  if (ec != std::errc{}) return "0";
  std::string s(buf, end);
  // "2" would read back as an integer scalar; both parse as the same double, but keep the
  // look of a real number where the schema has one.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

class Writer {
 public:
  explicit Writer(const EmitComments& c) : comments_(c) {}
  YAML::Emitter& out() { return out_; }

  void begin(std::string_view section) {
    section_ = std::string(section);
    out_ << YAML::Key << section_ << YAML::Value << YAML::BeginMap;
  }
  void end() { out_ << YAML::EndMap; }

  template <class T>
  void key(std::string_view k, const T& value) {
    out_ << YAML::Key << std::string(k) << YAML::Value << value;
    comment(k);
  }
  void number(std::string_view k, double v) { key(k, num(v)); }
  void integer(std::string_view k, long long v) { key(k, std::to_string(v)); }
  void boolean(std::string_view k, bool v) { key(k, std::string(v ? "true" : "false")); }
  void text(std::string_view k, std::string_view v) { key(k, std::string(v)); }
  // A per-link list: one scalar when every entry is the same.
  void per_link(std::string_view k, const std::vector<double>& v) {
    if (!v.empty() && std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); })) {
      number(k, v.front());
      return;
    }
    out_ << YAML::Key << std::string(k) << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double x : v) out_ << num(x);
    out_ << YAML::EndSeq;
    comment(k);
  }
  void bound(std::string_view k, const std::optional<std::pair<double, double>>& b) {
    if (!b) return;
    out_ << YAML::Key << std::string(k) << YAML::Value << YAML::Flow << YAML::BeginSeq
         << num(b->first) << num(b->second) << YAML::EndSeq;
    comment(k);
  }

 private:
  void comment(std::string_view k) {
    const std::string dotted = section_ + "." + std::string(k);
    if (const auto it = comments_.keys.find(dotted); it != comments_.keys.end()) {
      out_ << YAML::Comment(it->second);
    }
  }
  const EmitComments& comments_;
  YAML::Emitter out_;
  std::string section_;
};

}  // namespace

std::string to_yaml(const Config& c, const EmitComments& comments) {
  Writer w(comments);
  YAML::Emitter& o = w.out();
  o.SetIndent(2);
  o << YAML::BeginMap;

  w.begin("robot");
  w.text("name", c.robot.name);
  w.integer("links", c.robot.links);
  w.per_link("link_length", c.robot.link_length_m);
  w.per_link("link_mass", c.robot.link_mass_kg);
  w.per_link("com_offset", c.robot.com_offset_m);
  w.per_link("inertia", c.robot.inertia_kgm2);
  w.number("width", c.robot.width_m);
  w.number("height", c.robot.height_m);
  w.number("joint_axis_height", c.robot.joint_axis_height_m);
  w.text("link_end", to_string(c.robot.link_end));
  w.end();

  w.begin("gait");
  w.number("alpha", c.gait.alpha_rad);
  w.number("kn", c.gait.kn);
  w.number("body_length", c.gait.body_length_m);
  w.text("profile", to_string(c.gait.profile));
  w.number("duration", c.gait.duration_s);
  w.number("wave_speed", c.gait.wave_speed_mps);
  w.number("ramp", c.gait.ramp_s);
  w.number("accel", c.gait.accel_mps2);
  w.end();

  w.begin("contact");
  w.number("mu", c.contact.mu);
  w.number("gravity", c.contact.gravity_mps2);
  w.text("support_rule", to_string(c.contact.support_rule));
  w.number("touch_tolerance", c.contact.touch_tolerance_m);
  w.end();

  w.begin("limits");
  w.number("joint_range_deg", c.limits.joint_range_deg);
  w.number("max_joint_speed_dps", c.limits.max_joint_speed_dps);
  w.number("max_torque_nm", c.limits.max_torque_nm);
  w.number("torque_margin", c.limits.torque_margin);
  w.boolean("check_stability", c.limits.check_stability);
  w.end();

  o << YAML::Key << "servos" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : c.servos) {
    o << YAML::Flow << YAML::BeginMap << YAML::Key << "id" << YAML::Value << s.id << YAML::Key
      << "offset" << YAML::Value << s.offset << YAML::Key << "direction" << YAML::Value
      << s.direction << YAML::EndMap;
  }
  o << YAML::EndSeq;

  w.begin("bus");
  w.integer("baud", c.bus.baud_bps);
  w.integer("return_delay_us", c.bus.return_delay_us);
  w.integer("reply_margin_us", c.bus.reply_margin_us);
  w.boolean("echo", c.bus.echo);
  if (c.bus.direction_pin_gpio) {
    w.integer("direction_pin", *c.bus.direction_pin_gpio);
  } else {
    w.text("direction_pin", "none");
  }
  w.integer("retries", c.bus.retries);
  w.end();

  w.begin("loop");
  w.number("rate_hz", c.loop.rate_hz);
  w.text("on_fault", to_string(c.loop.on_fault));
  w.integer("missed_deadline_budget", c.loop.missed_deadline_budget);
  w.number("overload_time_s", c.loop.overload_time_s);
  w.number("approach_speed_dps", c.loop.approach_speed_dps);
  w.text("feedback", to_string(c.loop.feedback));
  w.number("max_tracking_error_deg", c.loop.max_tracking_error_deg);
  w.number("tracking_fault_s", c.loop.tracking_fault_s);
  w.number("max_stall_s", c.loop.max_stall_s);
  w.end();

  w.begin("sim");
  w.text("backend", to_string(c.sim.backend));
  w.integer("seed", static_cast<long long>(c.sim.seed));
  w.end();

  w.begin("tune");
  w.number("duration", c.tune.duration_s);
  w.number("settle", c.tune.settle_s);
  w.boolean("robust", c.tune.robust);
  const auto& b = c.tune.bounds;
  if (b.alpha_rad || b.kn || b.wave_speed_mps) {
    o << YAML::Key << "bounds" << YAML::Value << YAML::BeginMap;
    w.bound("alpha", b.alpha_rad);
    w.bound("kn", b.kn);
    w.bound("wave_speed", b.wave_speed_mps);
    o << YAML::EndMap;
  }
  w.end();

  w.begin("http");
  if (c.http.listen) {
    w.text("listen", c.http.listen->address + ":" + std::to_string(c.http.listen->port));
  }
  if (!c.http.token.empty()) w.text("token", c.http.token);
  w.number("stream_hz", c.http.stream_hz);
  w.end();

  w.begin("crossing");
  if (c.crossing.stride_m) w.number("stride", *c.crossing.stride_m);
  w.number("tolerance", c.crossing.tolerance);
  w.number("margin", c.crossing.margin_m);
  w.number("ramp", c.crossing.ramp_s);
  w.number("lift_deg", c.crossing.lift_deg);
  w.integer("lift_links", c.crossing.lift_links);
  w.number("gap_lift_deg", c.crossing.gap_lift_deg);
  w.end();

  if (!c.terrain.empty()) {  // the flat floor is the absent section
    o << YAML::Key << "terrain" << YAML::Value << YAML::BeginSeq;
    for (const auto& f : c.terrain) {
      const bool gap = f.kind == TerrainFeatureConfig::Kind::kGap;
      o << YAML::Flow << YAML::BeginMap << YAML::Key << (gap ? "gap" : "step") << YAML::Value
        << YAML::BeginMap << YAML::Key << "at" << YAML::Value << num(f.at_m) << YAML::Key
        << (gap ? "width" : "height") << YAML::Value << num(f.size_m) << YAML::EndMap
        << YAML::EndMap;
    }
    o << YAML::EndSeq;
  }
  if (!c.maneuvers.empty()) {  // the wave only is the absent section
    o << YAML::Key << "maneuvers" << YAML::Value << YAML::BeginSeq;
    for (const auto& m : c.maneuvers) {
      const bool lift = m.kind == ManeuverConfig::Kind::kLiftHead;
      o << YAML::Flow << YAML::BeginMap << YAML::Key << (lift ? "lift_head" : "lower_head")
        << YAML::Value << YAML::BeginMap << YAML::Key << "at" << YAML::Value << num(m.at_s);
      if (lift) {
        o << YAML::Key << "links" << YAML::Value << m.links << YAML::Key << "angle_deg"
          << YAML::Value << num(m.angle_deg);
      }
      o << YAML::Key << "ramp" << YAML::Value << num(m.ramp_s) << YAML::EndMap << YAML::EndMap;
    }
    o << YAML::EndSeq;
  }

  o << YAML::EndMap;
  std::string text;
  if (!comments.header.empty()) {
    std::istringstream lines(comments.header);
    for (std::string line; std::getline(lines, line);) {
      text += line.empty() ? "#\n" : "# " + line + "\n";
    }
  }
  text += o.c_str();
  text += "\n";
  return text;
}

}  // namespace snake3::config
