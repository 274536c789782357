// YAML -> Config with errors naming file:line and key (see config.hpp).
//
// yaml-cpp reports problems by throwing; its exceptions and our own validation failures are
// both caught in parse_config() and turned into a ConfigError value, so nothing is thrown out of
// this library. Internally a validation failure is a `Failure` exception: the parser is a
// straight walk over the schema and unwinding on the first error keeps it readable. This runs
// once at start-up, never inside the control loop.
#include "snake3/config/config.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <utility>

#include "snake3/config/gait_params.hpp"
#include "snake3/core/input_file.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/gait/crossing.hpp"
#include "snake3/gait/params.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::config {

std::string_view to_string(LinkEnd v) {
  return v == LinkEnd::kRounded ? "rounded" : "flat";
}
std::string_view to_string(Profile v) {
  return v == Profile::kPaper ? "paper" : "continuous";
}
std::string_view to_string(OnFault v) {
  return v == OnFault::kHold ? "hold" : "relax";
}
std::string_view to_string(Feedback v) {
  return v == Feedback::kFull ? "full" : "round-robin";
}
std::string_view to_string(SimBackend v) {
  return v == SimBackend::kSimple ? "simple" : "physics";
}

std::string_view to_string(SupportRule v) {
  return v == SupportRule::kOutermost ? "outermost" : "minimum-norm";
}

std::string_view to_string(ConfigError::Kind k) {
  switch (k) {
    case ConfigError::Kind::kIo:
      return "io";
    case ConfigError::Kind::kSyntax:
      return "syntax";
    case ConfigError::Kind::kUnknownKey:
      return "unknown key";
    case ConfigError::Kind::kDuplicateKey:
      return "duplicate key";
    case ConfigError::Kind::kWrongType:
      return "wrong type";
    case ConfigError::Kind::kBadValue:
      return "bad value";
    case ConfigError::Kind::kMissing:
      return "missing key";
    case ConfigError::Kind::kOverride:
      return "bad override";
  }
  return "?";
}

double RobotConfig::total_length_m() const {
  double sum = 0.0;
  for (double l : link_length_m) sum += l;
  return sum;
}

double RobotConfig::total_mass_kg() const {
  double sum = 0.0;
  for (double m : link_mass_kg) sum += m;
  return sum;
}

namespace {

// The length of the valid UTF-8 sequence at s[i] (1..4), 0 if there is none (overlong forms,
// surrogates and code points above U+10FFFF are invalid).
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  std::size_t len = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    len = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    len = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + len > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < len; ++k) {
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  }
  return len;
}

}  // namespace

std::optional<std::string> check_text(std::string_view s, std::size_t max_chars) {
  std::size_t chars = 0;
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t len = utf8_sequence(s, i);
    if (len == 0) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "is not valid UTF-8 (byte 0x%02X at offset %zu)",
                    static_cast<unsigned>(static_cast<unsigned char>(s[i])), i);
      return std::string(buf);
    }
    const auto c = static_cast<unsigned char>(s[i]);
    if (len == 1 && (c < 0x20 || c == 0x7F)) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "holds a control character (0x%02X at offset %zu)",
                    static_cast<unsigned>(c), i);
      return std::string(buf);
    }
    i += len;
    ++chars;
  }
  if (chars > max_chars) {
    return "is " + std::to_string(chars) + " characters long, more than " +
           std::to_string(max_chars);
  }
  return std::nullopt;
}

std::string printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t len = utf8_sequence(s, i);
    const auto c = static_cast<unsigned char>(s[i]);
    if (len == 0 || (len == 1 && (c < 0x20 || c == 0x7F))) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", static_cast<unsigned>(c));
      out += buf;
      ++i;
      continue;
    }
    out.append(s.substr(i, len));
    i += len;
  }
  return out;
}

std::string ConfigError::describe() const {
  std::string where;
  if (!override_text.empty()) {
    where = "--set " + override_text;
  } else {
    where = file.empty() ? std::string("<config>") : file;
    if (line > 0) where += ":" + std::to_string(line);
  }
  std::string out = where + ": ";
  if (!key.empty()) out += key + ": ";
  out += message;
  // A key or value quoted from the file may hold any bytes: the message itself is printable.
  return printable(out);
}

namespace {

using Kind = ConfigError::Kind;

struct Failure {
  ConfigError error;
};

// The schema's keys, per section, for unknown-key checks and "did you mean".
const std::map<std::string, std::vector<std::string>, std::less<>>& schema() {
  static const std::map<std::string, std::vector<std::string>, std::less<>> s{
      {"",
       {"robot", "gait", "contact", "limits", "servos", "bus", "loop", "sim", "tune", "http",
        "terrain", "maneuvers", "crossing"}},
      {"robot",
       {"name", "links", "link_length", "link_mass", "com_offset", "inertia", "width", "height",
        "joint_axis_height", "link_end"}},
      {"gait",
       {"alpha", "kn", "body_length", "profile", "duration", "accel", "wave_speed", "ramp"}},
      {"contact", {"mu", "gravity", "support_rule", "touch_tolerance"}},
      {"limits",
       {"joint_range_deg", "max_joint_speed_dps", "max_torque_nm", "torque_margin",
        "check_stability"}},
      {"servos[]", {"id", "offset", "direction"}},
      {"bus", {"baud", "return_delay_us", "reply_margin_us", "echo", "direction_pin", "retries"}},
      {"loop",
       {"rate_hz", "on_fault", "missed_deadline_budget", "overload_time_s", "approach_speed_dps",
        "feedback", "max_tracking_error_deg", "tracking_fault_s", "max_stall_s"}},
      {"sim", {"backend", "seed"}},
      {"tune", {"duration", "settle", "robust", "bounds"}},
      {"tune.bounds", {"alpha", "kn", "wave_speed"}},
      {"http", {"listen", "token", "stream_hz"}},
      {"terrain[]", {"gap", "step"}},
      {"terrain[].gap", {"at", "width"}},
      {"terrain[].step", {"at", "height"}},
      {"maneuvers[]", {"lift_head", "lower_head"}},
      {"maneuvers[].lift_head", {"at", "links", "angle_deg", "ramp"}},
      {"maneuvers[].lower_head", {"at", "ramp"}},
      {"crossing",
       {"stride", "tolerance", "margin", "ramp", "lift_deg", "lift_links", "gap_lift_deg"}},
  };
  return s;
}

// Optimal-string-alignment distance: insertions, deletions, substitutions and swaps of two
// neighbours ("alpah" -> "alpha" is one edit), the usual typing mistakes.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t w = b.size() + 1;
  std::vector<std::size_t> d((a.size() + 1) * w);
  for (std::size_t i = 0; i <= a.size(); ++i) d[i * w] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0U : 1U;
      std::size_t v =
          std::min({d[(i - 1) * w + j] + 1, d[i * w + j - 1] + 1, d[(i - 1) * w + j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        v = std::min(v, d[(i - 2) * w + j - 2] + 1);
      }
      d[i * w + j] = v;
    }
  }
  return d[a.size() * w + b.size()];
}

