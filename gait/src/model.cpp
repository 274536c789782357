#include "snake3/gait/model.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstddef>

namespace snake3::gait {

namespace {
using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}
// 2-D cross product r x F in the x-z plane, positive in the direction theta grows (x toward z).
double cross(const Vec2& r, const Vec2& f) {
  return r.x * f.z - r.z * f.x;
}
}  // namespace

BodyModel::BodyModel(const RobotParams& robot, double gravity_mps2)
    : n_(robot.links), g_(gravity_mps2) {
  for (int j = 0; j < n_; ++j) {
    l_[us(j)] = robot.link_length_m[us(j)];
    m_[us(j)] = robot.link_mass_kg[us(j)];
    d_[us(j)] = robot.com_offset_m[us(j)];
    I_[us(j)] = robot.inertia_kgm2[us(j)];
    mtot_ += m_[us(j)];
  }
  double tail = 0;
  for (int j = n_ - 1; j >= 0; --j) {
    msuf_[us(j)] = tail;
    mu_[us(j)] = m_[us(j)] * d_[us(j)] + l_[us(j)] * tail;
    tail += m_[us(j)];
  }
}

void BodyModel::point(const BodyState& q, int p, Vec2& pos, Vec2& vel, Vec2& acc) const {
  // Eqs. 9-14: P_p = r_b + sum_{j<p} l_j u(theta_j), u = (cos, sin).
  pos = q.rb_m;
  vel = q.drb_mps;
  acc = q.ddrb_mps2;
  for (int j = 0; j < p; ++j) {
    const double c = std::cos(q.theta_rad[us(j)]);
    const double s = std::sin(q.theta_rad[us(j)]);
    const double w = q.dtheta_radps[us(j)];
    const double a = q.ddtheta_radps2[us(j)];
    const double l = l_[us(j)];
    pos.x += l * c;
    pos.z += l * s;
    vel.x -= l * w * s;
    vel.z += l * w * c;
    acc.x += -l * a * s - l * w * w * c;
    acc.z += l * a * c - l * w * w * s;
  }
}

void BodyModel::kinematics(const BodyState& q, BodyKinematics& out) const {
  out.links = n_;
  out.p[0] = q.rb_m;
  out.dp[0] = q.drb_mps;
  out.ddp[0] = q.ddrb_mps2;
  Vec2 m_c, m_dc, m_ddc;  // sum of m_i times CoM position, velocity, acceleration
  for (int j = 0; j < n_; ++j) {
    const double c = std::cos(q.theta_rad[us(j)]);
    const double s = std::sin(q.theta_rad[us(j)]);
    const double w = q.dtheta_radps[us(j)];
    const double a = q.ddtheta_radps2[us(j)];
    const Vec2& p = out.p[us(j)];
    const Vec2& dp = out.dp[us(j)];
    const Vec2& ddp = out.ddp[us(j)];
    // Eqs. 15-20 with d = d_j. Correction (eqs. 19-20): the tangential term is l theta'' (the
    // print has l theta' theta''; paper-corrections C7), and in eq. 20 the centripetal term is -d
    // theta'^2 sin theta (the print has +). Both are the second derivative of eqs. 15-16.
    const auto along = [&](double len, Vec2& pos, Vec2& vel, Vec2& acc) {
      pos = {p.x + len * c, p.z + len * s};
      vel = {dp.x - len * w * s, dp.z + len * w * c};
      acc = {ddp.x - len * a * s - len * w * w * c, ddp.z + len * a * c - len * w * w * s};
    };
    along(d_[us(j)], out.c[us(j)], out.dc[us(j)], out.ddc[us(j)]);
    along(l_[us(j)], out.p[us(j) + 1], out.dp[us(j) + 1], out.ddp[us(j) + 1]);
    const double m = m_[us(j)];
    m_c.x += m * out.c[us(j)].x;
    m_c.z += m * out.c[us(j)].z;
    m_dc.x += m * out.dc[us(j)].x;
    m_dc.z += m * out.dc[us(j)].z;
    m_ddc.x += m * out.ddc[us(j)].x;
    m_ddc.z += m * out.ddc[us(j)].z;
  }
  // Eqs. 21-27, corrected: the body's CoM is the mass-weighted mean of the link CoMs, not the
  // mean of the joint points (eq. 22 as printed; for equal uniform links the two differ by the
  // half weight of the end points; paper-corrections C8).
  out.com = {m_c.x / mtot_, m_c.z / mtot_};
  out.dcom = {m_dc.x / mtot_, m_dc.z / mtot_};
  out.ddcom = {m_ddc.x / mtot_, m_ddc.z / mtot_};
}

