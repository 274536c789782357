#pragma once
// What a subcommand talks to: `--sim` (the in-process virtual bus on simulated time, optionally
// paced to the wall clock with --realtime, faults from --sim-chain FILE) or `--port PATH`
// (a TTY or dxl-sim's pty: hal::TtyPort + LinuxClock, and the configured direction pin).
// The only place that chooses a backend.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "cli/cli.hpp"
#include "snake3/config/config.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/hal/clock.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::sim {
class VirtualBus;
class LoadModel;
namespace physics {
class PhysicsLoadModel;
}
}  // namespace snake3::sim

namespace snake3::app {

// The flags every bus subcommand takes (add_connection_flags registers them).
struct ConnectionFlags {
  std::string config;             // --config FILE; empty: not given
  std::vector<std::string> sets;  // --set KEY=VALUE, in order
  bool sim = false;               // --sim
  std::string sim_chain;          // --sim-chain FILE; empty: the configuration's servos
  bool realtime = false;          // --realtime (with --sim)
  std::string port;               // --port PATH; empty: not given
  std::uint32_t baud = 0;         // --baud BPS; 0: the configuration's bus.baud
};
// --config, --set, --sim, --sim-chain, --realtime, --port, --baud on `cmd`, bound to `f`.
void add_connection_flags(CLI::App& cmd, ConnectionFlags& f);
// The configuration: --config FILE (required unless `config_optional`) with --set overrides.
// On error prints the message naming the key and returns nullptr (exit 2).
[[nodiscard]] std::unique_ptr<config::Config> load_config_from_flags(const ConnectionFlags& f,
                                                                     bool config_optional = false);

// Why `port` failed to open `path` at `baud` with `error`, in one line naming the path.
[[nodiscard]] std::string describe_open_failure(const hal::SerialPort& port, std::string_view path,
                                                std::uint32_t baud, hal::SerialError error);
// Logs the kind of the port open on `path`, the latency it adds, its note, and the rate `baud`
// asked for beside the one the driver reports back.
void log_port(std::string_view path, std::uint32_t baud, const hal::PortInfo& info);

class Connection {
 public:
  ~Connection();
  [[nodiscard]] hal::SerialPort& port() { return *port_; }
  [[nodiscard]] hal::Clock& clock() { return *clock_; }
  [[nodiscard]] hal::DirectionPin& pin() { return *pin_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::uint32_t baud() const { return baud_; }
  [[nodiscard]] bool simulated() const { return sim_ != nullptr; }
  // --sim --realtime: how the simulation kept pace with the wall clock (simulated time stands
  // still while the process is stopped, so lateness on it says nothing). A wait is "late" when
  // the wall clock was already a millisecond or more past the point it was to wait for.
  struct WallPacing {
    hal::Nanos worst_behind{0};
    std::int64_t waits = 0;
    std::int64_t late_waits = 0;
  };
  // nullptr unless the clock is paced to the wall (--sim --realtime).
  [[nodiscard]] const WallPacing* wall_pacing() const { return paced_ ? &pacing_ : nullptr; }
  [[nodiscard]] sim::VirtualBus* virtual_bus() { return sim_.get(); }
  // The MuJoCo body behind the virtual bus (sim.backend: physics); nullptr otherwise.
  [[nodiscard]] sim::physics::PhysicsLoadModel* physics() { return physics_; }
  // Opens the port at baud() (nothing when open already); a TTY's kind and note (what was
  // found or changed, such as a USB adapter's latency timer) go to the log.
  hal::SerialStatus open();
  // open(), and on failure prints "snake3 <command>: <why, naming the path>" (such as
  // "/dev/null is not a terminal (...)" or "/dev/ttyUSB0: port busy (held by PID 812)"), sets
  // `exit_code` to 5 and returns false.
  [[nodiscard]] bool open_or_report(std::string_view command, int& exit_code);
  // The configuration's bus options on this port: the open port's extra latency (a USB
  // adapter's latency timer) is added to os_latency.
  [[nodiscard]] dxl::BusOptions bus_options(const config::Config& cfg) const;
  // A bus master on this connection with bus_options().
  [[nodiscard]] std::unique_ptr<dxl::Bus> make_bus(const config::Config& cfg);

  // Builds the connection from --sim/--sim-chain/--realtime or --port/--baud. The port is not
  // opened (the runtime opens it). On error sets `error` and `exit_code` (2 usage, 5 GPIO).
  static std::unique_ptr<Connection> from_flags(const ConnectionFlags& f, const config::Config& cfg,
                                                std::string& error, int& exit_code);
  // from_flags() then open_or_report(), for the one-shot bus commands (relax, set-id,
  // set-baud, calibrate): on error prints "snake3 <command>: ...", sets `exit_code` (2 usage,
  // 5 port or GPIO) and returns nullptr.
  static std::unique_ptr<Connection> open_from_flags(std::string_view command,
                                                     const ConnectionFlags& f,
                                                     const config::Config& cfg, int& exit_code);

 private:
  Connection() = default;
  // Declared before sim_: the chain holds a pointer to it, so it must be destroyed after.
  std::unique_ptr<sim::LoadModel> load_model_;
  sim::physics::PhysicsLoadModel* physics_ = nullptr;
  std::unique_ptr<sim::VirtualBus> sim_;
  std::unique_ptr<hal::SerialPort> tty_;
  std::unique_ptr<hal::Clock> own_clock_;
  std::unique_ptr<hal::DirectionPin> own_pin_;
  hal::SerialPort* port_ = nullptr;
  hal::Clock* clock_ = nullptr;
  hal::DirectionPin* pin_ = nullptr;
  std::string path_;
  std::uint32_t baud_ = 0;
  bool paced_ = false;
  WallPacing pacing_{};
};

}  // namespace snake3::app
