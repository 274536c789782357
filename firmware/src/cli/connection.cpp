#include "cli/connection.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>

#include "cli/exit_codes.hpp"
#include "snake3/config/bus_options.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/linux_direction_pin.hpp"
#include "snake3/hal/tty_port.hpp"
#include "snake3/sim/control_table.hpp"
#include "snake3/sim/dynamics_from_config.hpp"
#include "snake3/sim/virtual_bus.hpp"
#if defined(SNAKE3_HAVE_PHYSICS)
#include "snake3/physics/from_config.hpp"
#endif

namespace snake3::app {
namespace {

// Simulated time paced to the wall clock (--sim --realtime): sleeping first waits on
// CLOCK_MONOTONIC until the same offset from the start, then advances the simulation.
// How far behind the wall each wait finds itself is kept in `pacing`: a wait whose wall target
// has passed already (the process was stopped or starved) returns at once, behind.
class PacedClock final : public hal::Clock {
 public:
  PacedClock(sim::SimClock& sim, Connection::WallPacing& pacing)
      : sim_(sim), pacing_(pacing), wall0_(wall_.now()), sim0_(sim.now()) {}
  [[nodiscard]] hal::Nanos now() const override { return sim_.now(); }
  void sleep_until(hal::Nanos t) override {
    const hal::Nanos target = wall0_ + (t - sim0_);
    wall_.sleep_until(target);
    const hal::Nanos behind = wall_.now() - target;
    ++pacing_.waits;
    if (behind >= std::chrono::milliseconds(1)) ++pacing_.late_waits;
    pacing_.worst_behind = std::max(pacing_.worst_behind, behind);
    sim_.sleep_until(t);
  }