// "did you mean" for `key` found in section `section` (a schema() name): a close spelling in
// the same section first, then the same key in another section (`mu` under gait).
std::string suggestion(std::string_view section, std::string_view key) {
  const auto& s = schema();
  const auto it = s.find(section);
  std::string best;
  std::size_t best_d = 3;  // at most 2 edits, and fewer than a third of the word
  if (it != s.end()) {
    for (const auto& k : it->second) {
      const std::size_t d = edit_distance(key, k);
      if (d < best_d && d * 3 <= std::max(k.size(), key.size())) {
        best_d = d;
        best = k;
      }
    }
  }
  if (!best.empty()) {
    if (section.empty()) return best;
    if (section.find("[]") != std::string_view::npos) return best;  // a list item's key
    return std::string(section) + "." + best;
  }
  for (const auto& [sec, keys] : s) {
    if (sec == section || sec.empty() || sec.find("[]") != std::string::npos) continue;
    if (std::find(keys.begin(), keys.end(), key) != keys.end()) return sec + "." + std::string(key);
  }
  return {};
}

std::string describe_node(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Undefined:
      return "nothing";
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar:
      return n.Tag() == "!" ? "the string \"" + n.Scalar() + "\"" : "'" + n.Scalar() + "'";
  }
  return "?";
}

std::string fmt_num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// A --set, normalised: path "servos[2].id", the node to put there, the original text.
struct Override {
  std::string path;
  std::string text;
};

bool covers(std::string_view prefix, std::string_view path) {
  if (path.size() < prefix.size() || path.substr(0, prefix.size()) != prefix) return false;
  return path.size() == prefix.size() || path[prefix.size()] == '.' || path[prefix.size()] == '[';
}

class Ctx {
 public:
  Ctx(std::string file, std::vector<Override> overrides)
      : file_(std::move(file)), overrides_(std::move(overrides)) {}

  // Where the value at `path` (node `n`, or its parent map for a missing key) came from.
  [[noreturn]] void fail(Kind kind, const YAML::Node& n, const std::string& path,
                         std::string message) const {
    ConfigError e;
    e.kind = kind;
    e.file = file_;
    e.key = path;
    e.message = std::move(message);
    // The latest override wins, as when it was applied. An unknown key above an override's
    // path is one the override made (`--set unknown.key=1` creates `unknown`).
    for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it) {
      if (covers(it->path, path) ||
          (kind == Kind::kUnknownKey && !path.empty() && covers(path, it->path))) {
        e.override_text = it->text;
        e.file.clear();
        throw Failure{e};
      }
    }
    if (n.IsDefined() && n.Mark().line >= 0) e.line = n.Mark().line + 1;
    throw Failure{e};
  }

 private:
  std::string file_;
  std::vector<Override> overrides_;
};

std::optional<double> to_double(std::string_view s) {
  double v = 0.0;
  const auto* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end) return std::nullopt;
  return v;
}

std::optional<long long> to_int(std::string_view s) {
  long long v = 0;
  const auto* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end) return std::nullopt;
  return v;
}

// One mapping of the schema: checks its keys on construction and reads typed values.
class MapReader {
 public:
  // `node` may be undefined or null (an absent or empty section): every key is then absent.
  MapReader(const Ctx& ctx, YAML::Node node, std::string path, std::string section)
      : ctx_(ctx), node_(std::move(node)), path_(std::move(path)), section_(std::move(section)) {
    if (!node_.IsDefined() || node_.IsNull()) return;
    if (!node_.IsMap()) {
      ctx_.fail(Kind::kWrongType, node_, path_.empty() ? "(top level)" : path_,
                "expected a mapping of keys, got " + describe_node(node_));
    }
    const auto& allowed = schema().at(section_);
    std::map<std::string, int> seen;  // key -> line
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const YAML::Node k = it->first;  // a copy: the iterator yields a temporary pair
      const std::string key = k.IsScalar() ? k.Scalar() : describe_node(k);
      const std::string kpath = child(key);
      if (!k.IsScalar()) ctx_.fail(Kind::kWrongType, k, kpath, "a key must be a plain name");
      if (auto [pos, inserted] = seen.emplace(key, k.Mark().line + 1); !inserted) {
        ctx_.fail(Kind::kDuplicateKey, k, kpath,
                  "duplicate key (first given on line " + std::to_string(pos->second) + ")");
      }
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string msg = "unknown key";
        if (const auto s = suggestion(section_, key); !s.empty()) {
          msg += " (did you mean '" + s + "'?)";
        }
        ctx_.fail(Kind::kUnknownKey, k, kpath, msg);
      }
    }
  }

  [[nodiscard]] std::string child(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  // Undefined when absent.
  [[nodiscard]] YAML::Node get(std::string_view key) const {
    if (!node_.IsDefined() || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    return node_[std::string(key)];
  }
  [[nodiscard]] bool has(std::string_view key) const { return get(key).IsDefined(); }
  [[nodiscard]] const YAML::Node& node() const { return node_; }
  [[nodiscard]] const Ctx& ctx() const { return ctx_; }

  [[noreturn]] void missing(std::string_view key) const {
    ctx_.fail(Kind::kMissing, node_, child(key), "required key is missing");
  }
  [[noreturn]] void bad(std::string_view key, std::string msg) const {
    ctx_.fail(Kind::kBadValue, get(key), child(key), std::move(msg));
  }

  double number_of(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar() || n.Tag() == "!") {
      ctx_.fail(Kind::kWrongType, n, path, "expected a number, got " + describe_node(n));
    }
    const auto v = to_double(n.Scalar());
    if (!v) ctx_.fail(Kind::kWrongType, n, path, "expected a number, got " + describe_node(n));
    if (!std::isfinite(*v)) ctx_.fail(Kind::kBadValue, n, path, "must be a finite number");
    return *v;
  }

  [[nodiscard]] double number(std::string_view key, std::optional<double> fallback) const {
    const YAML::Node n = get(key);
    if (!n.IsDefined()) {
      if (!fallback) missing(key);
      return *fallback;
    }
    return number_of(n, child(key));
  }

  long long integer_of(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar() || n.Tag() == "!") {
      ctx_.fail(Kind::kWrongType, n, path, "expected an integer, got " + describe_node(n));
    }
    const auto v = to_int(n.Scalar());
    if (!v) ctx_.fail(Kind::kWrongType, n, path, "expected an integer, got " + describe_node(n));
    return *v;
  }

  // An integer in [lo, hi] (a range violation is a bad value, not a wrong type).
  [[nodiscard]] long long integer(std::string_view key, std::optional<long long> fallback,
                                  long long lo, long long hi) const {
    const YAML::Node n = get(key);
    if (!n.IsDefined()) {
      if (!fallback) missing(key);
      return *fallback;
    }
    const long long v = integer_of(n, child(key));
    if (v < lo || v > hi) {
      bad(key, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " +
                   std::to_string(v));
    }
    return v;
  }

  [[nodiscard]] int int_in(std::string_view key, long long fallback, long long lo,
                           long long hi) const {
    return static_cast<int>(integer(key, fallback, lo, hi));
  }

  [[nodiscard]] bool boolean(std::string_view key, bool fallback) const {
    const YAML::Node n = get(key);
    if (!n.IsDefined()) return fallback;
    if (n.IsScalar() && n.Tag() != "!") {
      const std::string& s = n.Scalar();
      if (s == "true" || s == "True" || s == "TRUE" || s == "yes" || s == "on") return true;
      if (s == "false" || s == "False" || s == "FALSE" || s == "no" || s == "off") return false;
    }
    ctx_.fail(Kind::kWrongType, n, child(key), "expected true or false, got " + describe_node(n));
  }

  [[nodiscard]] std::string string(std::string_view key, std::string fallback) const {
    const YAML::Node n = get(key);
    if (!n.IsDefined()) return fallback;
    if (!n.IsScalar()) {
      ctx_.fail(Kind::kWrongType, n, child(key), "expected a string, got " + describe_node(n));
    }
    return n.Scalar();
  }

  // One of `choices`; returns its index.
  [[nodiscard]] std::size_t choice(std::string_view key, std::size_t fallback,
                                   std::initializer_list<std::string_view> choices) const {
    const YAML::Node n = get(key);
    if (!n.IsDefined()) return fallback;
    std::string list;
    for (const auto c : choices) list += (list.empty() ? "" : " | ") + std::string(c);
    if (!n.IsScalar()) {
      ctx_.fail(Kind::kWrongType, n, child(key),
                "expected one of " + list + ", got " + describe_node(n));
    }
    std::size_t i = 0;
    for (const auto c : choices) {
      if (n.Scalar() == c) return i;
      ++i;
    }
    ctx_.fail(Kind::kBadValue, n, child(key),
              "expected one of " + list + ", got " + describe_node(n));
  }

  // A scalar repeated `count` times, or a list of exactly `count` numbers; null (or absent with
  // `nullable`) -> empty vector = "use the default".
  [[nodiscard]] std::vector<double> per_link(std::string_view key, std::size_t count,
                                             bool required) const {
    const YAML::Node n = get(key);
    if (!n.IsDefined() || n.IsNull()) {
      if (required) {
        if (!n.IsDefined()) missing(key);
        ctx_.fail(Kind::kWrongType, n, child(key), "expected a number or a list, got null");
      }
      return {};
    }
    if (n.IsSequence()) {
      if (n.size() != count) {
        bad(key, "a list must have one value per link: " + std::to_string(count) + " links, got " +
                     std::to_string(n.size()) + " values");
      }
      std::vector<double> out;
      out.reserve(count);
      for (std::size_t i = 0; i < n.size(); ++i) {
        out.push_back(number_of(n[i], child(key) + "[" + std::to_string(i) + "]"));
      }
      return out;
    }
    return std::vector<double>(count, number_of(n, child(key)));
  }

 private:
  const Ctx& ctx_;
  YAML::Node node_;
  std::string path_;
  std::string section_;
};

