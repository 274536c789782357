// Round-trip time of a READ over dxl-sim's pty: the request written, the 12-byte status read
// back whole (READ(36, 6) of ID 1), through plain termios. Each iteration is one READ, timed
// by wall clock; the median and p99 of all iterations are reported as counters (µs). The
// daemon runs without --wire-timing, so this is the pty + daemon overhead alone.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "pty_port.hpp"
#include "raw_master.hpp"

namespace snake3::sim {
namespace {

using namespace std::chrono_literals;

void BM_DxlSimReadRoundTrip(benchmark::State& state) {
  test::DxlSim sim({"--ids", "1-8"});
  test::MonoClock clock;
  test::PtyPort port(clock);
  if (sim.path().empty() || !port.open(sim.path(), 1'000'000)) {
    state.SkipWithError("dxl-sim did not start");
    return;
  }
  const auto req = test::packet(1, 0x02, {36, 6});
  std::vector<double> us;
  us.reserve(100000);
  std::uint64_t lost = 0;
  for (auto _ : state) {
    const auto t0 = clock.now();
    const auto r = test::transact(port, clock, req, 100ms);
    const auto t1 = clock.now();
    if (r.size() != 12) ++lost;
    us.push_back(static_cast<double>((t1 - t0).count()) / 1e3);
  }
  std::sort(us.begin(), us.end());
  if (!us.empty()) {
    state.counters["median_us"] = us[us.size() / 2];
    state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  }
  state.counters["lost"] = static_cast<double>(lost);
  port.close();
  (void)sim.stop();
}
BENCHMARK(BM_DxlSimReadRoundTrip)->UseRealTime()->Unit(benchmark::kMicrosecond)->Iterations(5000);

}  // namespace
}  // namespace snake3::sim
