// The per-sample paths allocate nothing: Trajectory::sample (the firmware's 10 ms tick),
// Locomotion::step (inverse dynamics), the Lagrange terms, eq. 48 and Newton-Euler. A counting
// global operator new watches a loop over whole gaits.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdlib>
#include <new>
#include <numbers>

#include "snake3/gait/locomotion.hpp"

// It allocates with malloc and releases with free as a pair; GCC (12, seen on ARM when gtest's
// factory inlines the sized delete) cannot see that through the replaced operators.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
// Every form delete pairs with comes from malloc too (as in tests/firmware/test_runtime_sim.cpp).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace snake3::gait {
namespace {

// The counter sees allocations at all (else the test below could not fail).
TEST(NoAllocation, CounterIsLive) {
  const long before = g_allocations.load();
  auto* p = new std::array<double, 64>();
  EXPECT_EQ(g_allocations.load() - before, 1);
  delete p;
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
    const long before = g_allocations.load();
    for (int k = 0; k <= 1000; ++k) {
      tr.sample(k * 0.01, js);
      loco.step(js, 0.01, b);
      loco.model().lagrange_terms(b.q, b.contact, terms);
      loco.model().residual(b.q, b.contact, b.tau_nm.data(), res);
      loco.model().newton_euler(b.q, b.contact, ne);
      solve_eq48(loco.model(), b.q, js.ddphi_radps2.data(), b.contact, e48);
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << "n " << n;
    EXPECT_EQ(b.joints, n - 1);
  }
}

}  // namespace
}  // namespace snake3::gait