void require(const MapReader& r, std::string_view key, bool ok, const std::string& msg) {
  if (!ok) r.bad(key, msg);
}

// The element-wise check of a per-link list: names the first offending entry.
template <class Pred>
void require_each(const MapReader& r, std::string_view key, const std::vector<double>& v, Pred ok,
                  const std::string& what) {
  const YAML::Node n = r.get(key);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (ok(i, v[i])) continue;
    if (n.IsSequence()) {
      r.ctx().fail(Kind::kBadValue, n[i], r.child(key) + "[" + std::to_string(i) + "]",
                   what + ", got " + fmt_num(v[i]));
    }
    r.bad(key, what + ", got " + fmt_num(v[i]));
  }
}

// The cross-section of a link (width, height): 5 mm .. 1 m, as a link's length.
constexpr double kMinSectionM = 0.005;
constexpr double kMaxSectionM = 1.0;

RobotConfig read_robot(const Ctx& ctx, const YAML::Node& root) {
  const YAML::Node node = root["robot"];
  if (!node.IsDefined()) ctx.fail(Kind::kMissing, root, "robot", "required section is missing");
  const MapReader r(ctx, node, "robot", "robot");
  RobotConfig c;
  c.name = r.string("name", c.name);
  // The name reaches the logs, the plan report and the console's JSON: valid UTF-8, printable,
  // at most kMaxNameChars characters.
  if (auto e = check_text(c.name, kMaxNameChars)) r.bad("name", "the robot's name " + *e);
  if (!r.has("links")) r.missing("links");
  // The gait library's kMaxLinks (fixed-size per-sample storage); far beyond any chain a
  // Dynamixel bus drives at a useful rate.
  c.links = r.int_in("links", 0, 2, gait::kMaxLinks);
  const auto n = static_cast<std::size_t>(c.links);
  using Ranges = gait::Ranges;
  c.link_length_m = r.per_link("link_length", n, true);
  require_each(
      r, "link_length", c.link_length_m,
      [](std::size_t, double v) {
        return v >= Ranges::kLinkLengthMinM && v <= Ranges::kLinkLengthMaxM;
      },
      "a link length must be in " + fmt_num(Ranges::kLinkLengthMinM) + ".." +
          fmt_num(Ranges::kLinkLengthMaxM) + " m");
  c.link_mass_kg = r.per_link("link_mass", n, true);
  require_each(
      r, "link_mass", c.link_mass_kg,
      [](std::size_t, double v) {
        return v >= Ranges::kLinkMassMinKg && v <= Ranges::kLinkMassMaxKg;
      },
      "a link mass must be in " + fmt_num(Ranges::kLinkMassMinKg) + ".." +
          fmt_num(Ranges::kLinkMassMaxKg) + " kg");
  c.com_offset_m = r.per_link("com_offset", n, false);
  if (c.com_offset_m.empty()) {
    for (double l : c.link_length_m) c.com_offset_m.push_back(l / 2.0);  // uniform rod
  } else {
    require_each(
        r, "com_offset", c.com_offset_m,
        [&c](std::size_t i, double v) { return v >= 0.0 && v <= c.link_length_m[i]; },
        "the centre of mass must lie on the link: 0 <= com_offset <= link_length m");
  }
  c.inertia_kgm2 = r.per_link("inertia", n, false);
  if (c.inertia_kgm2.empty()) {
    // The default is derived from what the user wrote: an overflow there is named by its
    // source key (robot.link_length or robot.link_mass), not by robot.inertia.
    require_each(
        r, "link_length", c.link_length_m,
        [](std::size_t, double l) { return std::isfinite(l * l); },
        "too long for the default robot.inertia (m l^2 / 12 overflows)");
    require_each(
        r, "link_mass", c.link_mass_kg,
        [&c](std::size_t i, double m) {
          return std::isfinite(m * c.link_length_m[i] * c.link_length_m[i]);
        },
        "too heavy for the default robot.inertia (m l^2 / 12 overflows)");
    for (std::size_t i = 0; i < n; ++i) {
      // Uniform slender rod about its centre, as the paper assumes (section 5).
      c.inertia_kgm2.push_back(c.link_mass_kg[i] * c.link_length_m[i] * c.link_length_m[i] / 12.0);
    }
  } else {
    require_each(
        r, "inertia", c.inertia_kgm2,
        [&c](std::size_t i, double v) {
          return v >= 0.0 && v <= c.link_mass_kg[i] * c.link_length_m[i] * c.link_length_m[i];
        },
        "an inertia must be in 0..m l^2 kg m^2 (no mass of a link lies further than its length "
        "from its centre)");
  }
  c.width_m = r.number("width", c.width_m);
  require(r, "width", c.width_m >= kMinSectionM && c.width_m <= kMaxSectionM,
          "must be in " + fmt_num(kMinSectionM) + ".." + fmt_num(kMaxSectionM) + " m, got " +
              fmt_num(c.width_m));
  c.height_m = r.number("height", c.height_m);
  require(r, "height", c.height_m >= kMinSectionM && c.height_m <= kMaxSectionM,
          "must be in " + fmt_num(kMinSectionM) + ".." + fmt_num(kMaxSectionM) + " m, got " +
              fmt_num(c.height_m));
  c.joint_axis_height_m = r.number("joint_axis_height", c.joint_axis_height_m);
  require(r, "joint_axis_height",
          c.joint_axis_height_m >= 0.0 && c.joint_axis_height_m <= c.height_m,
          "must be between 0 and robot.height (" + fmt_num(c.height_m) + " m), got " +
              fmt_num(c.joint_axis_height_m));
  c.link_end =
      r.choice("link_end", 0, {"rounded", "flat"}) == 0 ? LinkEnd::kRounded : LinkEnd::kFlat;
  return c;
}

