// dxl-sim: a chain of virtual AX-12s behind a pseudo-terminal, so the real firmware binary (or
// any Dynamixel tool) talks to it through a real TTY.
//
// The first line of stdout is the slave path (flushed at once), e.g. "/dev/pts/7". The daemon
// serves until SIGINT/SIGTERM, then removes its --link and exits 0.
//
// Baud on a pty: a pty has no line rate (under qemu-arm termios may even read back 0), so the
// daemon never looks at it. The "bus baud" is --master-baud, the rate the master is said to use
// (default: the servos' initial rate). Each servo hears the master only while its Baud Rate
// register gives a rate within 3 % of the bus baud: write Baud Rate 34 (57 142 bps) to a servo
// of a 1 Mbps chain and it goes silent, as a real one would; start the daemon with
// --master-baud 57600 to talk to it again. With --follow-line-rate the bus baud is instead the
// rate the master last set on its side of the pty (termios2, read before each chunk it sends):
// a master that moves the servos to a new rate and then switches its port (`snake3 set-baud`)
// is heard at the new rate, as on a real wire.
//
// Time is hal::LinuxClock (CLOCK_MONOTONIC) from start-up: motion, alarms and faults (--silent
// 3@2.5) follow it.
#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

// GCC 12 reports a false "potential null pointer dereference" inside CLI11's split() (a
// std::vector<std::string> growing) at -O2; the header is Debian's, so the warning is
// silenced for it alone.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#if defined(SNAKE3_HAVE_PHYSICS)
#include "snake3/config/config.hpp"
#include "snake3/physics/from_config.hpp"
#endif
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_device.hpp"
#include "snake3/sim/chain.hpp"
#include "snake3/sim/chain_config.hpp"

