#pragma once
// The snake3 YAML configuration (schema: docs/architecture.md, "config"). One file describes a
// robot (geometry, mass), its gait, the ground contact, the limits the planner enforces, the
// servo chain, the bus, the control loop and the simulator. SI units unless a key says
// otherwise (`_deg`, `_dps`, `_us`, `_hz`).
//
// Errors are values: load_config() never throws. A ConfigError names where the problem is
// (file:line, or the `--set` override that caused it), the dotted key (`gait.alpha`,
// `servos[3].id`) and what is wrong (unknown key with a "did you mean", wrong type, impossible
// value, missing required key). Unknown keys are errors, not warnings: a typo in a limit must
// not silently fall back to a default.
//
// Required keys: robot.links, robot.link_length, robot.link_mass, gait.alpha, gait.kn (so the
// sections robot and gait are required). Every other key has the default shown in the schema;
// a whole optional section left out is listed in Config::defaulted_sections. `servos` may be
// omitted (IDs 1..n-1, offset 0, direction +1); when given it must have exactly links - 1 entries,
// joint 1 (head end) first.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "snake3/core/result.hpp"

namespace snake3::config {

enum class LinkEnd { kRounded, kFlat };      // paper section 6.1
enum class Profile { kPaper, kContinuous };  // eq. 49 | constant wave speed with ramps
enum class OnFault { kHold, kRelax };        // what the loop does with the servos on a fault
enum class Feedback { kFull, kRoundRobin };  // read every servo each tick, or one a tick
enum class SimBackend { kSimple, kPhysics };
// Three or more supports at once make the load split statically indeterminate:
// the paper's two outermost supports, or the least-squares split over all of them.
enum class SupportRule { kOutermost, kMinimumNorm };

[[nodiscard]] std::string_view to_string(LinkEnd v);
[[nodiscard]] std::string_view to_string(Profile v);
[[nodiscard]] std::string_view to_string(OnFault v);
[[nodiscard]] std::string_view to_string(Feedback v);
[[nodiscard]] std::string_view to_string(SimBackend v);
[[nodiscard]] std::string_view to_string(SupportRule v);

// The longest robot.name (in characters; it is shown in the logs and by the console).
inline constexpr std::size_t kMaxNameChars = 64;

// Empty when `s` is valid UTF-8 without control characters and at most max_chars characters;
// otherwise what is wrong ("is not valid UTF-8 (byte 0xFF at offset 0)").
[[nodiscard]] std::optional<std::string> check_text(std::string_view s, std::size_t max_chars);
// `s` with every byte that is not printable UTF-8 written as \xNN (for messages quoting input).
[[nodiscard]] std::string printable(std::string_view s);

struct RobotConfig {
  std::string name = "unnamed";       // valid UTF-8, printable, at most kMaxNameChars
  int links = 0;                      // n, 2..gait::kMaxLinks (32)
  std::vector<double> link_length_m;  // n entries (a scalar in the file is repeated)
  std::vector<double> link_mass_kg;   // n entries
  std::vector<double> com_offset_m;   // n entries, from the link's rear joint; default l/2
  std::vector<double> inertia_kgm2;   // n entries, about the link's CoM; default m l^2 / 12
  double width_m = 0.075;
  double height_m = 0.060;
  double joint_axis_height_m = 0.030;  // above the link's bottom, <= height
  LinkEnd link_end = LinkEnd::kRounded;