GaitConfig read_gait(const Ctx& ctx, const YAML::Node& root, const RobotConfig& robot) {
  const YAML::Node node = root["gait"];
  if (!node.IsDefined()) ctx.fail(Kind::kMissing, root, "gait", "required section is missing");
  const MapReader r(ctx, node, "gait", "gait");
  GaitConfig g;
  using Ranges = gait::Ranges;
  g.alpha_rad = r.number("alpha", std::nullopt);
  // Whether the joints can follow alpha is the planner's question (it depends on kn and n);
  // here the range of a real snake (gait::Ranges): beyond 90 deg the body points backwards.
  require(r, "alpha", g.alpha_rad > 0.0 && g.alpha_rad <= Ranges::kAlphaMaxRad,
          "the winding angle must be in (0, " + fmt_num(Ranges::kAlphaMaxRad) +
              "] rad (at most 90 deg), got " + fmt_num(g.alpha_rad));
  g.kn = r.number("kn", std::nullopt);
  require(r, "kn", g.kn >= Ranges::kKnMin && g.kn <= Ranges::kn_max(robot.links),
          "the number of waves must be in " + fmt_num(Ranges::kKnMin) + ".." +
              fmt_num(Ranges::kn_max(robot.links)) +
              " (at most robot.links / 2: a wave needs two links), got " + fmt_num(g.kn));
  const YAML::Node bl = r.get("body_length");
  if (!bl.IsDefined() || bl.IsNull()) {
    g.body_length_m = robot.total_length_m();
  } else {
    g.body_length_m = r.number("body_length", std::nullopt);
    const double sum = robot.total_length_m();
    require(r, "body_length",
            g.body_length_m >= Ranges::kBodyLengthMinRatio * sum &&
                g.body_length_m <= Ranges::kBodyLengthMaxRatio * sum,
            "must be in " + fmt_num(Ranges::kBodyLengthMinRatio * sum) + ".." +
                fmt_num(Ranges::kBodyLengthMaxRatio * sum) +
                " m (0.25 .. 4 times the links' length), got " + fmt_num(g.body_length_m));
  }
  g.profile =
      r.choice("profile", 1, {"paper", "continuous"}) == 0 ? Profile::kPaper : Profile::kContinuous;
  g.duration_s = r.number("duration", g.duration_s);
  g.accel_mps2 = r.number("accel", g.accel_mps2);
  g.wave_speed_mps = r.number("wave_speed", g.wave_speed_mps);
  g.ramp_s = r.number("ramp", g.ramp_s);
  if (g.profile == Profile::kPaper) {
    require(r, "duration", g.duration_s > 0.0 && g.duration_s <= Ranges::kPaperDurationMaxS,
            "the paper profile needs T in (0, " + fmt_num(Ranges::kPaperDurationMaxS) +
                "] s (eq. 49), got " + fmt_num(g.duration_s));
    require(r, "accel",
            g.accel_mps2 >= Ranges::kAccelMinMps2 && g.accel_mps2 <= Ranges::kAccelMaxMps2,
            "the paper profile needs a in " + fmt_num(Ranges::kAccelMinMps2) + ".." +
                fmt_num(Ranges::kAccelMaxMps2) + " m/s^2 (eq. 49), got " + fmt_num(g.accel_mps2));
  } else {
    require(r, "duration", g.duration_s >= 0.0 && g.duration_s <= Ranges::kDurationMaxS,
            "must be in 0.." + fmt_num(Ranges::kDurationMaxS) + " s (0 = run until stopped), got " +
                fmt_num(g.duration_s));
    require(r, "wave_speed", g.wave_speed_mps != 0.0,
            "the continuous profile needs a non-zero wave speed (m/s; > 0 crawls head first)");
    require(r, "wave_speed",
            std::abs(g.wave_speed_mps) >= Ranges::kWaveSpeedMinMps &&
                std::abs(g.wave_speed_mps) <= Ranges::kWaveSpeedMaxMps,
            "must be in " + fmt_num(Ranges::kWaveSpeedMinMps) + ".." +
                fmt_num(Ranges::kWaveSpeedMaxMps) +
                " m/s in magnitude (the sign is the direction), got " + fmt_num(g.wave_speed_mps));
    require(r, "ramp", g.ramp_s > 0.0,
            "must be > 0 s: without a ramp the joints would start and stop with a jump, got " +
                fmt_num(g.ramp_s));
    require(r, "ramp", g.ramp_s >= Ranges::kRampMinS && g.ramp_s <= Ranges::kRampMaxS,
            "must be in " + fmt_num(Ranges::kRampMinS) + ".." + fmt_num(Ranges::kRampMaxS) +
                " s, got " + fmt_num(g.ramp_s));
    require(r, "ramp", g.duration_s == 0.0 || 2.0 * g.ramp_s <= g.duration_s,
            "the start and stop ramps (2 x " + fmt_num(g.ramp_s) +
                " s) do not fit in gait.duration (" + fmt_num(g.duration_s) + " s)");
  }
  return g;
}

ContactConfig read_contact(const Ctx& ctx, const YAML::Node& root) {
  const MapReader r(ctx, root["contact"], "contact", "contact");
  ContactConfig c;
  c.mu = r.number("mu", c.mu);
  require(r, "mu", c.mu >= 0.0, "a friction coefficient must be >= 0, got " + fmt_num(c.mu));
  c.gravity_mps2 = r.number("gravity", c.gravity_mps2);
  require(r, "gravity", c.gravity_mps2 > 0.0, "must be > 0 m/s^2, got " + fmt_num(c.gravity_mps2));
  c.support_rule = r.choice("support_rule", 0, {"outermost", "minimum-norm"}) == 0
                       ? SupportRule::kOutermost
                       : SupportRule::kMinimumNorm;
  c.touch_tolerance_m = r.number("touch_tolerance", c.touch_tolerance_m);
  require(r, "touch_tolerance", c.touch_tolerance_m > 0.0,
          "must be > 0 m, got " + fmt_num(c.touch_tolerance_m));
  return c;
}