void BodyModel::lagrange_terms(const BodyState& q, const ContactForces& f,
                               LagrangeTerms& out) const {
  const int n = n_;
  const int N = n + 2;
  const int ix = n;
  const int iz = n + 1;
  out.M.setZero(N, N);
  out.H.setZero(N);
  out.G.setZero(N);
  out.F.setZero(N);
  out.S.setZero(N);
  std::array<double, kMaxLinks> c{}, s{}, w2{};
  for (int j = 0; j < n; ++j) {
    c[us(j)] = std::cos(q.theta_rad[us(j)]);
    s[us(j)] = std::sin(q.theta_rad[us(j)]);
    w2[us(j)] = q.dtheta_radps[us(j)] * q.dtheta_radps[us(j)];
  }
  for (int j = 0; j < n; ++j) {
    // ^pM diagonal: I_j + m_j d_j^2 + l_j^2 sum_{i>j} m_i (as printed).
    out.M(j, j) =
        I_[us(j)] + m_[us(j)] * d_[us(j)] * d_[us(j)] + l_[us(j)] * l_[us(j)] * msuf_[us(j)];
    for (int k = j + 1; k < n; ++k) {
      // ^pM_jk, j < k: [m_k d_k l_j + (sum_{i>k} m_i) l_j l_k] cos(theta_j - theta_k) = l_j mu_k
      // cos(..). Correction: the print has m_k d_k l_k (the column's length) where the row's
      // l_j belongs; equal only for equal link lengths (paper-corrections C9).
      const double cjk = l_[us(j)] * mu_[us(k)];
      const double cosd = c[us(j)] * c[us(k)] + s[us(j)] * s[us(k)];
      const double sind = s[us(j)] * c[us(k)] - c[us(j)] * s[us(k)];  // sin(theta_j - theta_k)
      out.M(j, k) = cjk * cosd;
      out.M(k, j) = cjk * cosd;
      // ^pH (as printed): H_j = sum_k C_jk sin(theta_j - theta_k) theta_k'^2 with the same
      // coefficients C_jk as ^pM.
      out.H(j) += cjk * sind * w2[us(k)];
      out.H(k) -= cjk * sind * w2[us(j)];
    }
    // ^qM (as printed) and ^pN = ^qM^T (the print's "^pN = ^pM^T" cannot be: ^pN is n x 2; C10).
    out.M(ix, j) = -s[us(j)] * mu_[us(j)];
    out.M(iz, j) = c[us(j)] * mu_[us(j)];
    out.M(j, ix) = out.M(ix, j);
    out.M(j, iz) = out.M(iz, j);
    // ^qH (as printed).
    out.H(ix) -= c[us(j)] * mu_[us(j)] * w2[us(j)];
    out.H(iz) -= s[us(j)] * mu_[us(j)] * w2[us(j)];
    // ^pG, correction: cos(theta_j) [m_j d_j + (sum_{k>j} m_k) l_j] g = dV/dtheta_j of eq. 39;
    // the print has a stray sin(theta_j) multiplying the second term (paper-corrections C11).
    out.G(j) = g_ * c[us(j)] * mu_[us(j)];
  }
  out.M(ix, ix) = mtot_;
  out.M(iz, iz) = mtot_;
  out.G(iz) = mtot_ * g_;
  // Ground forces: F = -Q(friction), S = -Q(normal), where Q is the generalized force of eq. 33
  // (Q_theta_j = l_j [-sin theta_j sum_{p>j} f_p + cos theta_j sum_{p>j} N_p]) and eqs. 34-35
  // (Q_xb = sum of all f_p, Q_zb = sum of all N_p: the print's lower limit i = j + 1 is a stray
  // j; C13). Correction: ^pS_j = -l_j cos theta_j sum N (the print has +, which contradicts its
  // own ^qS = [0, -sum N] and eq. 33; C12).
  for (int e = 0; e < f.count; ++e) {
    const int p = f.point[us(e)];
    const double fx = f.fx_n[us(e)];
    const double nz = f.nz_n[us(e)];
    for (int j = 0; j < p && j < n; ++j) {
      out.F(j) += l_[us(j)] * s[us(j)] * fx;
      out.S(j) -= l_[us(j)] * c[us(j)] * nz;
    }
    out.F(ix) -= fx;
    out.S(iz) -= nz;
  }
}

