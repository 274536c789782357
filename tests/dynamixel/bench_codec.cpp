// Google Benchmark: encoding the per-tick SYNC_WRITE (goal + speed to 8 servos), parsing a
// stream of status packets (READ replies of position, speed and load), and one whole
// Bus::read transaction of 2 bytes on an in-memory port (the driver's own cost: encoding, the
// port calls, the deadline, the parse, the latency estimate; no system call).
#include <benchmark/benchmark.h>

#include <array>
#include <vector>

#include "scripted_port.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/dxl/status_parser.hpp"
#include "snake3/dxl/units.hpp"

namespace {

using namespace snake3::dxl;

void BM_EncodeSyncWrite8GoalSpeed(benchmark::State& state) {
  std::array<std::array<std::uint8_t, 4>, 8> data{};
  std::array<SyncEntry, 8> entries{};
  std::uint16_t goal = 300;
  for (auto _ : state) {
    for (std::uint8_t i = 0; i < 8; ++i) {
      const auto g = static_cast<std::uint16_t>(goal + i);
      data[i] = {lo_byte(g), hi_byte(g), 0x00, 0x01};
      entries[i] = {static_cast<std::uint8_t>(i + 1), data[i]};
    }
    auto p = encode_sync_write(30, 4, entries);
    benchmark::DoNotOptimize(p);
    goal = static_cast<std::uint16_t>(goal == 700 ? 300 : goal + 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * 48);
}

// The same SYNC_WRITE encoded into a packet the caller owns, as Bus::sync_write does (no copy
// of the 259-byte packet into a returned value).
void BM_EncodeSyncWrite8GoalSpeedInPlace(benchmark::State& state) {
  std::array<std::array<std::uint8_t, 4>, 8> data{};
  std::array<SyncEntry, 8> entries{};
  std::uint16_t goal = 300;
  Packet p;
  for (auto _ : state) {
    for (std::uint8_t i = 0; i < 8; ++i) {
      const auto g = static_cast<std::uint16_t>(goal + i);
      data[i] = {lo_byte(g), hi_byte(g), 0x00, 0x01};
      entries[i] = {static_cast<std::uint8_t>(i + 1), data[i]};
    }
    auto s = encode_sync_write(p, 30, 4, entries);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(p);
    goal = static_cast<std::uint16_t>(goal == 700 ? 300 : goal + 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * 48);
}

void BM_ParseStatusStream(benchmark::State& state) {
  // 64 replies to READ(36, 6) from IDs 1..8: 12 bytes each.
  std::vector<std::uint8_t> stream;
  for (int k = 0; k < 64; ++k) {
    const auto id = static_cast<std::uint8_t>(1 + k % 8);
    std::vector<std::uint8_t> p{
        0xFF, 0xFF, id,   8,    0x00, lo_byte(static_cast<std::uint16_t>(500 + k)),
        0x01, 0x10, 0x00, 0x20, 0x04};
    p.push_back(checksum(std::span<const std::uint8_t>(p).subspan(2)));
    stream.insert(stream.end(), p.begin(), p.end());
  }
  StatusParser parser;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    parser.feed(stream, [&](const StatusPacket& s) { sum += s.param_data[0]; });
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 64);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(stream.size()));
}

void BM_BusRead2(benchmark::State& state) {
  // One AX-12 answering at once on an in-memory line (the test double of the bus tests).
  snake3::testing::FakeClock clock;
  snake3::testing::InMemoryServoPort port{clock};
  snake3::hal::NoDirectionPin pin;
  if (!port.open("memory", 1'000'000)) {
    state.SkipWithError("open");
    return;
  }
  Bus bus(port, clock, pin);
  std::array<std::uint8_t, 2> out{};
  std::uint64_t ok = 0;
  for (auto _ : state) {
    auto r = bus.read(1, 36, out);
    ok += r && out[0] == 0x10 + 36 ? 1U : 0U;
    benchmark::DoNotOptimize(ok);
  }
  if (ok != static_cast<std::uint64_t>(state.iterations())) state.SkipWithError("a read failed");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

}  // namespace

BENCHMARK(BM_BusRead2);
BENCHMARK(BM_EncodeSyncWrite8GoalSpeed);
BENCHMARK(BM_EncodeSyncWrite8GoalSpeedInPlace);
BENCHMARK(BM_ParseStatusStream);