LimitsConfig read_limits(const Ctx& ctx, const YAML::Node& root) {
  const MapReader r(ctx, root["limits"], "limits", "limits");
  LimitsConfig l;
  l.joint_range_deg = r.number("joint_range_deg", l.joint_range_deg);
  require(r, "joint_range_deg", l.joint_range_deg > 0.0 && l.joint_range_deg < 360.0,
          "must be in (0, 360) deg, got " + fmt_num(l.joint_range_deg));
  l.max_joint_speed_dps = r.number("max_joint_speed_dps", l.max_joint_speed_dps);
  require(r, "max_joint_speed_dps", l.max_joint_speed_dps > 0.0,
          "must be > 0 deg/s, got " + fmt_num(l.max_joint_speed_dps));
  l.max_torque_nm = r.number("max_torque_nm", l.max_torque_nm);
  require(r, "max_torque_nm", l.max_torque_nm > 0.0,
          "must be > 0 N m, got " + fmt_num(l.max_torque_nm));
  l.torque_margin = r.number("torque_margin", l.torque_margin);
  require(r, "torque_margin", l.torque_margin >= 0.0 && l.torque_margin < 1.0,
          "a fraction of max_torque_nm in [0, 1), got " + fmt_num(l.torque_margin));
  l.check_stability = r.boolean("check_stability", l.check_stability);
  return l;
}

std::vector<ServoConfig> read_servos(const Ctx& ctx, const YAML::Node& root, int links) {
  const YAML::Node node = root["servos"];
  const auto joints = static_cast<std::size_t>(links - 1);
  std::vector<ServoConfig> out;
  if (!node.IsDefined() || node.IsNull()) {
    for (std::size_t i = 0; i < joints; ++i) out.push_back({static_cast<int>(i) + 1, 0, 1});
    return out;
  }
  if (!node.IsSequence()) {
    ctx.fail(Kind::kWrongType, node, "servos",
             "expected a list of {id, offset, direction}, got " + describe_node(node));
  }
  std::map<int, std::pair<std::size_t, int>> ids;  // id -> (index, line)
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = "servos[" + std::to_string(i) + "]";
    const YAML::Node item = node[i];
    if (!item.IsMap()) {
      ctx.fail(Kind::kWrongType, item, path,
               "expected a mapping {id, offset, direction}, got " + describe_node(item));
    }
    const MapReader r(ctx, item, path, "servos[]");
    ServoConfig s;
    // 0xFE is the broadcast ID and 0xFD..0xFF are not servo IDs in Protocol 1.0.
    if (!r.has("id")) r.missing("id");
    s.id = r.int_in("id", 0, 0, 253);
    s.offset = r.int_in("offset", 0, -512, 511);  // 512 + offset must stay in 0..1023
    s.direction = r.int_in("direction", 1, -1, 1);
    require(r, "direction", s.direction != 0, "must be 1 or -1, got 0");
    const int line = r.get("id").Mark().line + 1;
    if (const auto [it, inserted] = ids.emplace(s.id, std::make_pair(i, line)); !inserted) {
      r.bad("id", "servo ID " + std::to_string(s.id) + " is already used by servos[" +
                      std::to_string(it->second.first) + "] (line " +
                      std::to_string(it->second.second) + ")");
    }
    out.push_back(s);
  }
  if (out.size() != joints) {
    ctx.fail(Kind::kBadValue, node, "servos",
             std::to_string(out.size()) + " servos for " + std::to_string(links) +
                 " links: need links - 1 = " + std::to_string(joints) +
                 " (one per joint, joint 1 at the head end first)");
  }
  return out;
}

