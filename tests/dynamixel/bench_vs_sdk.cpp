// Google Benchmark: this driver beside ROBOTIS' DynamixelSDK (Protocol 1.0), both in one
// binary, on the same in-memory line to one AX-12 (InMemoryLine below: the request written is
// answered at once with a READ reply of bytes 0x10 + address..; reads return what is asked
// for, up to what is there). Built only when CMake is given a DynamixelSDK checkout:
//   cmake --preset default -DSNAKE3_DXL_SDK_DIR=/path/to/DynamixelSDK
//   cmake --build build --target bench_vs_sdk && build/bench/bench_vs_sdk
// No SDK code is part of this repository; the benchmark compiles the checkout's C++ sources.
//
// What each side includes:
//  - Read2 (a 2-byte READ transaction, Present Position):
//      ours: Bus::read - the encode, the port calls (flush, write, drain, read) through
//      hal::SerialPort onto the line, the deadline, the streaming parse, the latency estimate;
//      the SDK: Protocol1PacketHandler::read2ByteTxRx - its encode and checksum, clearPort,
//      writePort, setPacketTimeout, rxPacket (a read of 6 bytes, then the rest), the copy of
//      the data, and the malloc/free of its receive buffer that readTxRx does per call. Its
//      PortHandler here is the line (no clock: isPacketTimeout is never reached on success).
//  - Parse64 (64 twelve-byte READ(36, 6) replies from IDs 1..8):
//      ours: StatusParser::feed, the 768 bytes fed at once (Whole), or 6 bytes at a time
//      (Pieces6, the way the SDK reads: 6 bytes, then the rest);
//      the SDK: rxPacket 64 times over the line holding the stream (it reads 6 bytes, then 6).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

// The SDK's headers are not warning-clean under this project's flags.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include "dynamixel_sdk/port_handler.h"
#include "dynamixel_sdk/protocol1_packet_handler.h"
#pragma GCC diagnostic pop

#include "fake_port.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/dxl/status_parser.hpp"
#include "snake3/dxl/units.hpp"

namespace {

using namespace snake3;

// The line both sides talk to: one AX-12 at ID 1 answering at once, in fixed storage.
class InMemoryLine {
 public:
  void write(const std::uint8_t* bytes, std::size_t n) {
    size_ = 0;
    pos_ = 0;
    if (n < 6 || bytes[2] != 1) return;
    std::uint8_t count = 0;
    buf_[0] = 0xFF;
    buf_[1] = 0xFF;
    buf_[2] = 1;
    buf_[4] = 0;
    if (bytes[4] == 0x02 && n >= 8) {
      count = bytes[6];
      for (std::uint8_t k = 0; k < count; ++k)
        buf_[5U + k] = static_cast<std::uint8_t>(0x10U + bytes[5] + k);
    }
    buf_[3] = static_cast<std::uint8_t>(count + 2);
    unsigned sum = 0;
    for (std::size_t i = 2; i < 5U + count; ++i) sum += buf_[i];
    buf_[5U + count] = static_cast<std::uint8_t>(~sum & 0xFFU);
    size_ = 6U + count;
  }
  // Puts `bytes` on the line to be read (the parse benchmarks).
  void preload(const std::vector<std::uint8_t>& bytes) {
    std::copy(bytes.begin(), bytes.end(), buf_.begin());
    size_ = bytes.size();
    pos_ = 0;
  }
  std::size_t read(std::uint8_t* out, std::size_t n) {
    const std::size_t k = std::min(n, size_ - pos_);
    std::memcpy(out, buf_.data() + pos_, k);
    pos_ += k;
    return k;
  }
  [[nodiscard]] std::size_t available() const { return size_ - pos_; }
  void clear() { pos_ = size_ = 0; }

 private:
  std::array<std::uint8_t, 1024> buf_{};
  std::size_t size_ = 0;
  std::size_t pos_ = 0;
};

// Our side: hal::SerialPort over the line (reads return what is there, up to the buffer).
class OurPort final : public hal::SerialPort {
 public:
  OurPort(InMemoryLine& line, testing::FakeClock& clock) : line_(line), clock_(clock) {}
  hal::SerialStatus open_impl(std::string_view, std::uint32_t) override { return {}; }
  void close_impl() override {}
  [[nodiscard]] bool is_open() const override { return true; }
  hal::SerialStatus set_baud_impl(std::uint32_t) override { return {}; }
  [[nodiscard]] std::uint32_t baud() const override { return 1'000'000; }
  hal::SerialCount write_impl(std::span<const std::uint8_t> bytes) override {
    line_.write(bytes.data(), bytes.size());
    return bytes.size();
  }
  hal::SerialCount read_impl(std::span<std::uint8_t> buf, hal::Nanos deadline) override {
    if (line_.available() == 0) {
      clock_.sleep_until(deadline);
      return std::size_t{0};
    }
    return line_.read(buf.data(), buf.size());
  }
  hal::SerialStatus flush_input_impl() override {
    line_.clear();
    return {};
  }
  hal::SerialStatus drain_output_impl() override { return {}; }

