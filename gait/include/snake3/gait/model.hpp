#pragma once
// The planar n-link body of the paper (sections 3-4 and the Appendix), corrected where the print
// is wrong (docs/paper-corrections.md): kinematics of the points and link centres of mass
// (eqs. 9-27), the Lagrange form BT = M(theta) q'' + H + F + G + S (eq. 40), the inverse
// dynamics of eqs. 41-48, the paper's normal forces (eqs. 29-30), energies, and a second,
// independent formulation (Newton-Euler, link by link) used to validate the first.
//
// Frame: x horizontal, z up, the body in the x-z plane; theta_i is link i's angle from +x toward
// +z. Link i runs from point P_i to P_{i+1} (eq. 9: P_1 = (x_b, z_b) is the head tip, P_{n+1}
// the tail tip), so a straight body at theta = 0 lies along +x from the head and head-first
// progress is toward -x. Internally 0-based: link j = 0..n-1, point p = 0..n, joint k = 0..n-2
// (our joint k+1, between link k and link k+1, at point k+1; positive tau_k drives phi_k =
// theta_{k+1} - theta_k up).
//
// Generalized coordinates (eq. 31), 0-based: q = [theta_0..theta_{n-1}, x_b, z_b].
// All functions are allocation-free (fixed-capacity Eigen storage sized by kMaxLinks).
#include <Eigen/Core>
#include <array>

#include "snake3/gait/params.hpp"

namespace snake3::gait {

inline constexpr int kMaxCoords = kMaxLinks + 2;
using VecQ = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCoords, 1>;
using MatQ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCoords, kMaxCoords>;

struct Vec2 {
  double x = 0;
  double z = 0;
};

// q, q-dot, q-ddot (eq. 31).
struct BodyState {
  int links = 0;
  std::array<double, kMaxLinks> theta_rad{};
  std::array<double, kMaxLinks> dtheta_radps{};
  std::array<double, kMaxLinks> ddtheta_radps2{};
  Vec2 rb_m, drb_mps, ddrb_mps2;  // the head tip P_1 = (x_b, z_b)
};

struct BodyKinematics {
  int links = 0;
  std::array<Vec2, kMaxPoints> p, dp, ddp;  // points P_1..P_{n+1} (eqs. 9-14)
  std::array<Vec2, kMaxLinks> c, dc, ddc;   // link CoMs (eqs. 15-20, 19-20 corrected)
  Vec2 com, dcom, ddcom;                    // body CoM (eqs. 21-27, 22-27 corrected)
};

// Ground forces at points of the chain: fx (friction, eq. 28) and nz (normal) at point `point`.
struct ContactForces {
  int count = 0;
  std::array<int, kMaxPoints> point{};
  std::array<double, kMaxPoints> fx_n{};
  std::array<double, kMaxPoints> nz_n{};
};

// The terms of eq. 40 at one state (the Appendix, corrected).
struct LagrangeTerms {
  MatQ M;  // (n+2) x (n+2), symmetric positive definite
  VecQ H;  // centrifugal (the Coriolis terms vanish in absolute angles)
  VecQ G;  // gravity
  VecQ F;  // friction forces
  VecQ S;  // supporting (normal) forces
};

// Result of the Newton-Euler recursion from the tail: the joint torques and what is left over
// at the head (the force and torque an external agent would have to apply to link 1 for the
// given motion and ground forces; zero when the motion is dynamically consistent).
struct NewtonEulerResult {
  int joints = 0;
  std::array<double, kMaxJoints> tau_nm{};
  Vec2 head_force_n;
  double head_torque_nm = 0;
};

class BodyModel {
 public:
  explicit BodyModel(const RobotParams& robot, double gravity_mps2);

  [[nodiscard]] int links() const { return n_; }
  [[nodiscard]] double total_mass_kg() const { return mtot_; }
  [[nodiscard]] double gravity_mps2() const { return g_; }
  [[nodiscard]] double length_m(int j) const { return l_[idx(j)]; }
  // m_j d_j + l_j (m_{j+1} + ... + m_{n-1}): the first moment that recurs in the Appendix.
  [[nodiscard]] double first_moment(int j) const { return mu_[idx(j)]; }

  void kinematics(const BodyState& q, BodyKinematics& out) const;
  // Position, velocity and acceleration of one point only (eqs. 9-14).
  void point(const BodyState& q, int p, Vec2& pos, Vec2& vel, Vec2& acc) const;

  void lagrange_terms(const BodyState& q, const ContactForces& f, LagrangeTerms& out) const;
  // M q'' + H + F + G + S - B tau (eq. 40 moved to one side); zero for a consistent motion.
  void residual(const BodyState& q, const ContactForces& f, const double* tau_nm, VecQ& out) const;

  // Kinetic (eq. 36, with CoM velocities) and potential (eq. 38) energy.
  [[nodiscard]] double kinetic_energy(const BodyState& q) const;
  [[nodiscard]] double potential_energy(const BodyState& q) const;

  // The second formulation: Newton-Euler link by link from the tail (independent of the
  // Appendix's matrices; shares only the kinematics).
  void newton_euler(const BodyState& q, const ContactForces& f, NewtonEulerResult& out) const;

 private:
  [[nodiscard]] static std::size_t idx(int j) { return static_cast<std::size_t>(j); }
  int n_;
  double g_;
  double mtot_ = 0;
  std::array<double, kMaxLinks> l_{}, m_{}, d_{}, I_{};
  std::array<double, kMaxLinks> msuf_{};  // m_{j+1} + ... + m_{n-1}
  std::array<double, kMaxLinks> mu_{};    // m_j d_j + l_j msuf_j
};

// Eq. 48 (with eq. 45's ^pH read as ^qH and eq. 44-45's N theta-dot read as N r_b'', C16): given
// theta, theta-dot, the shape acceleration phi'' and the ground forces, the joint torques and
// the head's angular acceleration; then r_b'' from eq. 47. `q.ddtheta` and `q.ddrb` are
// ignored on input.
struct Eq48Result {
  int joints = 0;
  std::array<double, kMaxJoints> tau_nm{};
  double ddtheta1_radps2 = 0;
  Vec2 ddrb_mps2;
};
void solve_eq48(const BodyModel& model, const BodyState& q, const double* ddphi_radps2,
                const ContactForces& f, Eq48Result& out);

// The paper's normal forces (eqs. 29-30) for two supports at x_cp1 < x_cp2 on the ground
// (z = 0), from the body's CoM position and acceleration: moment balance about cp1 that lumps
// every link's inertia force at the body CoM. First = N_cp1, second = N_cp2.
struct NormalPair {
  double n1 = 0;
  double n2 = 0;
};
[[nodiscard]] NormalPair paper_normal_forces(double total_mass_kg, double gravity_mps2,
                                             const Vec2& com, const Vec2& ddcom, double x_cp1,
                                             double x_cp2);

}  // namespace snake3::gait
