// Benchmarks of the gait loop:
//  - BM_TickCpuWithoutIo: one tick's CPU without I/O: the trajectory sample, the goal and speed
//    conversion and SYNC_WRITE encoding for eight servos, eight READ(36, 6) request encodings,
//    and parsing the eight 12-byte replies with the driver's streaming parser.
//  - BM_FullFeedbackLoopRateOverPty: the runtime itself (Robot::tick) against
//    `dxl-sim --wire-timing` at 1 Mbps over a pty, full feedback forced, the loop asked for
//    1000 Hz so that only the bus limits it; the counter `loop_hz` is the achieved rate, to set
//    against the wire-time limit of docs/protocol.md (one SYNC_WRITE + eight
//    reads = ~2.24 ms with return delay 0, ~446 Hz).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include "bench_config.hpp"
#include "bench_dxl_sim.hpp"
#include "run/runtime.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/dxl/packet.hpp"
#include "snake3/dxl/status_parser.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/dxl/wire_budget.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_port.hpp"

namespace {

using namespace snake3;

using bench::fum;

void BM_TickCpuWithoutIo(benchmark::State& state) {
  const auto cfg = fum();
  auto in = config::to_gait(cfg);
  if (!in) std::abort();
  in->gait.duration_s = 20.0;
  const gait::Trajectory traj(in->robot, in->gait);
  const auto joints = app::joint_maps(cfg);
  // Eight replies to READ(36, 6), as the servos would send them.
  std::array<std::uint8_t, 8 * 12> replies{};
  for (std::uint8_t i = 0; i < 8; ++i) {
    std::array<std::uint8_t, 12> r{
        0xFF, 0xFF, static_cast<std::uint8_t>(i + 1), 8, 0, 0x10, 0x02, 0x20, 0x00, 0x30, 0x04, 0};
    r[11] = dxl::checksum(std::span<const std::uint8_t>(r.data() + 2, 9));
    std::copy(r.begin(), r.end(), replies.begin() + i * 12);
  }
  gait::JointSample s{};
  std::array<std::array<std::uint8_t, 4>, 8> data{};
  std::array<dxl::SyncEntry, 8> entries{};
  dxl::StatusParser parser;
  double t = 2.5;
  for (auto _ : state) {
    traj.sample(t, s);
    t += 0.01;
    for (std::size_t j = 0; j < 8; ++j) {
      const auto u = static_cast<std::uint16_t>(joints[j].rad_to_units(s.phi_rad[j]));
      const auto v = dxl::radps_to_speed(s.dphi_radps[j] * 1.2);
      data[j] = {dxl::lo_byte(u), dxl::hi_byte(u), dxl::lo_byte(v), dxl::hi_byte(v)};
      entries[j] = dxl::SyncEntry{joints[j].id, data[j]};
    }
    auto sync = dxl::encode_sync_write(30, 4, entries);
    benchmark::DoNotOptimize(sync);
    double acc = 0;
    for (std::uint8_t id = 1; id <= 8; ++id) {
      auto rd = dxl::encode_read(id, 36, 6);
      benchmark::DoNotOptimize(rd);
    }
    parser.feed(replies, [&](const dxl::StatusPacket& p) {
      const auto prm = p.params();
      acc += joints[p.id - 1U].units_to_rad(dxl::get_u16(prm[0], prm[1])) +
             dxl::present_speed_to_radps(dxl::get_u16(prm[2], prm[3])) +
             dxl::load_to_nm(dxl::get_u16(prm[4], prm[5]));
    });
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_TickCpuWithoutIo);

using bench::DxlSim;

void BM_FullFeedbackLoopRateOverPty(benchmark::State& state) {
  const std::string out = "/tmp/bench-dxl-sim-" + std::to_string(::getpid()) + ".out";
  DxlSim sim(out);
  if (sim.pty.empty()) {
    state.SkipWithError("dxl-sim gave no pty");
    return;
  }
  auto cfg = fum();
  cfg.loop.rate_hz = 1000;  // faster than the bus: the bus sets the pace
  cfg.loop.missed_deadline_budget = 1'000'000;
  cfg.loop.feedback = config::Feedback::kFull;
  // A pty's reader is a process the scheduler wakes at its leisure: a margin for that (as for a
  // USB adapter's latency timer), so a late wake-up costs time, not a missing-reply fault.
  cfg.bus.reply_margin_us = 20000;
  hal::TtyPort port;
  hal::LinuxClock clock;
  hal::NoDirectionPin pin;
  app::RunOptions opt;
  opt.port_path = sim.pty;
  opt.duration_s = 0;
  opt.duration_s = 3600;
  opt.realtime_priority = false;
  opt.status_line = false;
  opt.handle_signals = false;
  opt.adapt_feedback = false;
  app::Robot robot(port, clock, pin, cfg, opt);
  if (!robot.open_and_check() || !robot.configure_servos() || !robot.plan_gait() ||
      !robot.activate() || !robot.begin_loop()) {
    state.SkipWithError("start-up against dxl-sim failed");
    return;
  }
  for (int i = 0; i < 50; ++i) (void)robot.tick();  // warm-up
  const auto t0 = clock.now();
  std::int64_t ticks = 0;
  const auto timeouts0 = robot.bus().stats().timeouts;
  for (auto _ : state) {
    if (!robot.tick()) {
      state.SkipWithError("the loop stopped (fault)");
      break;
    }
    ++ticks;
  }
  const double s = std::chrono::duration<double>(clock.now() - t0).count();
  state.counters["loop_hz"] = static_cast<double>(ticks) / s;
  state.counters["wire_limit_hz"] =
      1e9 / static_cast<double>(dxl::tick_wire_time(8, 8, 1'000'000, 0).count());
  state.counters["timeouts"] = static_cast<double>(robot.bus().stats().timeouts - timeouts0);
  (void)robot.finish();
  std::remove(out.c_str());
}
BENCHMARK(BM_FullFeedbackLoopRateOverPty)
    ->Iterations(2000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace
