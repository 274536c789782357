// The operator console's cost to the loop: the runtime (Robot::tick) on the real clock against
// `dxl-sim --wire-timing` over a pty at 1 Mbps, 100 Hz for 1000 ticks, with the console's
// hand-offs and server in place and 0 or 5 clients streaming GET /api/telemetry at 25 Hz (each
// also polling GET /api/state at 4 Hz, as the page does). Counters: the loop thread's CPU time
// per tick (mean and 99th percentile, CLOCK_THREAD_CPUTIME_ID: the tick's own work, sleeping
// excluded), the tick's mean bus time, the worst wake-up lateness, missed deadlines, and the
// telemetry events each client received (that they streamed at all). The claim of
// docs/console.md: with 5 clients the tick's cost and lateness stay within 10 % of none.
#include <benchmark/benchmark.h>
#include <httplib.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_dxl_sim.hpp"
#include "console/console_api.hpp"
#include "console/console_server.hpp"
#include "run/console_link.hpp"
#include "run/runtime.hpp"
#include "run/telemetry.hpp"
#include "snake3/config/config.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_port.hpp"

namespace {

using namespace snake3;
using namespace std::chrono_literals;

using bench::DxlSim;

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

void BM_TickWithConsoleClients(benchmark::State& state) {
  const int clients = static_cast<int>(state.range(0));
  auto loaded = config::load_config(std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml");
  if (!loaded) {
    state.SkipWithError("cannot load the configuration");
    return;
  }
  config::Config cfg = *loaded;
  // A pty's reader is woken by the host's scheduler: a reply margin for that, as bench_tick.
  cfg.bus.reply_margin_us = 20000;
  cfg.loop.missed_deadline_budget = 1'000'000;
  const std::string out = "/tmp/bench-console-dxl-sim-" + std::to_string(::getpid()) + ".out";
  DxlSim sim(out);
  if (sim.pty.empty()) {
    state.SkipWithError("dxl-sim gave no pty");
    return;
  }
  hal::TtyPort tty;
  hal::LinuxClock clock;
  hal::NoDirectionPin pin;
  app::ConsoleLink link;
  app::ConsoleSetup setup;
  setup.token = "benchmark-token-0123456789";
  const std::string header = app::TelemetryWriter::header(8);
  for (std::size_t s = 0, c = 0; c != std::string::npos; s = c + 1) {
    c = header.find(',', s);
    setup.telemetry_columns.push_back(header.substr(s, c == std::string::npos ? c : c - s));
  }
  app::ConsoleServer server(setup, link);
  const auto port = server.start("127.0.0.1", 0);
  if (!port) {
    state.SkipWithError(port.error().c_str());
    return;
  }

  app::RunOptions opt;
  opt.port_path = sim.pty;
  opt.duration_s = 3600;
  opt.status_line = false;
  opt.handle_signals = false;
  opt.realtime_priority = true;  // as the firmware runs (SCHED_FIFO when allowed)
  opt.console = &link;
  app::Robot robot(tty, clock, pin, cfg, opt);
  if (!robot.plan_gait() || !robot.open_and_check() || !robot.configure_servos() ||
      !robot.activate() || !robot.begin_loop()) {
    state.SkipWithError("start-up on the virtual bus failed");
    return;
  }

  std::atomic<bool> stop{false};
  std::atomic<long> events{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, p = *port] {
      httplib::Client cl("127.0.0.1", p);
      cl.set_read_timeout(10, 0);
      cl.Get("/api/telemetry", [&](const char* data, std::size_t n) {
        for (std::size_t i = 0; i + 5 < n; ++i) {
          if (std::string_view(data + i, 5) == "data:") events.fetch_add(1);
        }
        return !stop.load();
      });
    });
    threads.emplace_back([&, p = *port] {
      httplib::Client cl("127.0.0.1", p);
      while (!stop.load()) {
        (void)cl.Get("/api/state");
        std::this_thread::sleep_for(250ms);
      }
    });
  }
  for (int i = 0; i < 100; ++i) (void)robot.tick();  // warm-up, clients connecting

  std::vector<double> cpu;
  cpu.reserve(1000);
  for (auto _ : state) {
    for (int i = 0; i < 1000; ++i) {
      const double c0 = thread_cpu_us();
      if (!robot.tick()) {
        state.SkipWithError("the loop stopped");
        break;
      }
      cpu.push_back(thread_cpu_us() - c0);
    }
  }
  stop = true;
  robot.request_stop();
  while (robot.tick()) {
  }
  (void)robot.finish();
  server.stop();
  for (auto& t : threads) t.join();
  std::remove(out.c_str());
  const auto& s = robot.summary();
  double sum = 0;
  for (const double c : cpu) sum += c;
  std::sort(cpu.begin(), cpu.end());
  state.counters["cpu_us_mean"] = cpu.empty() ? 0 : sum / static_cast<double>(cpu.size());
  state.counters["cpu_us_p99"] = cpu.empty() ? 0 : cpu[cpu.size() * 99 / 100];
  state.counters["bus_us_mean"] = s.bus_us_per_tick_mean;
  state.counters["late_us_worst"] = s.worst_late_us;
  state.counters["missed"] = static_cast<double>(s.missed_deadlines);
  state.counters["events_per_client"] =
      clients > 0 ? static_cast<double>(events.load()) / clients : 0.0;
}
BENCHMARK(BM_TickWithConsoleClients)
    ->Arg(0)
    ->Arg(5)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
