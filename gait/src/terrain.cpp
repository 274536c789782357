#include "snake3/gait/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <utility>

namespace snake3::gait {

namespace {
using std::size_t;
size_t us(int i) {
  return static_cast<size_t>(i);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string key_of(const TerrainFeature& f, size_t i) {
  return "terrain[" + std::to_string(i) + "]." + std::string(to_string(f.kind));
}
}  // namespace

std::string_view to_string(TerrainFeature::Kind k) {
  return k == TerrainFeature::Kind::kGap ? "gap" : "step";
}

std::optional<double> Terrain::floor_at(double d_m) const {
  double h = 0;
  for (const auto& f : features) {
    if (f.kind == TerrainFeature::Kind::kStep) {
      if (d_m >= f.at_m) h += f.size_m;
    } else if (d_m > f.at_m && d_m < f.end_m()) {
      return std::nullopt;
    }
  }
  return h;
}

double Terrain::level_before(double d_m) const {
  double h = 0;
  for (const auto& f : features) {
    if (f.kind == TerrainFeature::Kind::kStep && d_m > f.at_m) h += f.size_m;
  }
  return h;
}

std::optional<std::string> validate(const Terrain& terrain, int* index) {
  if (index != nullptr) *index = -1;
  double prev_end = 0;
  for (size_t i = 0; i < terrain.features.size(); ++i) {
    const TerrainFeature& f = terrain.features[i];
    const std::string key = key_of(f, i);
    auto bad = [&](std::string msg) -> std::optional<std::string> {
      if (index != nullptr) *index = static_cast<int>(i);
      return msg;
    };
    const char* size_key = f.kind == TerrainFeature::Kind::kGap ? ".width" : ".height";
    if (!std::isfinite(f.at_m)) return bad(key + ".at must be a finite number");
    if (!std::isfinite(f.size_m)) return bad(key + size_key + " must be a finite number");
    if (!(f.at_m > 0)) {
      return bad(key + ".at must be > 0 (metres ahead of the head's start), got " + num(f.at_m));
    }
    if (f.kind == TerrainFeature::Kind::kGap && !(f.size_m > 0)) {
      return bad(key + ".width must be > 0, got " + num(f.size_m));
    }
    if (f.kind == TerrainFeature::Kind::kStep && f.size_m == 0) {
      return bad(key + ".height must not be 0 (+ up, - down)");
    }
    if (i > 0 && f.at_m < prev_end) {
      const TerrainFeature& p = terrain.features[i - 1];
      return bad(key + " at " + num(f.at_m) + " m overlaps " + key_of(p, i - 1) + " (" +
                 num(p.at_m) + ".." + num(p.end_m()) + " m): features in order, not overlapping");
    }
    prev_end = f.end_m();
  }
  return std::nullopt;
}

double cantilever_torque_nm(const RobotParams& robot, double gravity_mps2, int joint) {
  double sigma_joint = 0;
  for (int i = 0; i < joint; ++i) sigma_joint += robot.link_length_m[us(i)];
  double tau = 0, sigma = 0;
  for (int i = 0; i < joint; ++i) {
    const double x = sigma_joint - (sigma + robot.com_offset_m[us(i)]);
    tau += robot.link_mass_kg[us(i)] * gravity_mps2 * x;
    sigma += robot.link_length_m[us(i)];
  }
  return tau;
}

namespace {

// The split of the weight over the supports that carries the weight W and its moment about x = 0
// (W x_com) with the least sum of squared joint torques: tau = tau0 + A N, A_kp = sum over links
// j <= k, j < p of l_j cos(theta_j) (the support rows of the theta rows' running sum). For a
// chain whose joints are equally compliant this is the compatible split (the complementary energy
// sum tau^2 / 2k is least); a tiny ridge on N picks one split where supports do not change any
// torque (the head tip). Supports that would pull are dropped one at a time (the most negative
// first). Returns the supports kept; n_out[e] their loads.
constexpr int kSplitMax = kMaxPoints + 2;
using SplitMat = std::array<double, static_cast<size_t>(kSplitMax* kSplitMax)>;
using SplitVec = std::array<double, static_cast<size_t>(kSplitMax)>;

// Solves K y = r in place (Gaussian elimination with partial pivoting, m <= kSplitMax): small and
// allocation-free, where a general LU would cost the board's binary tens of kilobytes. False if
// K is singular.
bool solve_in_place(int m, SplitMat& K, SplitVec& r) {
  auto at = [&](int i, int j) -> double& { return K[us(i * kSplitMax + j)]; };
  for (int c = 0; c < m; ++c) {
    int piv = c;
    for (int i = c + 1; i < m; ++i) {
      if (std::abs(at(i, c)) > std::abs(at(piv, c))) piv = i;
    }
    if (!(std::abs(at(piv, c)) > 1e-300)) return false;
    if (piv != c) {
      for (int j = 0; j < m; ++j) std::swap(at(c, j), at(piv, j));
      std::swap(r[us(c)], r[us(piv)]);
    }
    for (int i = c + 1; i < m; ++i) {
      const double f = at(i, c) / at(c, c);
      if (f == 0) continue;
      for (int j = c; j < m; ++j) at(i, j) -= f * at(c, j);
      r[us(i)] -= f * r[us(c)];
    }
  }
  for (int i = m - 1; i >= 0; --i) {
    double v = r[us(i)];
    for (int j = i + 1; j < m; ++j) v -= at(i, j) * r[us(j)];
    r[us(i)] = v / at(i, i);
  }
  return true;
}

int split_loads(const BodyModel& model, const BodyState& q, const double* tau0, int count,
                std::array<int, kMaxPoints>& point, const std::array<double, kMaxPoints>& xp,
                double weight, double x_com, std::array<double, kMaxPoints>& n_out) {
  const int joints = model.links() - 1;
  std::array<double, kMaxLinks> lc{};  // running sum of l_j cos(theta_j)
  double run = 0;
  for (int j = 0; j < model.links(); ++j) {
    run += model.length_m(j) * std::cos(q.theta_rad[us(j)]);
    lc[us(j)] = run;
  }
  while (count > 0) {
    if (count == 1) {
      n_out[0] = weight;
      return count;
    }
    const int m = count + 2;
    SplitMat K{};
    SplitVec rhs{};
    auto k_at = [&](int i, int j) -> double& { return K[us(i * kSplitMax + j)]; };
    for (int u = 0; u < count; ++u) {
      const int pu = point[us(u)];
      for (int v = 0; v < count; ++v) {
        const int pv = point[us(v)];
        double h = 0;
        for (int k = 0; k < joints; ++k) {
          const double au = pu > 0 ? lc[us(std::min(k, pu - 1))] : 0.0;
          const double av = pv > 0 ? lc[us(std::min(k, pv - 1))] : 0.0;
          h += au * av;
        }
        k_at(u, v) = h;
      }
      k_at(u, u) += 1e-9;
      double g = 0;
      for (int k = 0; k < joints; ++k) {
        g += (pu > 0 ? lc[us(std::min(k, pu - 1))] : 0.0) * tau0[k];
      }
      rhs[us(u)] = -g;
      k_at(count, u) = k_at(u, count) = 1.0;
      k_at(count + 1, u) = k_at(u, count + 1) = xp[us(pu)];
    }
    rhs[us(count)] = weight;
    rhs[us(count + 1)] = weight * x_com;
    const bool solved = solve_in_place(m, K, rhs);
    const SplitVec& sol = rhs;
    int worst = -1;
    double worst_n = -1e-9 * weight;
    for (int e = 0; e < count; ++e) {
      n_out[us(e)] = sol[us(e)];
      if (!solved || !std::isfinite(sol[us(e)])) {
        worst = e;
        break;
      }
      if (sol[us(e)] < worst_n) {
        worst_n = sol[us(e)];
        worst = e;
      }
    }
    if (worst < 0) return count;
    for (int e = worst; e + 1 < count; ++e) point[us(e)] = point[us(e) + 1];
    --count;
  }
  return 0;
}

}  // namespace

RestPose rest_on_terrain(const BodyModel& model, const ContactParams& contact,
                         const Terrain& terrain, const double* phi_rad, double head_d_m,
                         double theta1_hint_rad) {
  const int n = model.links();
  RestPose out;
  out.joints = n - 1;
  BodyState& q = out.q;
  q.links = n;
  std::array<double, kMaxLinks> Ph{};
  for (int j = 1; j < n; ++j) Ph[us(j)] = Ph[us(j) - 1] + phi_rad[j - 1];
  q.rb_m = {-head_d_m, 0};

  std::array<std::optional<double>, kMaxPoints> floor{};
  std::array<double, kMaxPoints> ez{};  // z_p - floor(p): the point's height above its floor
  double theta1 = theta1_hint_rad;
  int a = -1, b = -1;
  bool found = false;
  for (int iter = 0; iter < 40; ++iter) {
    for (int j = 0; j < n; ++j) q.theta_rad[us(j)] = theta1 + Ph[us(j)];
    model.kinematics(q, out.kin);
    const BodyKinematics& k = out.kin;
    std::array<int, kMaxPoints> cand{};
    int nc = 0;
    for (int p = 0; p <= n; ++p) {
      floor[us(p)] = terrain.floor_at(-k.p[us(p)].x);
      if (!floor[us(p)]) continue;
      ez[us(p)] = k.p[us(p)].z - *floor[us(p)];
      cand[us(nc++)] = p;
    }
    if (nc == 0) return out;  // nothing of the body over floor
    std::sort(cand.begin(), cand.begin() + nc, [&](int u, int v) {
      return k.p[us(u)].x < k.p[us(v)].x || (k.p[us(u)].x == k.p[us(v)].x && ez[us(u)] < ez[us(v)]);
    });
    // Lower hull of (x_p, ez_p) (Andrew's monotone chain).
    std::array<int, kMaxPoints> hull{};
    int h = 0;
    for (int i = 0; i < nc; ++i) {
      const int p = cand[us(i)];
      while (h >= 2) {
        const int o = hull[us(h) - 2], m = hull[us(h) - 1];
        const double cr = (k.p[us(m)].x - k.p[us(o)].x) * (ez[us(p)] - ez[us(o)]) -
                          (ez[us(m)] - ez[us(o)]) * (k.p[us(p)].x - k.p[us(o)].x);
        if (cr > 1e-14) break;
        --h;
      }
      hull[us(h++)] = p;
    }
    const double xc = k.com.x;
    a = b = -1;
    if (xc < k.p[us(hull[0])].x || xc > k.p[us(hull[us(h) - 1])].x || h == 1) {
      // The CoM is beyond every point over floor (or one point only): it tips over that end.
      a = b = xc < k.p[us(hull[0])].x || h == 1 ? hull[0] : hull[us(h) - 1];
      break;
    }
    for (int e = 0; e + 1 < h; ++e) {
      if (xc >= k.p[us(hull[us(e)])].x && xc <= k.p[us(hull[us(e) + 1])].x) {
        a = hull[us(e)];
        b = hull[us(e) + 1];
        break;
      }
    }
    const double dx = k.p[us(b)].x - k.p[us(a)].x;
    const double tilt = std::atan2(ez[us(b)] - ez[us(a)], dx);
    if (std::abs(tilt) < 1e-12) {
      found = true;
      break;
    }
    theta1 -= tilt;  // level the resting edge (the floor under it is level piecewise)
  }
  out.theta1_rad = theta1;
  q.rb_m.z = -ez[us(a)];
  model.kinematics(q, out.kin);
  const BodyKinematics& k = out.kin;
  out.ok = true;

  // Supports: the points over floor touching it.
  ContactForces& c = out.contact;
  c.count = 0;
  std::array<double, kMaxPoints> xp{};
  for (int p = 0; p <= n; ++p) {
    xp[us(p)] = k.p[us(p)].x;
    if (!floor[us(p)]) continue;
    const double above = k.p[us(p)].z - *floor[us(p)];
    if (above < contact.touch_tolerance_m || p == a || p == b) c.point[us(c.count++)] = p;
  }
  if (contact.rule == SupportRule::kOutermost && c.count > 2) {
    int lo = c.point[0], hi = c.point[0];
    for (int e = 0; e < c.count; ++e) {
      if (xp[us(c.point[us(e)])] < xp[us(lo)]) lo = c.point[us(e)];
      if (xp[us(c.point[us(e)])] > xp[us(hi)]) hi = c.point[us(e)];
    }
    c.point[0] = lo;
    c.point[1] = hi;
    c.count = lo == hi ? 1 : 2;
  }
  const double g = model.gravity_mps2();
  const double weight = model.total_mass_kg() * g;
  std::array<double, kMaxJoints> tau0{};  // the torques with no support (gravity only)
  {
    double r0 = 0;
    for (int j = 0; j < n - 1; ++j) {
      r0 += g * std::cos(q.theta_rad[us(j)]) * model.first_moment(j);
      tau0[us(j)] = -r0;
    }
  }
  std::array<double, kMaxPoints> nz{};
  c.count = split_loads(model, q, tau0.data(), c.count, c.point, xp, weight, k.com.x, nz);
  double left = 1e300, right = -1e300;
  out.min_normal_n = 1e300;
  for (int e = 0; e < c.count; ++e) {
    c.nz_n[us(e)] = nz[us(e)];
    c.fx_n[us(e)] = 0;
    const int p = c.point[us(e)];
    if (xp[us(p)] < left) {
      left = xp[us(p)];
      out.support_left = p;
    }
    if (xp[us(p)] > right) {
      right = xp[us(p)];
      out.support_right = p;
    }
    out.min_normal_n = std::min(out.min_normal_n, nz[us(e)]);
  }
  out.stability_margin_m = std::min(k.com.x - left, right - k.com.x);
  out.stable = found && c.count >= 2 && out.stability_margin_m >= 0;

  // Lowest point, and any point below the rim of the gap it is over.
  out.lowest_z_m = 1e300;
  for (int p = 0; p <= n; ++p) {
    const double z = k.p[us(p)].z;
    out.lowest_z_m = std::min(out.lowest_z_m, z);
    if (floor[us(p)]) continue;
    const double d = -k.p[us(p)].x;
    for (const auto& f : terrain.features) {
      if (f.kind != TerrainFeature::Kind::kGap || d <= f.at_m || d >= f.end_m()) continue;
      const double rim = std::min(*terrain.floor_at(f.at_m), *terrain.floor_at(f.end_m()));
      if (z < rim - contact.touch_tolerance_m) out.dropped = true;
    }
  }

  // Joint torques from the theta rows of eq. 40 at rest: D tau = G + S (locomotion.cpp's running
  // sum from the head), G_j = g cos(theta_j) mu_j, S_j = -l_j cos(theta_j) sum_{p > j} N_p.
  double run = 0;
  for (int j = 0; j < n; ++j) {
    const double cj = std::cos(q.theta_rad[us(j)]);
    double rhs = g * cj * model.first_moment(j);
    for (int e = 0; e < c.count; ++e) {
      if (c.point[us(e)] > j) rhs -= model.length_m(j) * cj * c.nz_n[us(e)];
    }
    run += rhs;
    if (j < n - 1) out.tau_nm[us(j)] = -run;
  }
  return out;
}

}  // namespace snake3::gait
