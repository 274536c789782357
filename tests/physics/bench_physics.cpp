// Speed of the physics backend: simulated seconds per wall second (Google Benchmark counters
// "sim_s_per_s"), for the 9-link FUM Snake-3 (a) physics alone, goals from the trajectory at
// 100 Hz, (b) behind the virtual bus with the project's driver in the loop (a SYNC_WRITE of
// eight goals and eight 6-byte READs every 10 ms tick, as the firmware's full feedback does),
// and (c) with the firmware in the loop: `snake3 run --sim` with sim.backend: physics in-process
// (the Connection and Robot of the firmware: start-up, EEPROM check, plan, approach, the gait,
// fault monitor and the CoM telemetry columns), configs/fum-snake3.yaml, 5 s of gait.
#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>

#include "fum_body.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/gait/trajectory.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/physics/physics_load_model.hpp"
#include "snake3/physics/world.hpp"
#include "snake3/sim/virtual_bus.hpp"
#if SNAKE3_BENCH_FIRMWARE
#include <filesystem>

#include "cli/connection.hpp"
#include "run/physics_run.hpp"
#include "run/runtime.hpp"
#include "snake3/config/config.hpp"
#endif

namespace {

using namespace snake3;
using namespace snake3::sim::physics;

using namespace snake3::sim::physics::fum_body;
constexpr double kL = kLinkLength, kM = kLinkMass;

void BM_PhysicsAlone(benchmark::State& state) {
  const gait::Trajectory traj(gait::RobotParams::uniform_rods(9, kL, kM), fum_gait());
  gait::JointSample js;
  double simulated = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    auto w = World::create(uniform_body(9, kL, kM), WorldParams{});
    state.ResumeTiming();
    for (int k = 1; k <= 500; ++k) {  // 5 s of crawling
      traj.sample(k * 0.01, js);
      for (int j = 0; j < 8; ++j) w.value()->set_goal(j, js.phi_rad[static_cast<std::size_t>(j)]);
      w.value()->step_to(k * 0.01);
    }
    simulated += 5.0;
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhysicsAlone)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PhysicsBehindTheBus(benchmark::State& state) {
  const gait::Trajectory traj(gait::RobotParams::uniform_rods(9, kL, kM), fum_gait());
  gait::JointSample js;
  double simulated = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::ChainConfig cfg = sim::ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
    cfg.servo_options.external_motion = true;
    sim::VirtualBus vb(cfg);
    std::vector<JointServo> servos;
    for (int id = 1; id <= 8; ++id) servos.push_back({static_cast<std::uint8_t>(id), 0, 1});
    auto m = PhysicsLoadModel::create(uniform_body(9, kL, kM), WorldParams{}, MotorParams{}, servos,
                                      vb.chain());
    vb.set_load_model(m.value().get());
    (void)vb.port().open("sim:", 1'000'000);
    hal::NoDirectionPin pin;
    dxl::Bus bus(vb.port(), vb.clock(), pin);
    const std::array<std::uint8_t, 1> on{1};
    for (std::uint8_t id = 1; id <= 8; ++id) (void)bus.write(id, 24, on);
    state.ResumeTiming();
    std::array<std::array<std::uint8_t, 2>, 8> data{};
    std::array<dxl::SyncEntry, 8> entries{};
    hal::Nanos t = vb.clock().now();
    for (int k = 0; k < 500; ++k) {
      traj.sample(k * 0.01, js);
      for (std::size_t j = 0; j < 8; ++j) {
        const auto u =
            static_cast<std::uint16_t>(std::lround(512.0 + js.phi_rad[j] / sim::kRadPerUnit));
        data[j] = {static_cast<std::uint8_t>(u & 0xFF), static_cast<std::uint8_t>(u >> 8)};
        entries[j] = {static_cast<std::uint8_t>(j + 1), data[j]};
      }
      (void)bus.sync_write(30, 2, entries);
      for (std::uint8_t id = 1; id <= 8; ++id) {
        std::array<std::uint8_t, 6> present{};
        (void)bus.read(id, 36, present);
      }
      t += std::chrono::milliseconds(10);
      vb.clock().sleep_until(t);
    }
    simulated += 5.0;
    vb.set_load_model(nullptr);
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhysicsBehindTheBus)->Unit(benchmark::kMillisecond)->UseRealTime();

#if SNAKE3_BENCH_FIRMWARE
void BM_PhysicsWithTheFirmware(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  const std::vector<std::string> overrides = {"sim.backend=physics"};
  auto cfg =
      config::load_config(std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml", overrides);
  if (!cfg) {
    state.SkipWithError(cfg.error().describe().c_str());
    return;
  }
  const auto csv = (std::filesystem::temp_directory_path() /
                    ("bench-physics-fw-" + std::to_string(::getpid()) + ".csv"))
                       .string();
  double simulated = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    app::ConnectionFlags flags;
    flags.sim = true;
    std::string error;
    int code = 0;
    auto conn = app::Connection::from_flags(flags, *cfg, error, code);
    if (!conn || conn->physics() == nullptr) {
      state.SkipWithError(error.c_str());
      return;
    }
    app::RunOptions opt;
    opt.port_path = conn->path();
    opt.duration_s = 5.0;
    opt.telemetry_path = csv;
    opt.lossless_telemetry = true;
    opt.realtime_priority = false;
    opt.status_line = false;
    opt.handle_signals = false;
    opt.telemetry_extra = app::physics_telemetry(*conn);
    state.ResumeTiming();
    app::Robot robot(conn->port(), conn->clock(), conn->pin(), *cfg, opt);
    if (robot.run() != 0) {
      state.SkipWithError(robot.summary().outcome.c_str());
      return;
    }
    // Everything the body lived through: start-up traffic, the approach, 5 s of gait.
    simulated += conn->physics()->time_s();
  }
  std::filesystem::remove(csv);
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhysicsWithTheFirmware)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

}  // namespace
