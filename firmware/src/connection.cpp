#include "connection.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "exit_codes.hpp"
#include "snake3/config/bus_options.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/linux_direction_pin.hpp"
#include "snake3/hal/linux_serial_port.hpp"
#include "snake3/sim/virtual_bus.hpp"
#if defined(SNAKE3_HAVE_PHYSICS)
#include "snake3/physics/from_config.hpp"
#endif

namespace snake3::app {
namespace {

// Simulated time paced to the wall clock (--sim --realtime): sleeping first waits on
// CLOCK_MONOTONIC until the same offset from the start, then advances the simulation.
class PacedClock final : public hal::Clock {
 public:
  explicit PacedClock(sim::SimClock& sim) : sim_(sim), wall0_(wall_.now()), sim0_(sim.now()) {}
  [[nodiscard]] hal::Nanos now() const override { return sim_.now(); }
  void sleep_until(hal::Nanos t) override {
    wall_.sleep_until(wall0_ + (t - sim0_));
    sim_.sleep_until(t);
  }

 private:
  sim::SimClock& sim_;
  hal::LinuxClock wall_;
  hal::Nanos wall0_;
  hal::Nanos sim0_;
};

}  // namespace

std::vector<FlagSpec> connection_flags() {
  return {
      {"config", true, false, "FILE  robot configuration (YAML, docs/architecture.md)"},
      {"set", true, true, "KEY=VALUE  override a configuration key (repeatable)"},
      {"sim", false, false, "use the in-process virtual servo bus on simulated time"},
      {"sim-chain", true, false, "FILE  --sim chain description with faults (dxl-sim YAML)"},
      {"realtime", false, false, "with --sim: pace simulated time to the wall clock"},
      {"port", true, false, "PATH  serial device (a TTY, or dxl-sim's pty)"},
      {"baud", true, false, "BPS  port rate (default: the configuration's bus.baud)"},
  };
}

std::unique_ptr<config::Config> load_config_from_flags(const ParsedFlags& f, bool config_optional) {
  const auto path = f.get("config");
  const auto overrides = f.all("set");
  if (!path) {
    if (!config_optional) {
      std::fprintf(stderr, "snake3: --config FILE is required\n");
      return nullptr;
    }
    // Commands that need no robot description (relax) run on the schema's bus defaults.
    return std::make_unique<config::Config>();
  }
  auto r = config::load_config(*path, overrides);
  if (!r) {
    std::fprintf(stderr, "snake3: %s\n", r.error().describe().c_str());
    return nullptr;
  }
  return std::make_unique<config::Config>(std::move(r).value());
}

Connection::~Connection() = default;

std::unique_ptr<Connection> Connection::from_flags(const ParsedFlags& f, const config::Config& cfg,
                                                   std::string& error, int& exit_code) {
  exit_code = 2;
  const bool sim = f.has("sim");
  const auto port = f.get("port");
  if (sim == port.has_value()) {
    error = "give exactly one of --sim and --port PATH";
    return nullptr;
  }
  if (!sim && (f.has("sim-chain") || f.has("realtime"))) {
    error = "--sim-chain and --realtime go with --sim";
    return nullptr;
  }
  std::unique_ptr<Connection> c(new Connection());
  c->baud_ = static_cast<std::uint32_t>(cfg.bus.baud_bps);
  if (auto b = f.get("baud")) {
    const auto v = parse_int(*b);
    if (!v || *v <= 0 || *v > 4'000'000) {
      error = fmt::format("--baud: '{}' is not a rate in bps", *b);
      return nullptr;
    }
    c->baud_ = static_cast<std::uint32_t>(*v);
  }
  if (sim) {
    sim::ChainConfig chain;
    if (auto file = f.get("sim-chain")) {
      auto r = sim::load_chain_config(*file);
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
    }
    c->port_ = &c->sim_->port();
    if (f.has("realtime")) {
      c->own_clock_ = std::make_unique<PacedClock>(c->sim_->clock());
      c->clock_ = c->own_clock_.get();
    } else {
      c->clock_ = &c->sim_->clock();
    }
    c->own_pin_ = std::make_unique<hal::NoDirectionPin>();
    c->pin_ = c->own_pin_.get();
    c->path_ = "sim:";
    return c;
  }
  c->tty_ = std::make_unique<hal::LinuxSerialPort>();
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
  c->path_ = *port;
  return c;
}

}  // namespace snake3::app

namespace snake3::app {

hal::SerialStatus Connection::open() {
  if (port_->is_open()) return {};
  return port_->open(path_, baud_);
}

std::unique_ptr<dxl::Bus> Connection::make_bus(const config::Config& cfg) {
  return std::make_unique<dxl::Bus>(*port_, *clock_, *pin_, config::bus_options(cfg));
}

}  // namespace snake3::app

namespace snake3::app {

std::unique_ptr<Connection> Connection::open_from_flags(std::string_view command,
                                                        const ParsedFlags& f,
                                                        const config::Config& cfg, int& exit_code) {
  std::string error;
  exit_code = kExitUsage;
  auto conn = from_flags(f, cfg, error, exit_code);
  if (!conn) {
    std::fprintf(stderr, "snake3 %.*s: %s\n", static_cast<int>(command.size()), command.data(),
                 error.c_str());
    return nullptr;
  }
  if (auto st = conn->open(); !st) {
    spdlog::error("cannot open {}: {}", conn->path(), hal::to_string(st.error()));
    exit_code = kExitStartup;
    return nullptr;
  }
  return conn;
}

}  // namespace snake3::app
