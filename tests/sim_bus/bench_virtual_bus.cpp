// In-process speed: simulated seconds of the 8-servo 100 Hz control loop (one SYNC_WRITE of
// goal + speed, then eight READ(36, 6), per tick) per wall second. The counter sim_s is a rate:
// Google Benchmark divides it by the wall time, so "sim_s=N/s" reads "N simulated seconds a
// second" (UseRealTime: wall seconds; the CPU column shows what a quiet host would give).
// Arg 0 = return delay register (0 as the loop runs it, 250 = factory 500 µs).
#include <benchmark/benchmark.h>

#include <array>

#include "snake3/dxl/bus.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::sim {
namespace {

using namespace std::chrono_literals;

ChainConfig loop_chain(std::uint16_t return_delay) {
  auto cfg = ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
  for (auto& s : cfg.servos) {
    s.registers = {{reg::kReturnDelayTime, return_delay},
                   {reg::kStatusReturnLevel, 1},
                   {reg::kTorqueEnable, 1}};
  }
  return cfg;
}

// The loop through the driver's bus master, as the firmware runs it.
void BM_LoopThroughDxlBus(benchmark::State& state) {
  const auto rdt = static_cast<std::uint16_t>(state.range(0));
  VirtualBus sim(loop_chain(rdt));
  if (!sim.port().open("sim:", 1'000'000)) state.SkipWithError("open");
  hal::NoDirectionPin pin;
  dxl::Bus bus(sim.port(), sim.clock(), pin);
  for (std::uint8_t id = 1; id <= 8; ++id) {
    bus.set_return_delay(id, 2U * rdt);
    bus.set_status_return_level(id, 1);
  }
  std::array<std::array<std::uint8_t, 4>, 8> data{};
  std::array<dxl::SyncEntry, 8> entries{};
  std::int64_t tick = 0;
  std::uint64_t failures = 0;
  for (auto _ : state) {
    for (int k = 0; k < 100; ++k, ++tick) {  // one simulated second
      sim.clock().sleep_until(hal::Nanos{tick * 10ms});
      for (std::uint8_t i = 0; i < 8; ++i) {
        const auto g = static_cast<std::uint16_t>(312 + (tick % 400));
        data[i] = {static_cast<std::uint8_t>(g & 0xFF), static_cast<std::uint8_t>(g >> 8), 0, 1};
        entries[i] = {static_cast<std::uint8_t>(i + 1), data[i]};
      }
      if (!bus.sync_write(30, 4, entries)) ++failures;
      for (std::uint8_t id = 1; id <= 8; ++id) {
        std::array<std::uint8_t, 6> st{};
        if (!bus.read(id, 36, st)) ++failures;
        benchmark::DoNotOptimize(st);
      }
    }
  }
  if (failures != 0) state.SkipWithError("a bus call failed on the healthy chain");
  state.counters["sim_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LoopThroughDxlBus)->Arg(0)->Arg(250)->UseRealTime()->Unit(benchmark::kMillisecond);

// The simulator alone: raw packets, no driver.
void BM_LoopRawPackets(benchmark::State& state) {
  VirtualBus sim(loop_chain(0));
  if (!sim.port().open("sim:", 1'000'000)) state.SkipWithError("open");
  auto pkt = [](std::uint8_t id, std::uint8_t ins, std::span<const std::uint8_t> p,
                std::array<std::uint8_t, 64>& out) {
    out[0] = out[1] = 0xFF;
    out[2] = id;
    out[3] = static_cast<std::uint8_t>(p.size() + 2);
    out[4] = ins;
    unsigned s = 0U + id + out[3] + ins;
    for (std::size_t i = 0; i < p.size(); ++i) {
      out[5 + i] = p[i];
      s += p[i];
    }
    out[5 + p.size()] = static_cast<std::uint8_t>(~s & 0xFF);
    return p.size() + 6;
  };
  std::array<std::uint8_t, 64> buf{};
  std::array<std::uint8_t, 42> sync{30, 4};
  std::int64_t tick = 0;
  for (auto _ : state) {
    for (int k = 0; k < 100; ++k, ++tick) {
      sim.clock().sleep_until(hal::Nanos{tick * 10ms});
      for (std::size_t i = 0; i < 8; ++i) {
        sync[2 + i * 5] = static_cast<std::uint8_t>(i + 1);
        sync[3 + i * 5] = static_cast<std::uint8_t>(tick & 0xFF);
        sync[4 + i * 5] = 1;
      }
      (void)sim.port().write(std::span(buf.data(), pkt(kBroadcast, inst::kSyncWrite, sync, buf)));
      for (std::uint8_t id = 1; id <= 8; ++id) {
        const std::uint8_t rp[] = {36, 6};
        (void)sim.port().write(std::span(buf.data(), pkt(id, inst::kRead, rp, buf)));
        std::size_t got = 0;
        std::array<std::uint8_t, 16> in{};
        const auto deadline = sim.clock().now() + 2ms;
        while (got < 12) {
          auto r = sim.port().read(std::span(in).subspan(got), deadline);
          if (!r || *r == 0) break;
          got += *r;
        }
        benchmark::DoNotOptimize(in);
      }
    }
  }
  state.counters["sim_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LoopRawPackets)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace snake3::sim