BusConfig read_bus(const Ctx& ctx, const YAML::Node& root) {
  const MapReader r(ctx, root["bus"], "bus", "bus");
  BusConfig b;
  b.baud_bps = r.int_in("baud", b.baud_bps, 1, 1'000'000'000);
  require(r, "baud", dxl::ax12_baud(static_cast<std::uint32_t>(b.baud_bps)).has_value(),
          "the AX-12 cannot run at " + std::to_string(b.baud_bps) +
              " bps (it makes 2000000 / (n + 1) bps, n = 0..254, within 3 %, at most 1000000)");
  b.return_delay_us = r.int_in("return_delay_us", b.return_delay_us, 0, 508);
  require(r, "return_delay_us", b.return_delay_us % 2 == 0,
          "the return delay counts 2 us a unit: must be even, got " +
              std::to_string(b.return_delay_us));
  b.reply_margin_us = r.int_in("reply_margin_us", b.reply_margin_us, 0, 1'000'000);
  b.echo = r.boolean("echo", b.echo);
  const YAML::Node pin = r.get("direction_pin");
  if (pin.IsDefined() && !(pin.IsScalar() && pin.Scalar() == "none")) {
    b.direction_pin_gpio = static_cast<int>(r.integer("direction_pin", 0, 0, 4095));
  }
  b.retries = r.int_in("retries", b.retries, 0, 10);
  return b;
}

LoopConfig read_loop(const Ctx& ctx, const YAML::Node& root, const LimitsConfig& limits) {
  const MapReader r(ctx, root["loop"], "loop", "loop");
  LoopConfig l;
  l.rate_hz = r.number("rate_hz", l.rate_hz);
  require(r, "rate_hz", l.rate_hz > 0.0 && l.rate_hz <= 1000.0,
          "must be in (0, 1000] Hz, got " + fmt_num(l.rate_hz));
  l.on_fault = r.choice("on_fault", 0, {"hold", "relax"}) == 0 ? OnFault::kHold : OnFault::kRelax;
  l.missed_deadline_budget =
      r.int_in("missed_deadline_budget", l.missed_deadline_budget, 1, 1'000'000);
  l.overload_time_s = r.number("overload_time_s", l.overload_time_s);
  require(r, "overload_time_s", l.overload_time_s > 0.0,
          "must be > 0 s, got " + fmt_num(l.overload_time_s));
  l.approach_speed_dps = r.number("approach_speed_dps", l.approach_speed_dps);
  require(r, "approach_speed_dps",
          l.approach_speed_dps > 0.0 && l.approach_speed_dps <= limits.max_joint_speed_dps,
          "must be > 0 and <= limits.max_joint_speed_dps (" + fmt_num(limits.max_joint_speed_dps) +
              " deg/s), got " + fmt_num(l.approach_speed_dps));
  l.feedback = r.choice("feedback", 0, {"full", "round-robin"}) == 0 ? Feedback::kFull
                                                                     : Feedback::kRoundRobin;
  l.max_tracking_error_deg = r.number("max_tracking_error_deg", l.max_tracking_error_deg);
  require(r, "max_tracking_error_deg",
          l.max_tracking_error_deg > 0.0 && l.max_tracking_error_deg <= 300.0,
          "must be in (0, 300] deg, got " + fmt_num(l.max_tracking_error_deg));
  l.tracking_fault_s = r.number("tracking_fault_s", l.tracking_fault_s);
  require(r, "tracking_fault_s", l.tracking_fault_s > 0.0,
          "must be > 0 s, got " + fmt_num(l.tracking_fault_s));
  // A gap of the loop longer than this is a fault (the trajectory is never resumed where the
  // clock jumped to). Default: kDefaultMaxStallS, at least kDefaultMaxStallPeriods periods.
  // (Rates below 0.2 Hz, which the run refuses anyway, leave 10 s as the only value.)
  constexpr double kMaxStallLimitS = 10.0;
  const double period_s = l.rate_hz > 0.0 ? 1.0 / l.rate_hz : 1.0;
  const double lowest = std::min(2.0 * period_s, kMaxStallLimitS);
  l.max_stall_s = r.number(
      "max_stall_s",
      std::min(kMaxStallLimitS, std::max(kDefaultMaxStallS, kDefaultMaxStallPeriods * period_s)));
  require(r, "max_stall_s", l.max_stall_s >= lowest && l.max_stall_s <= kMaxStallLimitS,
          "must be at least two loop periods (" + fmt_num(lowest) +
              " s at loop.rate_hz) and at most 10 s, got " + fmt_num(l.max_stall_s));
  return l;
}

SimConfig read_sim(const Ctx& ctx, const YAML::Node& root) {
  const MapReader r(ctx, root["sim"], "sim", "sim");
  SimConfig s;
  s.backend = r.choice("backend", 0, {"simple", "physics"}) == 0 ? SimBackend::kSimple
                                                                 : SimBackend::kPhysics;
  s.seed =
      static_cast<std::uint64_t>(r.integer("seed", 1, 0, std::numeric_limits<long long>::max()));
  return s;
}

// tune.bounds.KEY: a list [lo, hi] of two finite numbers, lo < hi; whether the box lies within
// the limits is the tuner's check (it names the limit).
std::optional<std::pair<double, double>> read_bound(const MapReader& r, std::string_view key) {
  const YAML::Node n = r.get(key);
  if (!n.IsDefined() || n.IsNull()) return std::nullopt;
  if (!n.IsSequence() || n.size() != 2) {
    r.ctx().fail(Kind::kWrongType, n, r.child(key),
                 "expected a list [lo, hi] of two numbers, got " + describe_node(n));
  }
  const double lo = r.number_of(n[0], r.child(key) + "[0]");
  const double hi = r.number_of(n[1], r.child(key) + "[1]");
  require(r, key, lo < hi,
          "the lower bound must be below the upper one, got [" + fmt_num(lo) + ", " + fmt_num(hi) +
              "]");
  return std::make_pair(lo, hi);
}

TuneConfig read_tune(const Ctx& ctx, const YAML::Node& root) {
  const MapReader r(ctx, root["tune"], "tune", "tune");
  TuneConfig t;
  t.duration_s = r.number("duration", t.duration_s);
  require(r, "duration", t.duration_s > 0.0, "must be > 0 s, got " + fmt_num(t.duration_s));
  t.settle_s = r.number("settle", t.settle_s);
  require(r, "settle", t.settle_s >= 0.0, "must be >= 0 s, got " + fmt_num(t.settle_s));
  t.robust = r.boolean("robust", t.robust);
  const MapReader b(ctx, r.get("bounds"), "tune.bounds", "tune.bounds");
  t.bounds.alpha_rad = read_bound(b, "alpha");
  t.bounds.kn = read_bound(b, "kn");
  t.bounds.wave_speed_mps = read_bound(b, "wave_speed");
  return t;
}

// `crossing:` how the loop runs a crossing (absent: no stride, the plain wave over a terrain).
CrossingConfig read_crossing(const Ctx& ctx, const YAML::Node& root, const Config& c) {
  const MapReader r(ctx, root["crossing"], "crossing", "crossing");
  CrossingConfig x;
  const YAML::Node stride = r.get("stride");
  if (stride.IsDefined() && !stride.IsNull()) {
    x.stride_m = r.number("stride", 0.0);
    require(r, "stride", *x.stride_m > 0.0 && *x.stride_m < 10.0,
            "must be > 0 m per wave cycle (and below 10 m), got " + fmt_num(*x.stride_m));
  }
  x.tolerance = r.number("tolerance", x.tolerance);
  require(
      r, "tolerance", x.tolerance >= 0.0 && x.tolerance <= 0.9,
      "must be within 0..0.9 (a fraction of the estimated travel), got " + fmt_num(x.tolerance));
  x.margin_m = r.number("margin", x.margin_m);
  require(r, "margin", x.margin_m >= 0.0 && x.margin_m <= 1.0,
          "must be within 0..1 m, got " + fmt_num(x.margin_m));
  x.ramp_s = r.number("ramp", x.ramp_s);
  require(r, "ramp", x.ramp_s > 0.0 && x.ramp_s <= 60.0,
          "must be > 0 s (and at most 60 s), got " + fmt_num(x.ramp_s));
  x.lift_deg = r.number("lift_deg", x.lift_deg);
  const double half = 0.5 * c.limits.joint_range_deg;
  require(r, "lift_deg", x.lift_deg > 0.0 && x.lift_deg <= half,
          "must be within (0, " + fmt_num(half) + "] deg (half of limits.joint_range_deg), got " +
              fmt_num(x.lift_deg));
  x.gap_lift_deg = r.number("gap_lift_deg", x.gap_lift_deg);
  require(r, "gap_lift_deg", x.gap_lift_deg >= 0.0 && x.gap_lift_deg <= half,
          "must be within [0, " + fmt_num(half) + "] deg (half of limits.joint_range_deg), got " +
              fmt_num(x.gap_lift_deg));
  x.lift_links = r.int_in("lift_links", x.lift_links, 1, c.robot.links - 1);
  return x;
}

// The console (off by default): no section, or `listen: null`, means no server. The token, when
// given, must be long enough to guess no faster than the random one and safe in a header.
HttpConfig read_http(const Ctx& ctx, const YAML::Node& root, const LoopConfig& loop) {
  const MapReader r(ctx, root["http"], "http", "http");
  HttpConfig h;
  const YAML::Node listen = r.get("listen");
  if (listen.IsDefined() && !listen.IsNull()) {
    if (!listen.IsScalar()) {
      ctx.fail(Kind::kWrongType, listen, "http.listen",
               "expected [ADDR:]PORT, got " + describe_node(listen));
    }
    auto l = parse_http_listen(listen.Scalar());
    if (!l) ctx.fail(Kind::kBadValue, listen, "http.listen", l.error());
    h.listen = *l;
  }
  h.token = r.string("token", "");
  if (r.has("token")) {
    require(r, "token", h.token.size() >= 16 && h.token.size() <= 128,
            "must be 16..128 characters, got " + std::to_string(h.token.size()));
    const bool plain =
        std::all_of(h.token.begin(), h.token.end(), [](char ch) { return ch > ' ' && ch < 127; });
    require(r, "token", plain, "must be printable ASCII without spaces");
  }
  if (!r.has("stream_hz")) {
    // The default, never faster than the loop it is decimated from.
    h.stream_hz = std::min(h.stream_hz, loop.rate_hz);
    return h;
  }
  h.stream_hz = r.number("stream_hz", h.stream_hz);
  require(r, "stream_hz", h.stream_hz > 0.0 && h.stream_hz <= 100.0,
          "must be in (0, 100] Hz, got " + fmt_num(h.stream_hz));
  require(r, "stream_hz", h.stream_hz <= loop.rate_hz,
          "must be <= loop.rate_hz (" + fmt_num(loop.rate_hz) +
              " Hz: the stream is decimated from the loop), got " + fmt_num(h.stream_hz));
  return h;
}

[[noreturn]] void override_error(const std::string& text, std::string key, std::string msg) {
  ConfigError e;
  e.kind = Kind::kOverride;
  e.override_text = text;
  e.key = std::move(key);
  e.message = std::move(msg);
  throw Failure{e};
}

// Applies one "a.b.c=value" to the tree; returns the normalised path ("servos[2].id").
std::string apply_override(YAML::Node& root, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) override_error(text, "", "expected key=value");
  const std::string key = text.substr(0, eq);
  const std::string value_text = text.substr(eq + 1);
  if (key.empty()) override_error(text, "", "empty key (expected key=value)");
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const auto& p : parts) {
    if (p.empty()) override_error(text, key, "empty component in a dotted key");
    if (const auto b = p.find('['); b != std::string::npos) {
      // servos[0].id: the list index is a component of its own.
      std::string hint = p.substr(0, b);
      const auto e = p.find(']', b);
      if (e != std::string::npos) hint += "." + p.substr(b + 1, e - b - 1);
      override_error(text, key,
                     "a list item is a dotted component: write " + hint + ".<key>, not " + p);
    }
  }
  YAML::Node value;
  try {
    value = YAML::Load(value_text);
  } catch (const YAML::Exception& ex) {
    override_error(text, key, "value is not YAML: " + ex.msg);
  }
  // Walk to the parent with reset() (yaml-cpp's operator= on a Node would overwrite the node
  // it refers to, not rebind the handle).
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  YAML::Node cur;
  cur.reset(root);
  std::string path;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const bool last = i + 1 == parts.size();
    if (cur.IsSequence()) {
      const auto idx = to_int(p);
      if (!idx || *idx < 0 || static_cast<std::size_t>(*idx) >= cur.size()) {
        override_error(text, path,
                       "'" + p + "' is not an index of this list (0.." +
                           std::to_string(cur.size() == 0 ? 0 : cur.size() - 1) + ")");
      }
      path += "[" + p + "]";
      const auto u = static_cast<std::size_t>(*idx);
      if (last) {
        cur[u] = value;
        return path;
      }
      const YAML::Node next = cur[u];
      cur.reset(next);
      continue;
    }
    path += (path.empty() ? "" : ".") + p;
    if (!cur.IsMap()) {
      if (cur.IsNull()) {
        cur = YAML::Node(YAML::NodeType::Map);  // an empty section: becomes a mapping
      } else {
        override_error(text, key, "cannot set '" + p + "' inside " + describe_node(cur));
      }
    }
    if (last) {
      cur[p] = value;
      return path;
    }
    if (!cur[p].IsDefined()) cur[p] = YAML::Node(YAML::NodeType::Map);
    const YAML::Node next = cur[p];  // copy construction binds the handle (no assignment)
    cur.reset(next);
  }
  return path;
}

