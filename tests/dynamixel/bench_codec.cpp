// Google Benchmark: encoding the per-tick SYNC_WRITE (goal + speed to 8 servos), parsing a
// stream of status packets (READ replies of position, speed and load; whole, and in pieces as a
// UART or the vendor's SDK hands them over), and one whole Bus::read transaction of 2 bytes on an
// in-memory port (the driver's own cost: encoding, the port calls, the deadline, the parse, the
// latency estimate; no system call).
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

// The same 64 replies fed to the parser one whole packet at a time (Arg 1), in two halves
// (Arg 2, each half one feed), in four pieces of 3 bytes (Arg 4) and byte by byte (Arg 12):
// a UART driver hands a reply over in pieces. Per packet; compare Arg 2 with Arg 1.
void BM_ParseStatusInPieces(benchmark::State& state) {
  std::vector<std::uint8_t> stream;
  for (int k = 0; k < 64; ++k) {
    const auto id = static_cast<std::uint8_t>(1 + k % 8);
    std::vector<std::uint8_t> p{
        0xFF, 0xFF, id,   8,    0x00, lo_byte(static_cast<std::uint16_t>(500 + k)),
        0x01, 0x10, 0x00, 0x20, 0x04};
    p.push_back(checksum(std::span<const std::uint8_t>(p).subspan(2)));
    stream.insert(stream.end(), p.begin(), p.end());
  }
  const auto pieces = static_cast<std::size_t>(state.range(0));
  const std::size_t piece = 12 / pieces;
  const std::span<const std::uint8_t> all(stream);
  StatusParser parser;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    for (std::size_t off = 0; off < all.size(); off += piece) {
      parser.feed(all.subspan(off, piece), [&](const StatusPacket& s) { sum += s.param_data[0]; });
    }
    benchmark::DoNotOptimize(sum);
  }
  if (parser.stats().packets != 64U * static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("a packet was lost");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 64);
}

// The way ROBOTIS' DynamixelSDK reads a status packet: 6 bytes (header, ID, LEN, error and one
// parameter), then the rest. Range 0: parameters a reply (2: a READ of Present Position, 8
// bytes, fed 6 + 2; 6: the loop's READ(36, 6), 12 bytes, fed 6 + 6, the same feeds as
// BM_ParseStatusInPieces/2). Range 1: 0 feeds each packet whole (one call a packet, the
// reference), 1 feeds it 6 bytes and then the rest. 64 packets from IDs 1..8; compare /1 with
// /0 of the same size.
void BM_ParseStatusSixThenRest(benchmark::State& state) {
  const auto params = static_cast<std::size_t>(state.range(0));
  const bool split = state.range(1) != 0;
  std::vector<std::uint8_t> stream;
  for (int k = 0; k < 64; ++k) {
    std::vector<std::uint8_t> p{0xFF, 0xFF, static_cast<std::uint8_t>(1 + k % 8),
                                static_cast<std::uint8_t>(params + 2), 0x00};
    for (std::size_t i = 0; i < params; ++i)
      p.push_back(static_cast<std::uint8_t>(static_cast<std::size_t>(k) + i));
    p.push_back(checksum(std::span<const std::uint8_t>(p).subspan(2)));
    stream.insert(stream.end(), p.begin(), p.end());
  }
  const std::size_t size = params + 6;
  const std::size_t first = split ? 6 : size;
  const std::span<const std::uint8_t> all(stream);
  StatusParser parser;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    for (std::size_t off = 0; off < all.size(); off += size) {
      parser.feed(all.subspan(off, first), [&](const StatusPacket& s) { sum += s.param_data[0]; });
      if (split) {
        parser.feed(all.subspan(off + first, size - first),
                    [&](const StatusPacket& s) { sum += s.param_data[0]; });
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  if (parser.stats().packets != 64U * static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("a packet was lost");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 64);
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
BENCHMARK(BM_ParseStatusInPieces)->Arg(1)->Arg(2)->Arg(4)->Arg(12);
BENCHMARK(BM_ParseStatusSixThenRest)->Args({2, 0})->Args({2, 1})->Args({6, 0})->Args({6, 1});