 private:
  InMemoryLine& line_;
  testing::FakeClock& clock_;
};

// The SDK's side: its PortHandler over the same line.
class SdkPort final : public dynamixel::PortHandler {
 public:
  explicit SdkPort(InMemoryLine& line) : line_(line) { is_using_ = false; }
  bool openPort() override { return true; }
  void closePort() override {}
  void clearPort() override { line_.clear(); }
  void setPortName(const char*) override {}
  char* getPortName() override { return name_; }
  bool setBaudRate(const int) override { return true; }
  int getBaudRate() override { return 1'000'000; }
  int getBytesAvailable() override { return static_cast<int>(line_.available()); }
  int readPort(uint8_t* packet, int length) override {
    return static_cast<int>(line_.read(packet, static_cast<std::size_t>(length)));
  }
  int writePort(uint8_t* packet, int length) override {
    line_.write(packet, static_cast<std::size_t>(length));
    return length;
  }
  void setPacketTimeout(uint16_t) override {}
  void setPacketTimeout(double) override {}
  bool isPacketTimeout() override { return true; }  // nothing more will come

 private:
  InMemoryLine& line_;
  char name_[8] = "memory";
};

std::vector<std::uint8_t> stream_of_64() {
  std::vector<std::uint8_t> stream;
  for (int k = 0; k < 64; ++k) {
    const auto id = static_cast<std::uint8_t>(1 + k % 8);
    std::vector<std::uint8_t> p{
        0xFF, 0xFF, id,   8,    0x00, dxl::lo_byte(static_cast<std::uint16_t>(500 + k)),
        0x01, 0x10, 0x00, 0x20, 0x04};
    p.push_back(dxl::checksum(std::span<const std::uint8_t>(p).subspan(2)));
    stream.insert(stream.end(), p.begin(), p.end());
  }
  return stream;
}

void BM_Ours_Read2(benchmark::State& state) {
  InMemoryLine line;
  testing::FakeClock clock;
  OurPort port(line, clock);
  hal::NoDirectionPin pin;
  if (!port.open("memory", 1'000'000)) {
    state.SkipWithError("open");
    return;
  }
  dxl::Bus bus(port, clock, pin);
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

void BM_Sdk_Read2(benchmark::State& state) {
  InMemoryLine line;
  SdkPort port(line);
  auto* ph = dynamixel::Protocol1PacketHandler::getInstance();
  std::uint64_t ok = 0;
  for (auto _ : state) {
    std::uint16_t data = 0;
    std::uint8_t error = 0;
    const int r = ph->read2ByteTxRx(&port, 1, 36, &data, &error);
    ok += r == COMM_SUCCESS && (data & 0xFFU) == 0x10 + 36 ? 1U : 0U;
    benchmark::DoNotOptimize(ok);
  }
  if (ok != static_cast<std::uint64_t>(state.iterations())) state.SkipWithError("a read failed");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_Ours_Parse64Whole(benchmark::State& state) {
  const auto stream = stream_of_64();
  dxl::StatusParser parser;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    parser.feed(stream, [&](const dxl::StatusPacket& s) { sum += s.param_data[0]; });
    benchmark::DoNotOptimize(sum);
  }
  if (parser.stats().packets != 64U * static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("a packet was lost");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 64);
}

void BM_Ours_Parse64Pieces6(benchmark::State& state) {
  const auto stream = stream_of_64();
  dxl::StatusParser parser;
  std::uint64_t sum = 0;
  const std::span<const std::uint8_t> all(stream);
  for (auto _ : state) {
    for (std::size_t off = 0; off < all.size(); off += 6) {
      parser.feed(all.subspan(off, 6), [&](const dxl::StatusPacket& s) { sum += s.param_data[0]; });
    }
    benchmark::DoNotOptimize(sum);
  }
  if (parser.stats().packets != 64U * static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("a packet was lost");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 64);
}

void BM_Sdk_Parse64(benchmark::State& state) {
  const auto stream = stream_of_64();
  InMemoryLine line;
  SdkPort port(line);
  auto* ph = dynamixel::Protocol1PacketHandler::getInstance();
  std::array<std::uint8_t, 256> rx{};
  std::uint64_t sum = 0;
  std::uint64_t good = 0;
  for (auto _ : state) {
    line.preload(stream);
    for (int k = 0; k < 64; ++k) {
      good += ph->rxPacket(&port, rx.data()) == COMM_SUCCESS ? 1U : 0U;
      sum += rx[5];
    }
    benchmark::DoNotOptimize(sum);
  }
  if (good != 64U * static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("a packet was lost");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 64);
}

}  // namespace

// Interleaved: each of ours beside the SDK's counterpart.
BENCHMARK(BM_Ours_Read2);
BENCHMARK(BM_Sdk_Read2);
BENCHMARK(BM_Ours_Parse64Whole);
BENCHMARK(BM_Ours_Parse64Pieces6);
BENCHMARK(BM_Sdk_Parse64);