 private:
  sim::SimClock& sim_;
  Connection::WallPacing& pacing_;
  hal::LinuxClock wall_;
  hal::Nanos wall0_;
  hal::Nanos sim0_;
};

}  // namespace

void add_connection_flags(CLI::App& cmd, ConnectionFlags& f) {
  cmd.add_option("--config", f.config, "robot configuration (YAML, docs/architecture.md)")
      ->type_name("FILE");
  cmd.add_option("--set", f.sets, "override a configuration key (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  cmd.add_flag("--sim", f.sim, "use the in-process virtual servo bus on simulated time");
  cmd.add_option("--sim-chain", f.sim_chain, "--sim chain description with faults (dxl-sim YAML)")
      ->type_name("FILE");
  cmd.add_flag("--realtime", f.realtime, "with --sim: pace simulated time to the wall clock");
  cmd.add_option("--port", f.port, "serial device (a TTY, or dxl-sim's pty)")->type_name("PATH");
  cmd.add_option("--baud", f.baud, "port rate in bps (default: the configuration's bus.baud)")
      ->type_name("BPS")
      ->check(CLI::Range(1U, 4'000'000U).description(""));
}

std::unique_ptr<config::Config> load_config_from_flags(const ConnectionFlags& f,
                                                       bool config_optional) {
  if (f.config.empty()) {
    if (!config_optional) {
      std::fprintf(stderr, "snake3: --config FILE is required\n");
      return nullptr;
    }
    // Commands that need no robot description (relax) run on the schema's bus defaults.
    return std::make_unique<config::Config>();
  }
  auto r = config::load_config(f.config, f.sets);
  if (!r) {
    std::fprintf(stderr, "snake3: %s\n", r.error().describe().c_str());
    return nullptr;
  }
  auto cfg = std::make_unique<config::Config>(std::move(r).value());
  if (!cfg->defaulted_sections.empty()) {
    spdlog::info("{}: no {} section; using the schema's defaults (docs/architecture.md)", f.config,
                 fmt::join(cfg->defaulted_sections, ", "));
  }
  return cfg;
}

Connection::~Connection() = default;

std::unique_ptr<Connection> Connection::from_flags(const ConnectionFlags& f,
                                                   const config::Config& cfg, std::string& error,
                                                   int& exit_code) {
  exit_code = 2;
  const bool sim = f.sim;
  if (sim == !f.port.empty()) {
    error = "give exactly one of --sim and --port PATH";
    return nullptr;
  }
  if (!sim && (!f.sim_chain.empty() || f.realtime)) {
    error = "--sim-chain and --realtime go with --sim";
    return nullptr;
  }
  std::unique_ptr<Connection> c(new Connection());
  c->baud_ = f.baud != 0 ? f.baud : static_cast<std::uint32_t>(cfg.bus.baud_bps);
  if (sim) {
    sim::ChainConfig chain;
    if (!f.sim_chain.empty()) {
      auto r = sim::load_chain_config(f.sim_chain);
      if (!r) {
        error = fmt::format("--sim-chain: {}", r.error());
        return nullptr;
      }
      chain = std::move(r).value();
    } else {
      std::vector<int> ids;
      for (const auto& s : cfg.servos) ids.push_back(s.id);
      chain = sim::ChainConfig::with_ids(ids);
      chain.seed = cfg.sim.seed;
      chain.echo = cfg.bus.echo;
      // The simulated chain is one set up for this configuration: its servos at the rate the
      // port opens at (register 1 for a factory chain's 1 Mbps, 6 for the board profile's).
      const std::uint8_t reg = sim::bps_to_baud_reg(c->baud_);
      if (sim::baud_compatible(sim::baud_reg_to_bps(reg), c->baud_)) {
        for (auto& s : chain.servos) s.registers.emplace_back(sim::reg::kBaudRate, reg);
      }
    }
    chain.bus_baud = c->baud_;
    const bool physics = cfg.sim.backend == config::SimBackend::kPhysics;
    // With physics the horns are moved by the MuJoCo body, not by the servo's kinematics.
    if (physics) chain.servo_options.external_motion = true;
    c->sim_ = std::make_unique<sim::VirtualBus>(chain);
    if (physics) {
#if defined(SNAKE3_HAVE_PHYSICS)
      auto m = sim::physics::make_physics_load_model(cfg, c->sim_->chain());
      if (!m) {
        error = fmt::format("sim.backend: physics: {}", m.error());
        return nullptr;
      }
      c->physics_ = m.value().get();
      c->load_model_ = std::move(m).value();
#else
      error =
          "sim.backend: physics: this snake3 was built without MuJoCo (install libmujoco-dev "
          "libqhull-dev and reconfigure)";
      return nullptr;
#endif
    } else if (cfg.robot.links >= 2) {
      // sim.backend: simple with a robot description: the servos carry the planner's inverse
      // dynamics of that body (snake3/sim/dynamics_load_model.hpp). Without one (relax needs no
      // configuration) the chain keeps its SimpleLoadModel.
      auto m = sim::make_dynamics_load_model(cfg, c->sim_->chain());
      if (!m) {
        error = fmt::format("sim.backend: simple: {}", m.error());
        return nullptr;
      }
      c->load_model_ = std::move(m).value();
    }
    c->port_ = &c->sim_->port();
    if (f.realtime) {
      c->own_clock_ = std::make_unique<PacedClock>(c->sim_->clock(), c->pacing_);
      c->paced_ = true;
      c->clock_ = c->own_clock_.get();
    } else {
      c->clock_ = &c->sim_->clock();
    }
    c->own_pin_ = std::make_unique<hal::NoDirectionPin>();
    c->pin_ = c->own_pin_.get();
    c->path_ = "sim:";
    return c;
  }
  c->tty_ = std::make_unique<hal::TtyPort>();
  c->port_ = c->tty_.get();
  c->own_clock_ = std::make_unique<hal::LinuxClock>();
  c->clock_ = c->own_clock_.get();
  if (cfg.bus.direction_pin_gpio) {
    auto pin = std::make_unique<hal::SysfsDirectionPin>(*cfg.bus.direction_pin_gpio);
    if (auto st = pin->open(); !st) {
      exit_code = 5;
      error = fmt::format("bus.direction_pin: GPIO {}: {}", *cfg.bus.direction_pin_gpio,
                          hal::to_string(st.error()));
      return nullptr;
    }
    c->own_pin_ = std::move(pin);
  } else {
    c->own_pin_ = std::make_unique<hal::NoDirectionPin>();
  }
  c->pin_ = c->own_pin_.get();
  c->path_ = f.port;
  return c;
}

}  // namespace snake3::app

namespace snake3::app {

hal::SerialStatus Connection::open() {
  if (port_->is_open()) return {};
  auto st = port_->open(path_, baud_);
  if (st && !simulated()) log_port(path_, baud_, port_->info());
  return st;
}

bool Connection::open_or_report(std::string_view command, int& exit_code) {
  if (auto st = open(); !st) {
    std::fprintf(stderr, "snake3 %.*s: %s\n", static_cast<int>(command.size()), command.data(),
                 describe_open_failure(*port_, path_, baud_, st.error()).c_str());
    exit_code = kExitStartup;
    return false;
  }
  return true;
}

dxl::BusOptions Connection::bus_options(const config::Config& cfg) const {
  return config::bus_options(cfg, port_->info().extra_latency);
}

std::unique_ptr<dxl::Bus> Connection::make_bus(const config::Config& cfg) {
  return std::make_unique<dxl::Bus>(*port_, *clock_, *pin_, bus_options(cfg));
}

std::string describe_open_failure(const hal::SerialPort& port, std::string_view path,
                                  std::uint32_t baud, hal::SerialError error) {
  if (!port.open_error().empty()) return port.open_error();
  return fmt::format("cannot open {} at {} bps: {}", path, baud, hal::to_string(error));
}

void log_port(std::string_view path, std::uint32_t baud, const hal::PortInfo& info) {
  if (info.extra_latency > hal::Nanos{0}) {
    spdlog::info("port {}: {} ({}); {} us added to every reply deadline", path,
                 hal::to_string(info.kind), info.note,
                 std::chrono::duration_cast<std::chrono::microseconds>(info.extra_latency).count());
  } else {
    spdlog::info("port {}: {} ({})", path, hal::to_string(info.kind), info.note);
  }
  // What the driver computed its divisor for: on a board UART the rate it makes may differ from
  // the one asked for (docs/serial-ports.md, "The Mini2440's UART clock").
  if (info.driver_baud != 0) {
    spdlog::info("baud: requested {}, driver reports {}", baud, info.driver_baud);
  } else {
    spdlog::info("baud: requested {}, driver reports nothing (termios2 rate not readable)", baud);
  }
}

}  // namespace snake3::app

namespace snake3::app {

std::unique_ptr<Connection> Connection::open_from_flags(std::string_view command,
                                                        const ConnectionFlags& f,
                                                        const config::Config& cfg, int& exit_code) {
  std::string error;
  exit_code = kExitUsage;
  auto conn = from_flags(f, cfg, error, exit_code);
  if (!conn) {
    std::fprintf(stderr, "snake3 %.*s: %s\n", static_cast<int>(command.size()), command.data(),
                 error.c_str());
    return nullptr;
  }
  if (!conn->open_or_report(command, exit_code)) return nullptr;
  return conn;
}

}  // namespace snake3::app
