#pragma once
// Parameters of the gait library (docs/architecture.md, "gait"): the robot's links, the gait,
// the ground contact and the limits the planner enforces. SI units throughout; names carry the
// unit (_m, _kg, _rad, _s, _nm, _deg, _dps).
//
// Joint numbering used by every output of this library ("our numbering"): joint i (1-based,
// i = 1..n-1) sits between link i and link i+1, link 1 being the head. Arrays indexed by joint
// use index i-1. The paper numbers joints by the points of its eq. 9 (its joint k sits between
// links k-1 and k), so paper joint k = our joint k-1: use to_paper_joint()/from_paper_joint().
#include <optional>
#include <string>
#include <vector>

namespace snake3::gait {

// Largest chain the fixed-size per-sample storage holds (the paper simulates 16 links, the
// robot has 9).
inline constexpr int kMaxLinks = 32;
inline constexpr int kMaxJoints = kMaxLinks - 1;
inline constexpr int kMaxPoints = kMaxLinks + 1;  // head tip, n-1 joints, tail tip (eq. 9)

[[nodiscard]] constexpr int to_paper_joint(int our_joint) {
  return our_joint + 1;
}
[[nodiscard]] constexpr int from_paper_joint(int paper_joint) {
  return paper_joint - 1;
}

struct RobotParams {
  int links = 0;                      // n, 2..kMaxLinks
  std::vector<double> link_length_m;  // l_i, n entries
  std::vector<double> link_mass_kg;   // m_i, n entries
  std::vector<double> com_offset_m;   // d_i: CoM distance from the link's front point P_i (eq. 15)
  std::vector<double> inertia_kgm2;   // I_i about the link's CoM

  // n equal uniform slender rods (the paper's model): d = l/2, I = m l^2 / 12.
  [[nodiscard]] static RobotParams uniform_rods(int links, double link_length_m,
                                                double link_mass_kg);
  [[nodiscard]] double total_length_m() const;
  [[nodiscard]] double total_mass_kg() const;
};

enum class Profile {
  kPaper,       // eq. 49: s-ddot = a, 0, -a over [0, T/10), [T/10, 9T/10), [9T/10, T)
  kContinuous,  // constant s-dot, amplitude ramped in and out smoothly (no joint jerk)
};

struct GaitParams {
  double alpha_rad = 0.5236;  // initial winding angle of the serpenoid curve (eq. 1)
  double kn = 2.0;            // number of waves on the body, K_n
  double body_length_m = 0;   // L of eq. 1; 0 = the sum of the link lengths
  Profile profile = Profile::kContinuous;
  double duration_s = 20.0;      // paper: T of eq. 49; continuous: run length, 0 = forever
  double accel_mps2 = 0.0625;    // paper: a of eq. 49
  double wave_speed_mps = 0.05;  // continuous: s-dot; > 0 crawls head first
  double ramp_s = 2.0;           // continuous: amplitude ramp at start and at stop
};

// Three or more points within ContactParams::touch_tolerance_m of the support line make the
// split of the load statically indeterminate; the rule chooses the split
// (docs/paper-corrections.md, C19, with its effect on the torques).
enum class SupportRule {
  kOutermost,    // the paper's model: only the two outermost touching points carry the load
  kMinimumNorm,  // every touching point carries load: the least-squares split, which is that of
                 // a rigid body on a uniform elastic (Winkler) ground
};

struct ContactParams {
  double mu = 0.3;             // Coulomb coefficient of eq. 28 (sticking and sliding alike)
  double gravity_mps2 = 9.81;  // g
  SupportRule rule = SupportRule::kOutermost;
  double touch_tolerance_m = 1e-3;  // a point this close to the ground line touches it
};

struct Limits {
  double joint_range_deg = 125;      // travel between adjacent links: |phi| <= range / 2
  double max_joint_speed_dps = 360;  // |phi-dot|
  double max_torque_nm = 1.5;        // AX-12 stall torque
  double torque_margin = 0.0;        // fraction of max_torque_nm the planner keeps in reserve
  bool check_stability = true;       // CoM between the outermost supports (section 6.2)

  [[nodiscard]] double usable_torque_nm() const { return max_torque_nm * (1.0 - torque_margin); }
};

// The numbers a real snake robot and its gait can have (docs/architecture.md, "Ranges"). The
// library computes a wider domain (validate()), but a number outside these is a typing mistake,
// not a robot: the configuration refuses it naming the key, and so does the operator console.
struct Ranges {
  static constexpr double kLinkLengthMinM = 0.01;  // a link: 1 cm .. 1 m
  static constexpr double kLinkLengthMaxM = 1.0;
  static constexpr double kLinkMassMinKg = 0.001;  // 1 g .. 10 kg
  static constexpr double kLinkMassMaxKg = 10.0;
  static constexpr double kAlphaMaxRad = 1.5707963267948966;  // (0, pi/2]: 90 deg
  static constexpr double kKnMin = 0.5;  // K_n in [0.5, links / 2]: at least two links a wave
  static constexpr double kWaveSpeedMinMps = 0.001;  // |s-dot|: 1 mm/s .. 1 m/s
  static constexpr double kWaveSpeedMaxMps = 1.0;
  static constexpr double kAccelMinMps2 = 0.001;  // paper a: 1 mm/s^2 .. 1 m/s^2
  static constexpr double kAccelMaxMps2 = 1.0;
  static constexpr double kRampMinS = 0.05;  // continuous ramp: 50 ms .. 60 s
  static constexpr double kRampMaxS = 60.0;
  static constexpr double kDurationMaxS = 1e7;         // continuous run length (0 = forever)
  static constexpr double kPaperDurationMaxS = 3600;   // paper T
  static constexpr double kBodyLengthMinRatio = 0.25;  // L within 0.25 .. 4 x the links' sum
  static constexpr double kBodyLengthMaxRatio = 4.0;
  [[nodiscard]] static constexpr double kn_max(int links) { return 0.5 * links; }
};

// Empty when the parameters describe a chain and gait the library can compute; otherwise a
// message naming the offending field (e.g. "robot.link_mass[3] must be > 0").
[[nodiscard]] std::optional<std::string> validate(const RobotParams& robot);
[[nodiscard]] std::optional<std::string> validate(const RobotParams& robot, const GaitParams& gait);
[[nodiscard]] std::optional<std::string> validate(const ContactParams& contact);
[[nodiscard]] std::optional<std::string> validate(const Limits& limits);

// Empty when every number is within Ranges (after validate()); otherwise a message naming the
// configuration key and the range ("gait.kn must be in 0.5..4.5 (links / 2), got 1e+20").
[[nodiscard]] std::optional<std::string> validate_ranges(const RobotParams& robot,
                                                         const GaitParams& gait);

}  // namespace snake3::gait
