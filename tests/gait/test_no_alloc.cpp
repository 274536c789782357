// The per-sample paths allocate nothing: Trajectory::sample (the firmware's 10 ms tick),
// Locomotion::step (inverse dynamics), the Lagrange terms, eq. 48 and Newton-Euler. A counting
// global operator new watches a loop over whole gaits.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdlib>
#include <new>
#include <numbers>
#include <vector>

#include "../support/counting_new.hpp"
#include "snake3/gait/locomotion.hpp"

namespace snake3::gait {
namespace {

// The counter sees allocations at all (else the test below could not fail).
TEST(NoAllocation, CounterIsLive) {
  // Not a new-expression the optimiser may elide with its delete (GCC does at -Os): an explicit
  // call, and a container whose storage escapes, as the library's own allocations are.
  long allocations = 0;
  {
    const test::AllocationCount counting;
    void* raw = ::operator new(512);
    std::vector<double> v(64, 1.0);
    volatile const double* escape = v.data();
    (void)escape;
    allocations = counting.count();
    ::operator delete(raw);
  }
  EXPECT_EQ(allocations, 2);
}

TEST(NoAllocation, PerSamplePaths) {
  for (int n : {9, 16, kMaxLinks}) {
    const RobotParams r = RobotParams::uniform_rods(n, 0.1, 0.1);
    GaitParams g;
    g.alpha_rad = std::numbers::pi / 6;
    g.kn = 2;
    g.profile = Profile::kContinuous;
    g.duration_s = 10;
    ContactParams c;
    c.rule = n == 16 ? SupportRule::kMinimumNorm : SupportRule::kOutermost;
    Trajectory tr(r, g);  // construction may allocate (start-up)
    Locomotion loco(r, c);
    JointSample js;
    BodySample b;
    NewtonEulerResult ne;
    Eq48Result e48;
    LagrangeTerms terms;
    VecQ res;
    tr.stop_at(8, 1);
    const test::AllocationCount counting;
    for (int k = 0; k <= 1000; ++k) {
      tr.sample(k * 0.01, js);
      loco.step(js, 0.01, b);
      loco.model().lagrange_terms(b.q, b.contact, terms);
      loco.model().residual(b.q, b.contact, b.tau_nm.data(), res);
      loco.model().newton_euler(b.q, b.contact, ne);
      solve_eq48(loco.model(), b.q, js.ddphi_radps2.data(), b.contact, e48);
    }
    EXPECT_EQ(counting.count(), 0) << "n " << n;
    EXPECT_EQ(b.joints, n - 1);
  }
}

}  // namespace
}  // namespace snake3::gait
