// The bounded check (check() of plan.hpp): its step rule finds every peak whatever the loop
// rate, its periodic shortcut (start ramp, one period, stop ramp) sees what a run of many periods
// sees, and the work it does does not grow with the run's length.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <numbers>
#include <vector>

#include "gait_fixtures.hpp"
#include "snake3/gait/locomotion.hpp"
#include "snake3/gait/plan.hpp"
#include "snake3/gait/trajectory.hpp"

namespace snake3::gait {
namespace {

using namespace testing;
using std::size_t;

struct Peaks {
  std::vector<double> angle, speed, torque;
  explicit Peaks(int joints)
      : angle(static_cast<size_t>(joints)),
        speed(static_cast<size_t>(joints)),
        torque(static_cast<size_t>(joints)) {}
  void add(const JointSample& js, const BodySample& b) {
    for (size_t j = 0; j < angle.size(); ++j) {
      angle[j] = std::max(angle[j], std::abs(js.phi_rad[j]));
      speed[j] = std::max(speed[j], std::abs(js.dphi_radps[j]));
      torque[j] = std::max(torque[j], std::abs(b.tau_nm[j]));
    }
  }
  [[nodiscard]] double max_torque() const {
    return *std::max_element(torque.begin(), torque.end());
  }
  [[nodiscard]] double max_speed() const { return *std::max_element(speed.begin(), speed.end()); }
};

// The whole gait by brute force: every `step` from 0 to its end, one body state throughout.
Peaks brute(const RobotParams& r, const GaitParams& g, const ContactParams& c, double step,
            double stop_at = Trajectory::kNever, double stop_ramp = 0) {
  Trajectory tr(r, g);
  if (stop_at < Trajectory::kNever) tr.stop_at(stop_at, stop_ramp);
  const double end = tr.end_time_s();
  Locomotion loco(r, c);
  JointSample js;
  BodySample b;
  Peaks p(r.links - 1);
  const auto n = static_cast<long>(std::ceil(end / step));
  for (long k = 0; k <= n; ++k) {
    tr.sample(std::min(end, static_cast<double>(k) * step), js);
    loco.step(js, step, b);
    p.add(js, b);
  }
  return p;
}

GaitParams fast_gait(double wave_speed, double ramp, double duration) {
  GaitParams g = fum_gait();
  g.wave_speed_mps = wave_speed;
  g.ramp_s = ramp;
  g.duration_s = duration;
  return g;
}

// The rule: at least 200 Hz, at least kSamplesPerWave a wave period, kSamplesPerRamp a ramp; a
// step divides its span.
TEST(CheckStep, FollowsTheFastestMotion) {
  const RobotParams r = fum_robot();
  for (double v : {0.01, 0.05, 0.5, 3.0}) {
    for (double ramp : {0.05, 2.0}) {
      const GaitParams g = fast_gait(v, ramp, 20);
      const double period = (0.670 / 2) / v;
      const double cruise = check_step_s(r, g, 0, 7.3);
      EXPECT_LE(cruise, 1.0 / kMinCheckRateHz + 1e-15);
      EXPECT_LE(cruise, period / kSamplesPerWave * (1 + 1e-12));
      EXPECT_NEAR(7.3 / cruise, std::round(7.3 / cruise), 1e-9);
      const double ramp_step = check_step_s(r, g, ramp, ramp);
      EXPECT_LE(ramp_step, ramp / kSamplesPerRamp * (1 + 1e-12));
      EXPECT_LE(ramp_step, cruise * (1 + 1e-12));
      EXPECT_NEAR(ramp / ramp_step, std::round(ramp / ramp_step), 1e-9);
    }
  }
  // A slow gait is never sampled below 200 Hz.
  EXPECT_NEAR(check_step_s(r, fast_gait(0.001, 20, 100), 0, 1.0), 1.0 / 200, 1e-15);
}

// No peak is skipped: the check's peaks match a brute force 16 times finer, for slow and fast
// waves (up to 3 m/s: 2170 deg/s at the joints, six times the AX-12's limit) and short and long
// ramps. The torque is compared up to 0.5 m/s (360 deg/s, the AX-12's limit): beyond, a stop
// ramp this short makes contact switches whose torque spikes are narrower than the step (3 %
// missed at 1 m/s and a 0.2 s ramp), and at 3 m/s the body slides on all its supports and its
// torque depends on the integration step itself.
TEST(CheckStep, NoPeakSkipped) {
  // A brute force 16 times finer than the check: minutes under qemu-arm's soft-float emulation
  // (the cross suite); the host and sanitizer suites run it.
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) GTEST_SKIP() << "too slow under emulation";
  const RobotParams r = fum_robot();
  for (double v : {0.05, 0.5, 1.0, 3.0}) {
    for (double ramp : {0.2, 2.0}) {
      const GaitParams g = fast_gait(v, ramp, 2 * ramp + 3 * (0.670 / 2) / v);
      Limits l;
      l.max_torque_nm = 1e9;
      l.max_joint_speed_dps = 1e9;
      l.check_stability = false;
      const Check c = check(r, g, ContactParams{}, l);
      ASSERT_FALSE(c.violation.has_value());
      const Peaks fine = brute(r, g, ContactParams{}, c.finest_step_s / 16);
      for (size_t j = 0; j < fine.angle.size(); ++j) {
        EXPECT_NEAR(c.peaks[j].angle_rad, fine.angle[j], 1e-3 * fine.angle[j]) << v << " " << j;
        EXPECT_NEAR(c.peaks[j].speed_radps, fine.speed[j], 2e-3 * fine.speed[j]) << v << " " << j;
        if (v <= 0.5) {
          EXPECT_NEAR(c.peaks[j].torque_nm, fine.torque[j], 1e-3 * fine.torque[j]) << v << " " << j;
        }
      }
    }
  }
}

// A violation between the loop's samples is found: the limit lies between what the loop rate's
// samples show and the true peak; the check, which takes no loop rate, refuses.
TEST(CheckStep, ViolationBetweenLoopSamplesIsFound) {
  const RobotParams r = RobotParams::uniform_rods(9, 0.670 / 9, 1.0);  // heavy: ~6.7 N·m
  const GaitParams g = fast_gait(0.5, 1.0, 10);
  Limits none;
  none.max_torque_nm = 1e9;
  none.max_joint_speed_dps = 1e9;
  const Check free = check(r, g, ContactParams{}, none);
  ASSERT_FALSE(free.violation.has_value());
  double true_peak = 0;
  for (const JointPeak& p : free.peaks) true_peak = std::max(true_peak, p.torque_nm);
  for (double loop_hz : {0.01, 0.5, 3.0, 7.0}) {
    const Peaks coarse = brute(r, g, ContactParams{}, 1.0 / loop_hz);
    ASSERT_LT(coarse.max_torque(), true_peak) << loop_hz;
    Limits l = none;
    l.max_torque_nm = 0.5 * (coarse.max_torque() + true_peak);  // every loop sample is inside
    const auto v = first_violation(r, g, ContactParams{}, l);
    ASSERT_TRUE(v.has_value()) << loop_hz;
    EXPECT_EQ(v->kind, Violation::Kind::kJointTorque);
    EXPECT_GT(v->value, coarse.max_torque());
  }
}

// The body's state and every joint's angle, speed and torque repeat each wave period: the peaks
// over the first period after the ramp equal those over twenty.
TEST(CheckPeriodic, OnePeriodEqualsMany) {
  for (const SupportRule rule : {SupportRule::kOutermost, SupportRule::kMinimumNorm}) {
    for (const RobotParams& r : {fum_robot(), table1_robot()}) {
      GaitParams g = fum_gait();
      g.body_length_m = r.total_length_m();
      g.duration_s = 0;
      ContactParams c;
      c.rule = rule;
      const Trajectory tr(r, g);
      const double period = tr.wave_period_s();
      const double h = check_step_s(r, g, 0, period);
      Locomotion loco(r, c);
      JointSample js;
      BodySample b;
      Peaks one(r.links - 1), many(r.links - 1);
      const auto per = static_cast<long>(std::llround(period / h));
      const double h_ramp = check_step_s(r, g, g.ramp_s, g.ramp_s);
      for (double t = 0; t < g.ramp_s - 1e-12; t += h_ramp) {
        tr.sample(t, js);
        loco.step(js, h_ramp, b);
      }
      for (long k = 0; k <= 20 * per; ++k) {
        tr.sample(g.ramp_s + static_cast<double>(k) * h, js);
        loco.step(js, h, b);
        if (k <= per) one.add(js, b);
        many.add(js, b);
      }
      for (size_t j = 0; j < one.angle.size(); ++j) {
        EXPECT_NEAR(one.angle[j], many.angle[j], 1e-9 * many.angle[j]);
        EXPECT_NEAR(one.speed[j], many.speed[j], 1e-9 * many.speed[j]);
        EXPECT_NEAR(one.torque[j], many.torque[j], 1e-9 * many.torque[j] + 1e-12)
            << "links " << r.links << " joint " << j + 1;
      }
    }
  }
}

// The check of a long run equals the brute force over the whole run, and it evaluates the same
// number of samples for a 90 s, an hour's and a 10^6 s run.
TEST(CheckPeriodic, LongRunIsCheckedInBoundedWork) {
  const RobotParams r = fum_robot();
  Limits l;
  l.max_torque_nm = 1e9;
  const Check ninety = check(r, fast_gait(0.05, 2, 90), ContactParams{}, l);
  EXPECT_TRUE(ninety.periodic);
  const Peaks whole = brute(r, fast_gait(0.05, 2, 90), ContactParams{}, ninety.finest_step_s);
  for (size_t j = 0; j < whole.angle.size(); ++j) {
    EXPECT_NEAR(ninety.peaks[j].angle_rad, whole.angle[j], 1e-4 * whole.angle[j]);
    EXPECT_NEAR(ninety.peaks[j].speed_radps, whole.speed[j], 1e-3 * whole.speed[j]);
    EXPECT_NEAR(ninety.peaks[j].torque_nm, whole.torque[j], 1e-3 * whole.torque[j]);
  }
  const double period = (0.670 / 2) / 0.05;
  const double bound = (2 * 2.0 + 2 * period) * 200 * 1.5 + 4 * kSamplesPerRamp;
  for (double d : {90.0, 3600.0, 1e6}) {
    const Check c = check(r, fast_gait(0.05, 2, d), ContactParams{}, l);
    EXPECT_LE(static_cast<double>(c.samples), bound) << d;
    EXPECT_TRUE(c.periodic);
    EXPECT_EQ(c.end_s, d);
    for (size_t j = 0; j < c.peaks.size(); ++j) {
      EXPECT_NEAR(c.peaks[j].torque_nm, ninety.peaks[j].torque_nm,
                  1e-3 * ninety.peaks[j].torque_nm);
    }
  }
  // Until stopped: the start ramp, one period and a stop.
  GaitParams forever = fast_gait(0.05, 2, 0);
  const Check f = check(r, forever, ContactParams{}, l);
  EXPECT_TRUE(std::isinf(f.end_s));
  EXPECT_TRUE(f.periodic);
  EXPECT_LE(static_cast<double>(f.samples), bound);
}

// A cut run (the firmware's --duration shorter than the gait) is checked with its stop ramp:
// a short stop ramp drives the joints fast, and the check sees it.
TEST(CheckPeriodic, CutRunChecksItsStop) {
  const RobotParams r = fum_robot();
  GaitParams g = fast_gait(0.05, 2, 0);
  Limits l;
  l.max_torque_nm = 1e9;
  RunSpan span;
  span.cut_s = 40;
  span.stop_ramp_s = 0.1;
  const Check c = check(r, g, ContactParams{}, l, span);
  EXPECT_EQ(c.end_s, 40);
  const Peaks whole = brute(r, g, ContactParams{}, c.finest_step_s, 39.9, 0.1);
  double checked = 0;
  for (const JointPeak& p : c.peaks) checked = std::max(checked, p.speed_radps);
  EXPECT_NEAR(checked, whole.max_speed(), 1e-3 * whole.max_speed());
  const Check uncut = check(r, g, ContactParams{}, l);
  double uncut_speed = 0;
  for (const JointPeak& p : uncut.peaks) uncut_speed = std::max(uncut_speed, p.speed_radps);
  EXPECT_GT(checked, 1.5 * uncut_speed);  // the fast stop is what limits this run
}

// The paper profile (eq. 49) accelerates and brakes the wave: not periodic, checked over its own
// T, with as many samples as its duration needs and no more.
TEST(CheckPaper, CheckedOverItsDuration) {
  const RobotParams r = table1_robot();
  Limits l;
  l.max_torque_nm = 5;
  const GaitParams g = table1_gait();
  const Check c = check(r, g, ContactParams{}, l);
  ASSERT_FALSE(c.violation.has_value());
  EXPECT_FALSE(c.periodic);
  EXPECT_EQ(c.end_s, 20);
  const double h = check_step_s(r, g, 0, 20);
  EXPECT_EQ(c.samples, static_cast<size_t>(std::llround(20 / h)) + 1);
  const Peaks whole = brute(r, g, ContactParams{}, h);
  for (size_t j = 0; j < whole.torque.size(); ++j) {
    EXPECT_NEAR(c.peaks[j].torque_nm, whole.torque[j], 1e-9 * whole.torque[j]);
  }
}

}  // namespace
}  // namespace snake3::gait