// `terrain:` a list of one-key maps {gap: {at, width}} / {step: {at, height}}; checked by the gait
// library's rules (validate(Terrain)) and, for a step, against what the body can reach (the
// crossing planner with the joint range and the balance only; the torque is the plan's check,
// exit 4). Every error names the feature's key and line.
std::vector<TerrainFeatureConfig> read_terrain(const Ctx& ctx, const YAML::Node& root,
                                               const Config& c) {
  const YAML::Node node = root["terrain"];
  std::vector<TerrainFeatureConfig> out;
  if (!node.IsDefined() || node.IsNull()) return out;
  if (!node.IsSequence()) {
    ctx.fail(Kind::kWrongType, node, "terrain",
             "expected a list of {gap: {at, width}} or {step: {at, height}}, got " +
                 describe_node(node));
  }
  std::vector<YAML::Node> size_nodes, at_nodes;
  std::vector<std::string> paths;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = "terrain[" + std::to_string(i) + "]";
    const YAML::Node item = node[i];
    if (!item.IsMap() || item.size() != 1) {
      ctx.fail(
          Kind::kWrongType, item, path,
          "expected one of {gap: {at, width}} or {step: {at, height}}, got " + describe_node(item));
    }
    const MapReader top(ctx, item, path, "terrain[]");
    const bool is_gap = top.has("gap");
    const std::string kind = is_gap ? "gap" : "step";
    const YAML::Node body = top.get(kind);
    if (!body.IsMap()) {
      ctx.fail(Kind::kWrongType, body, path + "." + kind,
               std::string("expected a mapping {at, ") + (is_gap ? "width" : "height") + "}, got " +
                   describe_node(body));
    }
    const MapReader r(ctx, body, path + "." + kind, "terrain[]." + kind);
    TerrainFeatureConfig f;
    f.kind = is_gap ? TerrainFeatureConfig::Kind::kGap : TerrainFeatureConfig::Kind::kStep;
    const char* size_key = is_gap ? "width" : "height";
    f.at_m = r.number("at", std::nullopt);
    f.size_m = r.number(size_key, std::nullopt);
    at_nodes.push_back(r.get("at"));
    size_nodes.push_back(r.get(size_key));
    paths.push_back(path + "." + kind);
    out.push_back(f);
  }
  gait::Terrain t;
  for (const auto& f : out) {
    t.features.push_back({f.kind == TerrainFeatureConfig::Kind::kGap
                              ? gait::TerrainFeature::Kind::kGap
                              : gait::TerrainFeature::Kind::kStep,
                          f.at_m, f.size_m});
  }
  int index = -1;
  if (const auto why = gait::validate(t, &index); why) {
    const auto i = static_cast<std::size_t>(index);
    const bool about_at =
        why->find(".at ") != std::string::npos || why->find("overlaps") != std::string::npos;
    const std::string key =
        paths[i] + (about_at
                        ? ".at"
                        : (out[i].kind == TerrainFeatureConfig::Kind::kGap ? ".width" : ".height"));
    std::string msg = *why;
    // The gait library's message starts with the feature's key: keep only what follows.
    if (const auto sp = msg.find(' '); sp != std::string::npos) msg = msg.substr(sp + 1);
    ctx.fail(Kind::kBadValue, about_at ? at_nodes[i] : size_nodes[i], key, msg);
  }
  // A step the body cannot reach at all, whatever the torque.
  const gait::RobotParams robot = to_gait(c.robot);
  const gait::ContactParams contact = to_gait(c.contact);
  const gait::Limits limits = to_gait(c.limits);
  gait::CrossingOptions reach;
  reach.check_torque = false;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i].kind != TerrainFeatureConfig::Kind::kStep) continue;
    gait::Terrain one;
    one.features.push_back(t.features[i]);
    if (!gait::check_crossing(robot, contact, limits, one, reach).violation) continue;
    const double tallest = gait::tallest_step_m(robot, contact, limits, out[i].size_m > 0, reach);
    ctx.fail(Kind::kBadValue, size_nodes[i], paths[i] + ".height",
             "a step of " + fmt_num(out[i].size_m) + " m is taller than this body can reach (" +
                 (out[i].size_m > 0 ? "up " : "down ") + fmt_num(tallest) +
                 " m at most, by its joint range and balance)");
  }
  return out;
}

