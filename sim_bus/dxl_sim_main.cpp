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
// --master-baud 57600 to talk to it again.
//
// Time is CLOCK_MONOTONIC from start-up: motion, alarms and faults (--silent 3@2.5) follow it.
#include <fcntl.h>
#include <poll.h>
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
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#if defined(SNAKE3_HAVE_PHYSICS)
#include "snake3/config/config.hpp"
#include "snake3/physics/from_config.hpp"
#endif
#include "snake3/sim/chain.hpp"
#include "snake3/sim/chain_config.hpp"

namespace {

using snake3::hal::Nanos;
namespace sim = snake3::sim;

volatile sig_atomic_t g_stop = 0;
extern "C" void on_signal(int /*sig*/) {
  g_stop = 1;
}

constexpr const char* kUsage =
    "usage: dxl-sim [options]\n"
    "  --ids LIST          servo IDs, e.g. 1-8 or 1,3,5-7 (default 1-8, or the config's)\n"
    "  --baud N            the servos' initial baud: N <= 254 is the Baud Rate register value\n"
    "                      (1 = 1 Mbps), N > 254 is bits per second (57600 -> register 34)\n"
    "  --master-baud BPS   the rate the master uses (default: the servos' rate); servos more\n"
    "                      than 3 % off it hear nothing\n"
    "  --config FILE       chain description (YAML); flags given as well override it\n"
    "  --physics ROBOT     the horns move a MuJoCo body built from this snake3 config (issue 7)\n"
    "  --link PATH         make a symlink PATH -> the slave pty (removed at exit)\n"
    "  --echo              send every received byte back first (TX/RX-tied wiring)\n"
    "  --wire-timing       hold each reply for its return delay and wire time\n"
    "  --log FILE          every packet in and out, decoded, one line each\n"
    "  --seed N            seed of the fault draws (default 1)\n"
    "  --drop P            drop a reply with probability P\n"
    "  --corrupt P         flip a bit of a reply byte with probability P\n"
    "  --delay-us N        delay every reply by N µs\n"
    "  --silent ID@T       servo ID goes silent T s after start (repeatable)\n"
    "  --stuck ID@T        servo ID stops moving at T s (repeatable)\n"
    "  --alarm ID:KIND@T   KIND = overload|overheat|voltage raised at T s (repeatable)\n"
    "  --vanish-at T       close the pty at T s: the bus disappears\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "dxl-sim: %s\n%s", msg.c_str(), kUsage);
  return 2;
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

// "3@2.5" -> {3, 2.5 s}
std::optional<sim::TimedFault> timed_fault(std::string_view s) {
  const auto at = s.find('@');
  if (at == std::string_view::npos) return std::nullopt;
  auto id = to_int(s.substr(0, at));
  auto t = to_double(s.substr(at + 1));
  if (!id || *id < 0 || *id > 253 || !t || *t < 0) return std::nullopt;
  return sim::TimedFault{static_cast<std::uint8_t>(*id), seconds_to_ns(*t)};
}

Nanos mono_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return Nanos{static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
}

struct Options {
  std::optional<std::string> config, link, log, physics;
  std::optional<std::vector<int>> ids;
  std::optional<std::uint8_t> baud_reg;
  std::optional<std::uint32_t> master_baud;
  bool echo = false, wire_timing = false;
  std::optional<std::uint64_t> seed;
  std::optional<double> drop, corrupt;
  std::optional<long long> delay_us;
  std::vector<sim::TimedFault> silent, stuck;
  std::vector<sim::AlarmFault> alarms;
  std::optional<double> vanish_at;
};

// Returns an error message, or "" when parsed. "help" asks for the usage text.
std::string parse_args(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    std::string_view a = argv[i];
    std::string_view v;
    const bool has_eq = a.find('=') != std::string_view::npos;
    if (has_eq) {
      v = a.substr(a.find('=') + 1);
      a = a.substr(0, a.find('='));
    }
    const auto value = [&]() -> std::optional<std::string_view> {
      if (has_eq) return v;
      if (i + 1 >= argc) return std::nullopt;
      return std::string_view(argv[++i]);
    };
    if (a == "--help" || a == "-h") return "help";
    if (a == "--echo") {
      o.echo = true;
      continue;
    }
    if (a == "--wire-timing") {
      o.wire_timing = true;
      continue;
    }
    auto val = value();
    if (!val) return std::string(a) + " needs a value";
    const std::string_view x = *val;
    const std::string bad = std::string("bad value for ") + std::string(a) + ": " + std::string(x);
    if (a == "--config") {
      o.config = std::string(x);
    } else if (a == "--physics") {
      o.physics = std::string(x);
    } else if (a == "--link") {
      o.link = std::string(x);
    } else if (a == "--log") {
      o.log = std::string(x);
    } else if (a == "--ids") {
      o.ids = sim::parse_ids(x);
      if (!o.ids) return bad;
    } else if (a == "--baud") {
      auto n = to_int(x);
      if (!n || *n < 0) return bad;
      if (*n <= 254) {
        o.baud_reg = static_cast<std::uint8_t>(*n);
      } else {
        const auto bps = static_cast<std::uint32_t>(*n);
        const std::uint8_t r = sim::bps_to_baud_reg(bps);
        if (!sim::baud_compatible(sim::baud_reg_to_bps(r), bps)) {
          return bad + " (no AX-12 rate within 3 %)";
        }
        o.baud_reg = r;
        if (!o.master_baud) o.master_baud = bps;
      }
    } else if (a == "--master-baud") {
      auto n = to_int(x);
      if (!n || *n <= 0 || *n > 4'000'000) return bad;
      o.master_baud = static_cast<std::uint32_t>(*n);
    } else if (a == "--seed") {
      auto n = to_int(x);
      if (!n || *n < 0) return bad;
      o.seed = static_cast<std::uint64_t>(*n);
    } else if (a == "--drop" || a == "--corrupt") {
      auto p = to_double(x);
      if (!p || *p < 0 || *p > 1) return bad + " (a probability 0..1)";
      (a == "--drop" ? o.drop : o.corrupt) = *p;
    } else if (a == "--delay-us") {
      auto n = to_int(x);
      if (!n || *n < 0) return bad;
      o.delay_us = *n;
    } else if (a == "--silent" || a == "--stuck") {
      auto f = timed_fault(x);
      if (!f) return bad + " (expected ID@SECONDS)";
      (a == "--silent" ? o.silent : o.stuck).push_back(*f);
    } else if (a == "--alarm") {
      const auto colon = x.find(':');
      if (colon == std::string_view::npos) return bad + " (expected ID:KIND@SECONDS)";
      const auto rest = x.substr(colon + 1);
      const auto at = rest.find('@');
      if (at == std::string_view::npos) return bad + " (expected ID:KIND@SECONDS)";
      auto kind = sim::parse_alarm_kind(rest.substr(0, at));
      auto f = timed_fault(std::string(x.substr(0, colon)) + std::string(rest.substr(at)));
      if (!kind || !f) return bad + " (expected ID:overload|overheat|voltage@SECONDS)";
      o.alarms.push_back({f->id, *kind, f->at});
    } else if (a == "--vanish-at") {
      auto t = to_double(x);
      if (!t || *t < 0) return bad;
      o.vanish_at = *t;
    } else {
      return "unknown option " + std::string(a);
    }
  }
  return "";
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
  if (const std::string e = parse_args(argc, argv, opt); !e.empty()) {
    if (e == "help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    return usage_error(e);
  }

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
  if (opt.baud_reg) {
    for (auto& s : cfg.servos) s.registers.emplace_back(sim::reg::kBaudRate, *opt.baud_reg);
    if (!opt.master_baud) opt.master_baud = sim::baud_reg_to_bps(*opt.baud_reg);
  }
  if (opt.master_baud) cfg.bus_baud = *opt.master_baud;
  if (opt.echo) cfg.echo = true;
  if (opt.wire_timing) cfg.wire_timing = true;
  if (opt.seed) cfg.seed = *opt.seed;
  if (opt.drop) cfg.faults.drop_probability = *opt.drop;
  if (opt.corrupt) cfg.faults.corrupt_probability = *opt.corrupt;
  if (opt.delay_us) cfg.faults.reply_delay = std::chrono::microseconds(*opt.delay_us);
  cfg.faults.silent.insert(cfg.faults.silent.end(), opt.silent.begin(), opt.silent.end());
  cfg.faults.stuck.insert(cfg.faults.stuck.end(), opt.stuck.begin(), opt.stuck.end());
  cfg.faults.alarms.insert(cfg.faults.alarms.end(), opt.alarms.begin(), opt.alarms.end());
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

  // Fault times count from the moment the path is printed.
  const Nanos start = mono_now();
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

  const Nanos byte_time = snake3::hal::wire_time(1, cfg.bus_baud);
  const Nanos burst_gap = byte_time + byte_time / 2;
  Nanos last_in{0};
  bool vanished = false;
  std::uint8_t buf[4096];
  std::uint8_t out[4096];
  while (g_stop == 0) {
    Nanos now = mono_now() - start;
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
    now = mono_now() - start;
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