  [[nodiscard]] double total_length_m() const;
  [[nodiscard]] double total_mass_kg() const;
};

struct GaitConfig {
  double alpha_rad = 0.0;      // initial winding angle, 0 < alpha < pi
  double kn = 0.0;             // number of waves on the body, > 0
  double body_length_m = 0.0;  // L; defaults to the sum of the link lengths
  Profile profile = Profile::kContinuous;
  double duration_s = 20.0;      // paper: T of eq. 49 (> 0); continuous: run length, 0 = forever
  double accel_mps2 = 0.0625;    // paper: a of eq. 49 (> 0)
  double wave_speed_mps = 0.05;  // continuous: s-dot (sign = direction, > 0 head first), != 0
  double ramp_s = 2.0;           // continuous: amplitude ramp at start and stop, > 0
};

struct ContactConfig {
  double mu = 0.3;  // Coulomb friction coefficient (eq. 28), >= 0
  double gravity_mps2 = 9.81;
  SupportRule support_rule = SupportRule::kOutermost;  // `outermost | minimum-norm`
  double touch_tolerance_m = 1e-3;  // a body point this close to the ground line touches it
};

struct LimitsConfig {
  double joint_range_deg = 125.0;  // travel between adjacent links (+-62.5 deg about straight)
  double max_joint_speed_dps = 360.0;
  double max_torque_nm = 1.5;  // AX-12 stall torque
  double torque_margin = 0.0;  // fraction of max torque kept in reserve, [0, 1)
  bool check_stability = true;
};

struct ServoConfig {
  int id = 0;         // Dynamixel ID, 0..253, unique
  int offset = 0;     // position units added to 512 (the straight pose); 512 + offset in 0..1023
  int direction = 1;  // +1 or -1: sign between our joint angle and the servo's position
};

struct BusConfig {
  int baud_bps = 1'000'000;  // must be one the AX-12 can make: 2 Mbps / (register + 1), +-3 %
  int return_delay_us = 0;   // 0..508, even (the register counts 2 us)
  int reply_margin_us = 200;
  bool echo = false;                      // the adapter hears its own bytes (half duplex)
  std::optional<int> direction_pin_gpio;  // none = no direction pin (auto-direction adapter)
  int retries = 2;                        // for idempotent reads, 0..10
};

struct LoopConfig {
  double rate_hz = 100.0;  // (0, 1000]
  OnFault on_fault = OnFault::kHold;
  int missed_deadline_budget = 10;  // late ticks in a row before it is a fault, >= 1
  double overload_time_s = 0.5;     // load above the torque limit this long = overload, > 0
  // Tracking: |present - commanded| beyond what the servo's lag explains (planned speed x one
  // feedback period plus the wire), above this bound for tracking_fault_s, is a fault. 15 deg is
  // the AX-12's compliance band (margin 1 + slope 32 units = 9.7 deg, its deflection at full
  // torque) with half again for the speed controller; (0, 300].
  double max_tracking_error_deg = 15.0;
  double tracking_fault_s = 0.2;     // > 0
  double approach_speed_dps = 30.0;  // moving to the first pose, (0, max_joint_speed_dps]
  Feedback feedback = Feedback::kFull;
  // A tick that starts this long after its slot (the process stopped, the host swapping or
  // stalled) is a fault ("loop stalled for ..."): the trajectory is never resumed where the
  // clock jumped to. [2 periods, 10] s; default kDefaultMaxStallS, at least
  // kDefaultMaxStallPeriods periods at low rates.
  double max_stall_s = 0.1;
};
inline constexpr double kDefaultMaxStallS = 0.1;
inline constexpr double kDefaultMaxStallPeriods = 3.0;

struct SimConfig {
  SimBackend backend = SimBackend::kSimple;
  std::uint64_t seed = 1;
};

// `snake3 tune` (docs/tuner.md): the search box of the gait keys and how one candidate is run.
// Only the tuner reads it; an absent section is not listed in Config::defaulted_sections.
struct TuneBounds {
  // [lo, hi] of gait.alpha (rad), gait.kn and gait.wave_speed (m/s); empty optional = the
  // default box derived from the limits (docs/tuner.md, "Bounds").
  std::optional<std::pair<double, double>> alpha_rad, kn, wave_speed_mps;
};
struct TuneConfig {
  double duration_s = 20.0;  // gait time of one candidate's physics run (= run --duration), > 0
  // The steady-speed window starts this long after the start ramp (s, >= 0) and ends where the
  // stop ramp begins: [gait.ramp + settle, duration - gait.ramp] of gait time.
  double settle_s = 1.0;
  // Every candidate is judged on several bodies sampled around the model (link masses, floor
  // friction, a weaker servo; docs/tuner.md, "Robust tuning"), the worst case counting.
  bool robust = false;
  TuneBounds bounds;
};

// The operator console (`snake3 run --http`, docs/console.md). Off unless `listen` is set.
struct HttpListen {
  std::string address = "127.0.0.1";  // IPv4 dotted quad; 0.0.0.0 = every interface
  int port = 0;                       // 0..65535; 0 = an ephemeral port chosen at start
};
struct HttpConfig {
  std::optional<HttpListen> listen;  // none (the default) = no console
  std::string token;                 // "" = 128 random bits made at start
  double stream_hz = 25.0;           // GET /api/telemetry's rate, (0, 100] and <= loop.rate_hz
};

// "[ADDR:]PORT" (ADDR defaults to 127.0.0.1) as `http.listen` and `--http` take it; the message
// of what is wrong otherwise.
[[nodiscard]] Result<HttpListen, std::string> parse_http_listen(std::string_view text);

// `terrain:` (docs/terrain.md): features along the direction of travel, in metres from the head
// tip's start, in order and not overlapping; absent or empty = the flat floor.
//   - {gap: {at: 0.30, width: 0.15}}    a trench (no floor) over [at, at + width)
//   - {step: {at: 0.80, height: 0.03}}  the floor rises (+) or falls (-) by height from at on
struct TerrainFeatureConfig {
  enum class Kind { kGap, kStep };
  Kind kind = Kind::kGap;
  double at_m = 0;    // > 0
  double size_m = 0;  // gap: width > 0; step: height != 0, within what the body can reach
};

// `maneuvers:` (docs/terrain.md): what the loop runs besides the wave, at gait time `at` (s since
// the gait started), in order, each after the previous one's blend; absent = the wave only.
//   - {lift_head: {at: 2.0, links: 2}}   raise the front links (angle 30 deg, ramp 1.5 s unless
//                                        angle_deg / ramp are given) and hold them lifted
//   - {lower_head: {at: 12.0}}           lower them back into the wave (ramp 1.5 s or `ramp`)
// Lifts and lowerings alternate, starting with a lift. Whether the servos can hold the lift is
// the plan's check (exit 4).
struct ManeuverConfig {
  enum class Kind { kLiftHead, kLowerHead };
  Kind kind = Kind::kLiftHead;
  double at_s = 0;        // >= 0
  int links = 0;          // lift_head: 1 .. robot.links - 1
  double angle_deg = 30;  // lift_head: (0, limits.joint_range_deg / 2]
  double ramp_s = 1.5;    // > 0
};

// `crossing:` (docs/terrain.md, "The crossing the loop runs"): how the loop runs a crossing of
// the terrain. The robot has no position sensor: the head's travel is estimated as `stride` per
// wave cycle (calibrated on a run over a feature: the physics summary's stride line); absent or
// null = not calibrated, and the loop runs
// the plain wave over the terrain (said at start-up).
struct CrossingConfig {
  std::optional<double> stride_m;  // > 0, m per wave cycle at full amplitude
  double tolerance = 0.05;         // the estimate's relative error allowed for, [0, 0.9]
  double margin_m = 0.03;          // m beyond the tolerance before and after a feature, >= 0
  double ramp_s = 1.0;             // s, each joint's blend into and out of its hold, > 0
  double lift_deg = 25;            // a step: the head's lift, (0, limits.joint_range_deg / 2]
  int lift_links = 1;              // links lifted (gap and step), 1 .. robot.links - 1
  double gap_lift_deg = 25;        // a gap: the head's lift as it reaches across, [0, half range]
};

struct Config {
  std::string source;  // the file it came from ("" for text parsed directly)
  RobotConfig robot;
  GaitConfig gait;
  ContactConfig contact;
  LimitsConfig limits;
  std::vector<ServoConfig> servos;  // links - 1 entries, joint 1 (head end) first
  BusConfig bus;
  LoopConfig loop;
  SimConfig sim;
  TuneConfig tune;
  HttpConfig http;
  std::vector<TerrainFeatureConfig> terrain;  // empty = the flat floor
  std::vector<ManeuverConfig> maneuvers;      // empty = the wave only
  CrossingConfig crossing;
  // The optional sections absent from the file (or empty), in schema order, e.g. {"limits",
  // "loop"}: each took the defaults of the schema. The firmware logs them at start-up, so a
  // forgotten section is seen, not silently replaced. robot and gait are required (an error).
  std::vector<std::string> defaulted_sections;
};

// The top-level sections that may be left out, in schema order: contact, limits, servos, bus,
// loop, sim (docs/architecture.md, "config", lists their defaults).
[[nodiscard]] std::span<const std::string_view> optional_sections();

struct ConfigError {
  enum class Kind {
    kIo,          // the file cannot be read
    kSyntax,      // not YAML
    kUnknownKey,  // a key the schema does not have
    kDuplicateKey,
    kWrongType,  // e.g. a string where a number belongs
    kBadValue,   // impossible: links < 2, negative length, duplicate servo ID, ...
    kMissing,    // a required key is absent
    kOverride,   // a malformed --set (no '=', empty key, a path through a scalar)
  };
  Kind kind = Kind::kBadValue;
  std::string file;           // the YAML file ("" when the value came from an override)
  int line = 0;               // 1-based line in `file`, 0 when unknown
  std::string override_text;  // the `key=value` text of the --set that supplied the value, or ""
  std::string key;            // dotted key: "gait.alpha", "servos[2].id"
  std::string message;        // what is wrong, e.g. "expected a number, got 'abc'"

  // "configs/fum-snake3.yaml:12: gait.alpha: expected a number, got 'abc'" or
  // "--set gait.alpha=abc: gait.alpha: expected a number, got 'abc'".
  [[nodiscard]] std::string describe() const;
};

[[nodiscard]] std::string_view to_string(ConfigError::Kind k);

// Reads and validates `path`, applying `overrides` ("dotted.key=value", the value parsed as
// YAML, so lists and maps work: "robot.link_length=[0.1, 0.2]"; sequence items by index:
// "servos.2.id=7") on top before validation.
[[nodiscard]] Result<Config, ConfigError> load_config(const std::string& path,
                                                      std::span<const std::string> overrides = {});

// The same for YAML text already in memory; `source_name` is used as the file name in errors.
[[nodiscard]] Result<Config, ConfigError> parse_config(std::string_view yaml_text,
                                                       std::string_view source_name,
                                                       std::span<const std::string> overrides = {});

}  // namespace snake3::config