// `maneuvers:` a list of one-key maps {lift_head: {at, links, angle_deg, ramp}} /
// {lower_head: {at, ramp}}, in order of `at`, each after the previous one's ramp, lifts and
// lowerings alternating from a lift. Every error names the entry's key and line.
std::vector<ManeuverConfig> read_maneuvers(const Ctx& ctx, const YAML::Node& root,
                                           const Config& c) {
  const YAML::Node node = root["maneuvers"];
  std::vector<ManeuverConfig> out;
  if (!node.IsDefined() || node.IsNull()) return out;
  const std::string shapes = "{lift_head: {at, links}} or {lower_head: {at}}";
  if (!node.IsSequence()) {
    ctx.fail(Kind::kWrongType, node, "maneuvers",
             "expected a list of " + shapes + ", got " + describe_node(node));
  }
  bool lifted = false;
  double free_from = 0;  // the previous entry's blend ends here
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = "maneuvers[" + std::to_string(i) + "]";
    const YAML::Node item = node[i];
    if (!item.IsMap() || item.size() != 1) {
      ctx.fail(Kind::kWrongType, item, path,
               "expected one of " + shapes + ", got " + describe_node(item));
    }
    const MapReader top(ctx, item, path, "maneuvers[]");
    const bool lift = top.has("lift_head");
    const std::string kind = lift ? "lift_head" : "lower_head";
    const YAML::Node body = top.get(kind);
    if (!body.IsMap()) {
      ctx.fail(Kind::kWrongType, body, path + "." + kind,
               std::string("expected a mapping {at") + (lift ? ", links" : "") + "}, got " +
                   describe_node(body));
    }
    const std::string kpath = path + "." + kind;
    const MapReader r(ctx, body, kpath, "maneuvers[]." + kind);
    ManeuverConfig m;
    m.kind = lift ? ManeuverConfig::Kind::kLiftHead : ManeuverConfig::Kind::kLowerHead;
    m.at_s = r.number("at", std::nullopt);
    require(r, "at", std::isfinite(m.at_s) && m.at_s >= 0.0,
            "must be a time >= 0 s (since the gait started), got " + fmt_num(m.at_s));
    if (lift) {
      m.links = r.int_in("links", 0, 1, c.robot.links - 1);
      m.angle_deg = r.number("angle_deg", m.angle_deg);
      const double half = 0.5 * c.limits.joint_range_deg;
      require(r, "angle_deg",
              std::isfinite(m.angle_deg) && m.angle_deg > 0.0 && m.angle_deg <= half,
              "must be in (0, " + fmt_num(half) + "] deg (half of limits.joint_range_deg), got " +
                  fmt_num(m.angle_deg));
    }
    m.ramp_s = r.number("ramp", m.ramp_s);
    require(r, "ramp", std::isfinite(m.ramp_s) && m.ramp_s > 0.0,
            "must be > 0 s, got " + fmt_num(m.ramp_s));
    if (i > 0) {
      require(r, "at", m.at_s >= free_from,
              "must be at or after " + fmt_num(free_from) +
                  " s, the end of the previous maneuver's ramp, got " + fmt_num(m.at_s));
    }
    if (lift && lifted) {
      ctx.fail(Kind::kBadValue, top.get(kind), kpath,
               "the head is lifted already (maneuvers[" + std::to_string(i - 1) +
                   "]): lower_head first");
    }
    if (!lift && !lifted) {
      ctx.fail(Kind::kBadValue, top.get(kind), kpath,
               "the head is not lifted: a lower_head follows a lift_head");
    }
    lifted = lift;
    free_from = m.at_s + m.ramp_s;
    out.push_back(m);
  }
  return out;
}

Config parse_tree(const std::string& file, YAML::Node root,
                  std::span<const std::string> overrides) {
  std::vector<Override> applied;
  for (const auto& o : overrides) applied.push_back({apply_override(root, o), o});
  const Ctx ctx(file, applied);
  if (!root.IsDefined() || root.IsNull()) {
    ctx.fail(Kind::kMissing, root, "", "the configuration is empty (needs robot: and gait:)");
  }
  const MapReader top(ctx, root, "", "");  // unknown top-level sections
  Config c;
  c.source = file;
  c.robot = read_robot(ctx, root);
  c.gait = read_gait(ctx, root, c.robot);
  c.contact = read_contact(ctx, root);
  c.limits = read_limits(ctx, root);
  c.servos = read_servos(ctx, root, c.robot.links);
  c.bus = read_bus(ctx, root);
  c.loop = read_loop(ctx, root, c.limits);
  c.sim = read_sim(ctx, root);
  c.tune = read_tune(ctx, root);
  c.http = read_http(ctx, root, c.loop);
  c.terrain = read_terrain(ctx, root, c);
  c.maneuvers = read_maneuvers(ctx, root, c);
  c.crossing = read_crossing(ctx, root, c);
  for (const auto section : optional_sections()) {
    const YAML::Node n = root[std::string(section)];
    if (!n.IsDefined() || n.IsNull()) c.defaulted_sections.emplace_back(section);
  }
  return c;
}

Result<Config, ConfigError> parse_guarded(const std::string& file, std::string_view text,
                                          std::span<const std::string> overrides) {
  try {
    return parse_tree(file, YAML::Load(std::string(text)), overrides);
  } catch (const Failure& f) {
    return fail(f.error);
  } catch (const YAML::Exception& ex) {
    ConfigError e;
    e.kind = Kind::kSyntax;
    e.file = file;
    e.line = ex.mark.line >= 0 ? ex.mark.line + 1 : 0;
    e.message = "not valid YAML: " + ex.msg;
    return fail(e);
  } catch (const std::exception& ex) {  // e.g. std::bad_alloc: still a value, not a crash
    ConfigError e;
    e.kind = Kind::kIo;
    e.file = file;
    e.message = ex.what();
    return fail(e);
  }
}

}  // namespace

Result<HttpListen, std::string> parse_http_listen(std::string_view text) {
  HttpListen l;
  std::string_view port = text;
  if (const auto colon = text.rfind(':'); colon != std::string_view::npos) {
    const std::string addr(text.substr(0, colon));
    port = text.substr(colon + 1);
    in_addr parsed{};
    if (addr.empty() || inet_pton(AF_INET, addr.c_str(), &parsed) != 1) {
      return fail("'" + addr +
                  "' is not an IPv4 address (e.g. 127.0.0.1, or 0.0.0.0 for every "
                  "interface)");
    }
    l.address = addr;
  }
  const auto p = to_int(port);
  if (!p || *p < 0 || *p > 65535) {
    return fail("expected [ADDR:]PORT with PORT in 0..65535 (0: any free port), got '" +
                std::string(text) + "'");
  }
  l.port = static_cast<int>(*p);
  return l;
}

std::span<const std::string_view> optional_sections() {
  static constexpr std::string_view kSections[] = {"contact", "limits", "servos",
                                                   "bus",     "loop",   "sim"};
  return kSections;
}

Result<Config, ConfigError> parse_config(std::string_view yaml_text, std::string_view source_name,
                                         std::span<const std::string> overrides) {
  return parse_guarded(std::string(source_name), yaml_text, overrides);
}

Result<Config, ConfigError> load_config(const std::string& path,
                                        std::span<const std::string> overrides) {
  // A regular file of at most 1 MiB, decided before it is read (/dev/zero, a FIFO, a 15 MB list).
  auto text = read_input_file(path);
  if (!text) {
    ConfigError e;
    e.kind = Kind::kIo;
    e.file = path;
    e.message = text.error();
    return fail(e);
  }
  return parse_guarded(path, *text, overrides);
}

}  // namespace snake3::config
