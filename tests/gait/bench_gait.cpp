// Cost of the gait library's hot paths: one sample (angles + derivatives
// + inverse dynamics) for n = 9 (the robot) and n = 16 (Table 1), the trajectory alone, and
// planning the whole 20 s Table 1 run at 1 kHz (20 001 samples, limits checked), and the bounded
// check of the FUM gait against its run length (the same work for 20 s, 600 s and 3600 s).
#include <benchmark/benchmark.h>

#include <cstddef>
#include <numbers>

#include "gait_fixtures.hpp"
#include "snake3/gait/locomotion.hpp"
#include "snake3/gait/plan.hpp"

namespace snake3::gait {
namespace {

RobotParams robot_for(int n) {
  return n == 16 ? testing::table1_robot() : RobotParams::uniform_rods(n, 0.670 / n, 1.4 / n);
}

void BM_TrajectorySample(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Trajectory tr(robot_for(n), testing::table1_gait());
  JointSample js;
  double t = 0;
  for (auto _ : state) {
    tr.sample(t, js);
    benchmark::DoNotOptimize(js.ddphi_radps2[0]);
    t += 1e-3;
    if (t > 20) t = 0;
  }
}
BENCHMARK(BM_TrajectorySample)->Arg(9)->Arg(16);

void BM_SampleWithInverseDynamics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const RobotParams r = robot_for(n);
  const Trajectory tr(r, testing::table1_gait());
  Locomotion loco(r, ContactParams{});
  JointSample js;
  BodySample b;
  double t = 0;
  for (auto _ : state) {
    tr.sample(t, js);
    loco.step(js, 1e-3, b);
    benchmark::DoNotOptimize(b.tau_nm[0]);
    t += 1e-3;
    if (t > 20) {
      t = 0;
      loco.reset();
    }
  }
}
BENCHMARK(BM_SampleWithInverseDynamics)->Arg(9)->Arg(16);

void BM_PlanTable1At1kHz(benchmark::State& state) {
  const RobotParams r = robot_for(16);
  Limits l;
  l.max_torque_nm = 5;  // the Table 1 body needs about 3 N m: plan without a refusal search
  for (auto _ : state) {
    PlanResult p = plan(r, testing::table1_gait(), ContactParams{}, l, 1000);
    benchmark::DoNotOptimize(p.plan.size());
  }
}
BENCHMARK(BM_PlanTable1At1kHz)->Unit(benchmark::kMillisecond);

void BM_CheckFumGait(benchmark::State& state) {
  GaitParams g = testing::fum_gait();
  g.duration_s = static_cast<double>(state.range(0));
  const RobotParams r = testing::fum_robot();
  std::size_t samples = 0;
  for (auto _ : state) {
    const Check c = check(r, g, ContactParams{}, Limits{});
    samples = c.samples;
    benchmark::DoNotOptimize(c.peaks.data());
  }
  state.counters["samples"] = static_cast<double>(samples);
}
BENCHMARK(BM_CheckFumGait)->Arg(20)->Arg(600)->Arg(3600)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace snake3::gait