namespace {

using snake3::hal::Nanos;
namespace sim = snake3::sim;

volatile sig_atomic_t g_stop = 0;
extern "C" void on_signal(int /*sig*/) {
  g_stop = 1;
}

std::optional<double> to_double(std::string_view s) {
  if (s.empty()) return std::nullopt;
  std::string tmp(s);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(tmp.c_str(), &end);
  if (errno != 0 || end != tmp.c_str() + tmp.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<long long> to_int(std::string_view s) {
  long long v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

Nanos seconds_to_ns(double s) {
  return Nanos{static_cast<std::int64_t>(std::llround(s * 1e9))};
}

// "3@2.5" (or "3:2.5") -> {3, 2.5 s}
std::optional<sim::TimedFault> timed_fault(std::string_view s) {
  const auto at = s.find_first_of("@:");
  if (at == std::string_view::npos) return std::nullopt;
  auto id = to_int(s.substr(0, at));
  auto t = to_double(s.substr(at + 1));
  if (!id || *id < 0 || *id > 253 || !t || *t < 0) return std::nullopt;
  return sim::TimedFault{static_cast<std::uint8_t>(*id), seconds_to_ns(*t)};
}

// "2:overload@0.5" -> {2, overload, 0.5 s}
std::optional<sim::AlarmFault> alarm_fault(std::string_view s) {
  const auto colon = s.find(':');
  if (colon == std::string_view::npos) return std::nullopt;
  const auto rest = s.substr(colon + 1);
  const auto at = rest.find('@');
  if (at == std::string_view::npos) return std::nullopt;
  auto kind = sim::parse_alarm_kind(rest.substr(0, at));
  auto f = timed_fault(std::string(s.substr(0, colon)) + std::string(rest.substr(at)));
  if (!kind || !f) return std::nullopt;
  return sim::AlarmFault{f->id, *kind, f->at};
}

struct Options {
  std::optional<std::string> config, link, log, physics;
  std::optional<std::vector<int>> ids;
  std::optional<long long> baud;
  std::optional<std::uint32_t> master_baud;
  bool echo = false, wire_timing = false, follow_line_rate = false;
  std::optional<std::uint64_t> seed;
  std::optional<double> drop, corrupt, corrupt_replies;
  std::optional<long long> delay_us;
  std::vector<sim::TimedFault> silent, stuck, torque_off, brownout;
  std::vector<sim::AlarmFault> alarms;
  std::optional<double> vanish_at;
  // SCHED_FIFO priority asked for (0: none, stay at normal priority).
  int rt_priority = 40;
};

// Validators: each value is checked by the same function that converts it after parsing, so
// what passes the check always converts (CLI11's own integer parsing would take "010" as octal).
CLI::Validator integer_in(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& v) -> std::string {
        const auto n = to_int(v);
        if (!n) return "'" + v + "' is not an integer";
        if (*n < lo || *n > hi) {
          return "'" + v + "' is out of range " + std::to_string(lo) + ".." + std::to_string(hi);
        }
        return {};
      },
      "", "integer");
}

CLI::Validator number_in(double lo, double hi, const std::string& what) {
  return CLI::Validator(
      [lo, hi, what](std::string& v) -> std::string {
        const auto x = to_double(v);
        if (!x || *x < lo || *x > hi) return "'" + v + "' is not " + what;
        return {};
      },
      "", "number");
}

template <class Parse>
CLI::Validator shaped(Parse parse, const std::string& shape) {
  return CLI::Validator(
      [parse, shape](std::string& v) -> std::string {
        if (!parse(v)) return "'" + v + "' is not " + shape;
        return {};
      },
      "", "shape");
}

// Parses the command line into `o`. Returns nullopt to go on, or the exit code: 0 after
// --help, 2 for every usage error (unknown flag, bad value, missing value), with a message.
std::optional<int> parse_args(int argc, char** argv, Options& o) {
  CLI::App app{
      "dxl-sim: a chain of virtual AX-12 servos behind a pseudo-terminal. The first line of "
      "stdout is the slave path; serves until SIGINT/SIGTERM (exit 0).",
      "dxl-sim"};
  app.get_formatter()->column_width(28);
  const auto text = [](std::optional<std::string>& out) {
    return [&out](const std::string& v) { out = v; };
  };
  app.add_option_function<std::string>(
         "--ids", [&o](const std::string& v) { o.ids = sim::parse_ids(v); },
         "servo IDs, e.g. 1-8 or 1,3,5-7 (default 1-8, or the config's)")
      ->type_name("LIST")
      ->check(shaped([](const std::string& v) { return sim::parse_ids(v).has_value(); },
                     "an ID list (1-8, 1,3,5-7)"));
  app.add_option_function<std::string>(
         "--baud", [&o](const std::string& v) { o.baud = *to_int(v); },
         "the servos' initial baud: N <= 254 is the Baud Rate register value (1 = 1 Mbps), "
         "N > 254 is bits per second (57600 -> register 34)")
      ->type_name("N")
      ->check(integer_in(0, 4'000'000));
  app.add_option_function<std::string>(
         "--master-baud",
         [&o](const std::string& v) { o.master_baud = static_cast<std::uint32_t>(*to_int(v)); },
         "the rate the master uses (default: the servos' rate); servos more than 3 % off it hear "
         "nothing")
      ->type_name("BPS")
      ->check(integer_in(1, 4'000'000));
  app.add_option_function<std::string>("--config", text(o.config),
                                       "chain description (YAML); flags given as well override it")
      ->type_name("FILE");
  app.add_option_function<std::string>(
         "--physics", text(o.physics),
         "the horns move a MuJoCo body built from this snake3 configuration")
      ->type_name("ROBOT.yaml");
  app.add_option_function<std::string>("--link", text(o.link),
                                       "make a symlink PATH -> the slave pty (removed at exit)")
      ->type_name("PATH");
  app.add_flag("--follow-line-rate", o.follow_line_rate,
               "the master's rate is the one it sets on the pty (termios2), not --master-baud");
  app.add_flag("--echo", o.echo, "send every received byte back first (TX/RX-tied wiring)");
  app.add_flag("--wire-timing", o.wire_timing,
               "hold each reply for its return delay and wire time");
  app.add_option_function<std::string>("--log", text(o.log),
                                       "every packet in and out, decoded, one line each")
      ->type_name("FILE");
  app.add_option_function<std::string>(
         "--seed", [&o](const std::string& v) { o.seed = static_cast<std::uint64_t>(*to_int(v)); },
         "seed of the fault draws (default 1)")
      ->type_name("N")
      ->check(integer_in(0, std::numeric_limits<long long>::max()));
  app.add_option_function<std::string>(
         "--drop", [&o](const std::string& v) { o.drop = *to_double(v); },
         "drop a reply with probability P")
      ->type_name("P")
      ->check(number_in(0.0, 1.0, "a probability 0..1"));
  app.add_option_function<std::string>(
         "--corrupt", [&o](const std::string& v) { o.corrupt = *to_double(v); },
         "flip a bit of a reply byte with probability P")
      ->type_name("P")
      ->check(number_in(0.0, 1.0, "a probability 0..1"));
  app.add_option_function<std::string>(
         "--corrupt-replies", [&o](const std::string& v) { o.corrupt_replies = *to_double(v); },
         "flip one bit of a reply (one byte of it) with probability P per reply")
      ->type_name("P")
      ->check(number_in(0.0, 1.0, "a probability 0..1"));
  app.add_option_function<std::string>(
         "--delay-us", [&o](const std::string& v) { o.delay_us = *to_int(v); },
         "delay every reply by N µs")
      ->type_name("N")
      ->check(integer_in(0, 10'000'000));
  const auto timed = [&app](const char* name, std::vector<sim::TimedFault>& out, const char* what) {
    app.add_option_function<std::vector<std::string>>(
           name,
           [&out](const std::vector<std::string>& v) {
             for (const auto& x : v) out.push_back(*timed_fault(x));
           },
           what)
        ->check(shaped([](const std::string& v) { return timed_fault(v).has_value(); },
                       "ID@SECONDS (ID 0..253, SECONDS >= 0; ID:SECONDS too)"))
        ->type_name("ID@T")
        ->expected(1)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  };
  timed("--silent", o.silent, "servo ID goes silent T s after start (repeatable)");
  timed("--stuck", o.stuck, "servo ID stops moving at T s (repeatable)");
  timed("--torque-off-at", o.torque_off,
        "servo ID's Torque Enable is written 0 at T s, as by another program (repeatable)");
  timed("--brownout-at", o.brownout,
        "servo ID browns out at T s: torque off, goal = present, RAM registers back to their "
        "power-on values, EEPROM kept (repeatable)");
  app.add_option_function<std::vector<std::string>>(
         "--alarm",
         [&o](const std::vector<std::string>& v) {
           for (const auto& x : v) o.alarms.push_back(*alarm_fault(x));
         },
         "KIND = overload|overheat|voltage raised at T s (repeatable)")
      ->type_name("ID:KIND@T")
      ->check(shaped([](const std::string& v) { return alarm_fault(v).has_value(); },
                     "ID:overload|overheat|voltage@SECONDS"))
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option_function<std::string>(
         "--vanish-at", [&o](const std::string& v) { o.vanish_at = *to_double(v); },
         "close the pty at T s: the bus disappears")
      ->type_name("T")
      ->check(number_in(0.0, std::numeric_limits<double>::max(), "a time >= 0 s"));
  app.add_option_function<std::string>(
         "--rt-priority",
         [&o](const std::string& v) { o.rt_priority = static_cast<int>(*to_int(v)); },
         "SCHED_FIFO priority to ask for (default 40, below snake3's loop at 50; 0: normal "
         "priority); what was granted is logged")
      ->type_name("N")
      ->check(integer_in(0, 99));
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "dxl-sim: %s\nRun 'dxl-sim --help' for the options.\n", e.what());
    return 2;
  }
  if (o.baud && *o.baud > 254) {
    const auto bps = static_cast<std::uint32_t>(*o.baud);
    const std::uint8_t r = sim::bps_to_baud_reg(bps);
    if (!sim::baud_compatible(sim::baud_reg_to_bps(r), bps)) {
      std::fprintf(stderr, "dxl-sim: --baud: %u bps: no AX-12 rate within 3 %%\n", bps);
      return 2;
    }
  }
  return std::nullopt;
}