void BodyModel::residual(const BodyState& q, const ContactForces& f, const double* tau_nm,
                         VecQ& out) const {
  LagrangeTerms t;
  lagrange_terms(q, f, t);
  VecQ qdd(n_ + 2);
  for (int j = 0; j < n_; ++j) qdd(j) = q.ddtheta_radps2[us(j)];
  qdd(n_) = q.ddrb_mps2.x;
  qdd(n_ + 1) = q.ddrb_mps2.z;
  out = t.M * qdd + t.H + t.F + t.G + t.S;
  // B = [D; 0], D_jk = -1 (j = k), +1 (j = k + 1): joint k pushes link k+1 forward and link k
  // back (Appendix, as printed).
  for (int k = 0; k + 1 < n_; ++k) {
    out(k) += tau_nm[us(k)];
    out(k + 1) -= tau_nm[us(k)];
  }
}

double BodyModel::kinetic_energy(const BodyState& q) const {
  BodyKinematics k;
  kinematics(q, k);
  double e = 0;
  for (int j = 0; j < n_; ++j) {
    const Vec2& v = k.dc[us(j)];
    const double w = q.dtheta_radps[us(j)];
    // Eq. 36 with the CoM velocities of eqs. 17-18 (the print writes the joint velocities; C14).
    e += 0.5 * I_[us(j)] * w * w + 0.5 * m_[us(j)] * (v.x * v.x + v.z * v.z);
  }
  return e;
}

double BodyModel::potential_energy(const BodyState& q) const {
  BodyKinematics k;
  kinematics(q, k);
  return mtot_ * g_ * k.com.z;  // eq. 38
}

void BodyModel::newton_euler(const BodyState& q, const ContactForces& f,
                             NewtonEulerResult& out) const {
  BodyKinematics k;
  kinematics(q, k);
  out.joints = n_ - 1;
  // External ground forces by link: point p belongs to link p (its front end), the tail tip to
  // the last link.
  std::array<Vec2, kMaxLinks> ext{};
  std::array<double, kMaxLinks> ext_moment{};  // about the link's CoM
  for (int e = 0; e < f.count; ++e) {
    const int p = f.point[us(e)];
    const int link = p < n_ ? p : n_ - 1;
    const Vec2 F{f.fx_n[us(e)], f.nz_n[us(e)]};
    ext[us(link)].x += F.x;
    ext[us(link)].z += F.z;
    const Vec2 r{k.p[us(p)].x - k.c[us(link)].x, k.p[us(p)].z - k.c[us(link)].z};
    ext_moment[us(link)] += cross(r, F);
  }
  Vec2 f_next{0, 0};  // force link i+1 receives from link i at P_{i+1} (none beyond the tail)
  double tau_next = 0;
  for (int i = n_ - 1; i >= 0; --i) {
    const double m = m_[us(i)];
    // Newton: m a_c = F_in - F_next + ext + m g, so F_in (from link i-1 at P_i) is:
    const Vec2 f_in{m * k.ddc[us(i)].x - ext[us(i)].x + f_next.x,
                    m * k.ddc[us(i)].z + m * g_ - ext[us(i)].z + f_next.z};
    // Euler about the CoM: I theta'' = tau_{i-1} - tau_i + (P_i - c) x F_in
    //                                  + (P_{i+1} - c) x (-F_next) + ext moment.
    const Vec2 r_in{k.p[us(i)].x - k.c[us(i)].x, k.p[us(i)].z - k.c[us(i)].z};
    const Vec2 r_out{k.p[us(i) + 1].x - k.c[us(i)].x, k.p[us(i) + 1].z - k.c[us(i)].z};
    const double tau_in = I_[us(i)] * q.ddtheta_radps2[us(i)] + tau_next - cross(r_in, f_in) +
                          cross(r_out, f_next) - ext_moment[us(i)];
    if (i > 0) {
      out.tau_nm[us(i) - 1] = tau_in;
    } else {
      out.head_force_n = f_in;
      out.head_torque_nm = tau_in;
    }
    f_next = f_in;
    tau_next = tau_in;
  }
}