// Asks for SCHED_FIFO at `priority` (0: asks nothing) and says what it got, in one line: the
// servos' replies then wait for no ordinary work on a loaded host (the pty's own kernel work
// still runs at normal priority).
std::string enter_realtime(int priority) {
  if (priority == 0) return "normal priority (--rt-priority 0)";
  sched_param sp{};
  sp.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    return std::string("SCHED_FIFO priority ") + std::to_string(priority) + " refused (" +
           std::strerror(errno) + "): normal priority (run as root or with CAP_SYS_NICE)";
  }
  return std::string("SCHED_FIFO priority ") + std::to_string(priority);
}

bool set_raw(int fd) {
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) return false;
  cfmakeraw(&tio);
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  return tcsetattr(fd, TCSANOW, &tio) == 0;
}

// Writes all of `data` to the master unless the slave side is not draining (then drops the
// rest, as bytes on a wire nobody listens to are lost).
void write_all(int fd, const std::uint8_t* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return;
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (const auto done = parse_args(argc, argv, opt)) return *done;

  sim::ChainConfig cfg = sim::ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
  cfg.wire_timing = false;
  if (opt.config) {
    auto loaded = sim::load_chain_config(*opt.config);
    if (!loaded) {
      std::fprintf(stderr, "dxl-sim: %s\n", loaded.error().c_str());
      return 2;
    }
    cfg = std::move(loaded).value();
    if (!opt.wire_timing) cfg.wire_timing = false;  // the daemon's default unless asked
  }
  if (opt.ids) {
    std::vector<sim::ServoConfig> servos;
    for (int id : *opt.ids) {
      sim::ServoConfig sc{static_cast<std::uint8_t>(id), {}};
      for (const auto& old : cfg.servos) {
        if (old.id == sc.id) sc = old;  // keep the config's registers for listed IDs
      }
      servos.push_back(sc);
    }
    cfg.servos = std::move(servos);
  }
  if (opt.baud) {
    // <= 254: the register value; above: bits per second (checked to have an AX-12 rate), which
    // is then also the master's rate unless --master-baud says otherwise.
    std::uint8_t baud_reg = 0;
    if (*opt.baud <= 254) {
      baud_reg = static_cast<std::uint8_t>(*opt.baud);
    } else {
      const auto bps = static_cast<std::uint32_t>(*opt.baud);
      baud_reg = sim::bps_to_baud_reg(bps);
      if (!opt.master_baud) opt.master_baud = bps;
    }
    for (auto& s : cfg.servos) s.registers.emplace_back(sim::reg::kBaudRate, baud_reg);
    if (!opt.master_baud) opt.master_baud = sim::baud_reg_to_bps(baud_reg);
  }
  if (opt.master_baud) cfg.bus_baud = *opt.master_baud;
  if (opt.echo) cfg.echo = true;
  if (opt.wire_timing) cfg.wire_timing = true;
  if (opt.seed) cfg.seed = *opt.seed;
  if (opt.drop) cfg.faults.drop_probability = *opt.drop;
  if (opt.corrupt) cfg.faults.corrupt_probability = *opt.corrupt;
  if (opt.corrupt_replies) cfg.faults.corrupt_reply_probability = *opt.corrupt_replies;
  if (opt.delay_us) cfg.faults.reply_delay = std::chrono::microseconds(*opt.delay_us);
  cfg.faults.silent.insert(cfg.faults.silent.end(), opt.silent.begin(), opt.silent.end());
  cfg.faults.stuck.insert(cfg.faults.stuck.end(), opt.stuck.begin(), opt.stuck.end());
  cfg.faults.alarms.insert(cfg.faults.alarms.end(), opt.alarms.begin(), opt.alarms.end());
  cfg.faults.torque_off.insert(cfg.faults.torque_off.end(), opt.torque_off.begin(),
                               opt.torque_off.end());
  cfg.faults.brownout.insert(cfg.faults.brownout.end(), opt.brownout.begin(), opt.brownout.end());
  if (opt.vanish_at) cfg.faults.vanish_at = seconds_to_ns(*opt.vanish_at);

  std::shared_ptr<spdlog::logger> log;
  if (opt.log) {
    try {
      log = spdlog::basic_logger_mt("dxl-sim", *opt.log, true);
      log->set_pattern("%v");
      log->flush_on(spdlog::level::info);
    } catch (const spdlog::spdlog_ex& e) {
      std::fprintf(stderr, "dxl-sim: --log %s: %s\n", opt.log->c_str(), e.what());
      return 2;
    }
  }

  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
    std::fprintf(stderr, "dxl-sim: cannot open a pseudo-terminal: %s\n", std::strerror(errno));
    return 5;
  }
  const char* name = ptsname(master);
  if (name == nullptr) {
    std::fprintf(stderr, "dxl-sim: ptsname: %s\n", std::strerror(errno));
    return 5;
  }
  const std::string slave_path = name;
  // Holding the slave open keeps the master readable (no EIO) between clients, and lets us set
  // raw mode once: no echo, no CR/LF mangling, 8 bits clean.
  int slave = ::open(slave_path.c_str(), O_RDWR | O_NOCTTY);
  if (slave < 0 || !set_raw(slave)) {
    std::fprintf(stderr, "dxl-sim: %s: %s\n", slave_path.c_str(), std::strerror(errno));
    return 5;
  }
  (void)fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);

  if (opt.link) {
    struct stat st {};
    if (lstat(opt.link->c_str(), &st) == 0 && S_ISLNK(st.st_mode)) (void)unlink(opt.link->c_str());
    if (symlink(slave_path.c_str(), opt.link->c_str()) != 0) {
      std::fprintf(stderr, "dxl-sim: --link %s: %s\n", opt.link->c_str(), std::strerror(errno));
      return 5;
    }
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  const std::string rt = enter_realtime(opt.rt_priority);
  std::fprintf(stderr, "dxl-sim: %s\n", rt.c_str());
  if (log) log->info("realtime: {}", rt);

  // Fault times count from the moment the path is printed.
  const snake3::hal::LinuxClock clock;
  const Nanos start = clock.now();
  std::printf("%s\n", slave_path.c_str());
  std::fflush(stdout);

  // --physics: the MuJoCo body behind the chain (sim_bus/physics, docs/physics.md).
#if defined(SNAKE3_HAVE_PHYSICS)
  std::optional<snake3::config::Config> robot;
  if (opt.physics) {
    auto loaded = snake3::config::load_config(*opt.physics);
    if (!loaded) {
      std::fprintf(stderr, "dxl-sim: --physics: %s\n", loaded.error().describe().c_str());
      return 2;
    }
    robot = std::move(loaded).value();
    cfg.servo_options.external_motion = true;  // the body moves the horns
  }
#else
  if (opt.physics) {
    std::fprintf(stderr, "dxl-sim: --physics: built without MuJoCo (install libmujoco-dev)\n");
    return 2;
  }
#endif
  sim::Chain chain(cfg);
#if defined(SNAKE3_HAVE_PHYSICS)
  std::unique_ptr<sim::physics::PhysicsLoadModel> physics;
  if (robot) {
    auto m = sim::physics::make_physics_load_model(*robot, chain);
    if (!m) {
      std::fprintf(stderr, "dxl-sim: --physics: %s\n", m.error().c_str());
      return 2;
    }
    physics = std::move(m).value();
  }
#endif
  if (log) {
    chain.set_packet_observer([&log](const sim::PacketEvent& e) {
      const double t = static_cast<double>(e.t.count()) * 1e-9;
      log->info("{:.6f} {} {:<60} {}{}{}", t, e.from_master ? "in " : "out",
                sim::hex_bytes(e.bytes), sim::describe_packet(e.bytes, !e.from_master),
                e.note.empty() ? "" : "  ", e.note);
    });
  }

  Nanos byte_time = snake3::hal::wire_time(1, cfg.bus_baud);
  Nanos burst_gap = byte_time + byte_time / 2;
  Nanos last_in{0};
  bool vanished = false;
  std::uint8_t buf[4096];
  std::uint8_t out[4096];
  while (g_stop == 0) {
    Nanos now = clock.now() - start;
    // Sleep until the next thing due (a reply byte, a timed fault, the vanish time), at most
    // 50 ms so that motion-driven alarms are seen promptly.
    Nanos wait = std::chrono::milliseconds(50);
    if (auto e = chain.next_input_or_fault()) wait = std::min(wait, std::max(Nanos{0}, *e - now));
    // Reply bytes leave in whole bursts, when the burst's last byte is due: waking once per
    // byte (10 µs apart at 1 Mbps) would make a loaded host trickle a reply out over
    // milliseconds, far later than the wire would deliver it.
    if (auto b = chain.output_burst_end(burst_gap)) {
      wait = std::min(wait, std::max(Nanos{0}, *b - now));
    }
    if (auto v = chain.vanish_time(); v && !vanished) {
      wait = std::min(wait, std::max(Nanos{0}, *v - now));
    }
    timespec ts{static_cast<time_t>(wait.count() / 1'000'000'000),
                static_cast<long>(wait.count() % 1'000'000'000)};
    pollfd pfd{vanished ? -1 : master, POLLIN, 0};
    const int pr = ppoll(&pfd, 1, &ts, nullptr);
    if (pr < 0 && errno != EINTR) break;
    now = clock.now() - start;
    if (!vanished && chain.vanished(now)) {
      // The bus disappears: the pty closes under the master's feet.
      ::close(master);
      ::close(slave);
      vanished = true;
      if (log) log->info("{:.6f} vanish: pty closed", static_cast<double>(now.count()) * 1e-9);
      continue;
    }
    if (vanished) continue;
    if (pr > 0 && (pfd.revents & POLLIN) != 0) {
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n > 0 && opt.follow_line_rate) {
        // The slave's settings are the master program's: its rate is the one it talks at.
        const std::uint32_t rate = snake3::hal::tty::line_rate(slave);
        if (rate != 0 && rate != chain.bus_baud()) {
          if (log) {
            log->info("{:.6f} line rate {} -> {} bps", static_cast<double>(now.count()) * 1e-9,
                      chain.bus_baud(), rate);
          }
          chain.set_bus_baud(rate);
        }
      }
      if (n > 0) {
        // The chunk's bytes arrived back to back, the last one now.
        const auto count = static_cast<std::size_t>(n);
        for (std::size_t i = 0; i < count; ++i) {
          Nanos t = now;
          if (cfg.wire_timing) t = now - byte_time * static_cast<std::int64_t>(count - 1 - i);
          t = std::max(t, last_in);
          last_in = t;
          chain.push_input(buf[i], t);
        }
      }
    }
    chain.advance_to(now);
    for (;;) {
      // Everything of a burst whose last byte is due goes out now, in one write.
      const auto burst = chain.output_burst_end(burst_gap);
      const Nanos horizon = burst && *burst <= now ? *burst : now;
      const std::size_t m = chain.pop_output(horizon, out);
      if (m == 0) break;
      write_all(master, out, m);
    }
  }

  if (!vanished) {
    ::close(master);
    ::close(slave);
  }
  if (opt.link) {
    char target[4096];
    const ssize_t len = readlink(opt.link->c_str(), target, sizeof target - 1);
    if (len >= 0 && std::string_view(target, static_cast<std::size_t>(len)) == slave_path) {
      (void)unlink(opt.link->c_str());
    }
  }
  if (log) {
    const auto& s = chain.stats();
    log->info("summary: packets_in={} replies={} dropped={} corrupted_bytes={} collisions={}",
              s.packets_in, s.replies, s.dropped, s.corrupted_bytes, s.collisions);
    log->flush();
  }
  return 0;
}