void solve_eq48(const BodyModel& model, const BodyState& q, const double* ddphi_radps2,
                const ContactForces& f, Eq48Result& out) {
  const int n = model.links();
  LagrangeTerms t;
  model.lagrange_terms(q, f, t);  // uses theta, theta-dot only
  const auto pM = t.M.topLeftCorner(n, n);
  const auto pN = t.M.topRightCorner(n, 2);
  const auto qM = t.M.bottomLeftCorner(2, n);
  const Eigen::Matrix2d qN = t.M.bottomRightCorner(2, 2);
  const Eigen::Matrix2d qNinv = qN.inverse();  // diag(1 / sum m)
  const Eigen::Vector2d qrest = t.H.tail(2) + t.F.tail(2) + t.G.tail(2) + t.S.tail(2);
  const VecQ prest = t.H.head(n) + t.F.head(n) + t.G.head(n) + t.S.head(n);
  // Reduced inertia pM - pN qN^-1 qM (eq. 48), theta'' = E phi'' + e theta_1'' (eq. 42, with
  // phi of dimension n - 1 and E n x (n - 1): paper-corrections C15).
  const MatQ R = pM - pN * qNinv * qM;
  VecQ Ephi = VecQ::Zero(n);
  for (int i = 1; i < n; ++i) Ephi(i) = Ephi(i - 1) + ddphi_radps2[us(i) - 1];
  const VecQ rhs = R * Ephi - pN * (qNinv * qrest) + prest;
  // Unknowns x = [tau_1..tau_{n-1}, theta_1'']: D tau - R e theta_1'' = rhs.
  MatQ A = MatQ::Zero(n, n);
  for (int k = 0; k + 1 < n; ++k) {
    A(k, k) = -1;
    A(k + 1, k) = 1;
  }
  A.col(n - 1) = -R.rowwise().sum();
  const VecQ x = Eigen::PartialPivLU<MatQ>(A).solve(rhs);
  out.joints = n - 1;
  for (int k = 0; k + 1 < n; ++k) out.tau_nm[us(k)] = x(k);
  out.ddtheta1_radps2 = x(n - 1);
  // Eq. 47: r_b'' = -qN^-1 (qM theta'' + qH + qf + qG + qS).
  const VecQ thdd = Ephi + VecQ::Constant(n, x(n - 1));
  const Eigen::Vector2d rbdd = -qNinv * (qM * thdd + qrest);
  out.ddrb_mps2 = {rbdd(0), rbdd(1)};
}

NormalPair paper_normal_forces(double total_mass_kg, double gravity_mps2, const Vec2& com,
                               const Vec2& ddcom, double x_cp1, double x_cp2) {
  const double W = total_mass_kg * gravity_mps2;
  const double d = x_cp2 - x_cp1;
  NormalPair r;
  // Eq. 29 (moment about cp1, ground at z = 0) and eq. 30 (vertical balance), as printed: an
  // approximation that lumps the links' inertia at the body CoM (paper-corrections C17).
  r.n2 = ((W + total_mass_kg * ddcom.z) * (com.x - x_cp1) - total_mass_kg * ddcom.x * com.z) / d;
  r.n1 = total_mass_kg * ddcom.z + W - r.n2;
  return r;
}

}  // namespace snake3::gait
