#include "console/console_run.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "cli/exit_codes.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/config/terrain_plan.hpp"
#if SNAKE3_WITH_HTTP
#include "console/console_api.hpp"
#include "console/console_server.hpp"
#endif

namespace snake3::app {

#if SNAKE3_WITH_HTTP
namespace {

// The stop ramp and the cut a run's check uses (runtime_plan.cpp): only a continuous gait can
// change, and its run end is its duration, so the span is the stop ramp alone.
constexpr double kMaxStopRampS = 1.0;
// Telemetry streams are given this long after the run to deliver its final state.
constexpr std::chrono::milliseconds kLinger{3000};

// The token file: next to the telemetry file (the current folder without one), made new with
// O_CREAT|O_EXCL and mode 0600, never through a symbolic link. A file already there is replaced
// only if it is a regular file of ours with no other name (a stale one from an earlier run);
// anything else (another user's file, which its owner could hold open and read the new token
// through; a link; a folder) is refused. `refused` tells a refusal (exit 2) from an I/O error.
bool write_token_file(const std::string& path, const std::string& token, std::string& err,
                      bool& refused) {
  refused = false;
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0 && errno == EEXIST) {
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) {
      err = std::strerror(errno);
      return false;
    }
    if (!S_ISREG(st.st_mode) || st.st_uid != ::geteuid() || st.st_nlink != 1) {
      refused = true;
      err = !S_ISREG(st.st_mode) ? "it exists and is not a regular file"
            : st.st_uid != ::geteuid()
                ? "it exists and belongs to user " + std::to_string(st.st_uid) +
                      " (its owner could read the new token); remove it or choose another folder"
                : "it exists with another name (a hard link)";
      return false;
    }
    if (::unlink(path.c_str()) != 0) {
      err = std::string("cannot remove the stale one: ") + std::strerror(errno);
      return false;
    }
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  }
  if (fd < 0) {
    err = std::strerror(errno);
    return false;
  }
  const std::string line = token + "\n";
  const bool ok = ::fchmod(fd, 0600) == 0 &&
                  ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
  if (!ok) err = std::strerror(errno);
  ::close(fd);
  return ok;
}

class HttpSession : public ConsoleSession {
 public:
  explicit HttpSession(ConsoleSetup setup) : server_(std::move(setup), link_) {}
  ConsoleLink* link() override { return &link_; }
  void after_run() override {
    server_.linger(kLinger);
    server_.stop();
  }
  ConsoleServer& server() { return server_; }

 private:
  ConsoleLink link_;
  ConsoleServer server_;
};

}  // namespace
#endif

std::unique_ptr<ConsoleSession> open_console(config::Config& cfg, const ConsoleFlags& flags,
                                             const RunOptions& run, int& exit_code) {
  exit_code = kExitOk;
#if !SNAKE3_WITH_HTTP
  if (!flags.http.empty()) {
    std::fprintf(stderr,
                 "snake3 run: --http: this snake3 was built without the operator console "
                 "(SNAKE3_WITH_HTTP=OFF: needs libcpp-httplib-dev and nlohmann-json3-dev)\n");
    exit_code = kExitUsage;
    return nullptr;
  }
  if (flags.wait_for_start) {
    std::fprintf(stderr, "snake3 run: --wait-for-start needs --http (not in this build)\n");
    exit_code = kExitUsage;
    return nullptr;
  }
  if (cfg.http.listen) {
    spdlog::warn("http.listen is set but this snake3 has no operator console: running without");
  }
  (void)run;
  return nullptr;
#else
  if (!flags.http.empty()) {
    auto l = config::parse_http_listen(flags.http);
    if (!l) {
      std::fprintf(stderr, "snake3 run: --http %s: %s\n", flags.http.c_str(), l.error().c_str());
      exit_code = kExitUsage;
      return nullptr;
    }
    cfg.http.listen = *l;
  }
  if (!cfg.http.listen) {
    if (flags.wait_for_start) {
      std::fprintf(stderr, "snake3 run: --wait-for-start needs --http [ADDR:]PORT\n");
      exit_code = kExitUsage;
      return nullptr;
    }
    return nullptr;
  }
  auto inputs = config::to_gait(cfg);
  if (!inputs) {
    std::fprintf(stderr, "snake3 run: %s\n", inputs.error().describe().c_str());
    exit_code = kExitUsage;
    return nullptr;
  }
  ConsoleSetup setup;
  setup.robot = inputs->robot;
  setup.contact = inputs->contact;
  setup.limits = inputs->limits;
  setup.ramp_s = inputs->gait.ramp_s;
  setup.span.stop_ramp_s = std::min(kMaxStopRampS, inputs->gait.ramp_s);
  setup.lead_s = std::max(0.1, 5.0 / cfg.loop.rate_hz);
  setup.wait_for_start = flags.wait_for_start;
  setup.stream_hz = cfg.http.stream_hz;
  setup.robot_name = cfg.robot.name;
  setup.extra_columns = run.telemetry_extra.columns;
  setup.ranges = gait_ranges(inputs->robot, inputs->gait, inputs->limits);
  for (const auto& f : cfg.terrain) {
    setup.terrain.push_back({f.kind == config::TerrainFeatureConfig::Kind::kGap, f.at_m, f.size_m});
  }
  if (cfg.crossing.stride_m) setup.crossing = config::crossing_run_options(cfg, 0.0);
  {
    const std::string header =
        TelemetryWriter::header(static_cast<int>(cfg.servos.size()), setup.extra_columns);
    std::size_t start = 0;
    while (start <= header.size()) {
      const auto comma = header.find(',', start);
      setup.telemetry_columns.push_back(header.substr(start, comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  std::string token_file;
  if (cfg.http.token.empty()) {
    setup.token = random_token();
    if (setup.token.empty()) {
      std::fprintf(stderr, "snake3 run: --http: cannot read /dev/urandom for the token\n");
      exit_code = kExitStartup;
      return nullptr;
    }
    std::filesystem::path dir = ".";
    if (!run.telemetry_path.empty() && run.telemetry_path != "-") {
      dir = std::filesystem::path(run.telemetry_path).parent_path();
      if (dir.empty()) dir = ".";
    }
    token_file = (dir / kTokenFileName).string();
    std::string err;
    bool refused = false;
    if (!write_token_file(token_file, setup.token, err, refused)) {
      std::fprintf(stderr, "snake3 run: --http: %s the token file %s: %s\n",
                   refused ? "refusing" : "cannot write", token_file.c_str(), err.c_str());
      exit_code = refused ? kExitUsage : kExitStartup;
      return nullptr;
    }
  } else {
    setup.token = cfg.http.token;
  }
  auto session = std::make_unique<HttpSession>(std::move(setup));
  const auto& listen = *cfg.http.listen;
  auto port = session->server().start(listen.address, listen.port);
  if (!port) {
    std::fprintf(stderr, "snake3 run: --http: %s\n", port.error().c_str());
    exit_code = kExitStartup;
    return nullptr;
  }
  spdlog::info("console: http://{}:{}/ (telemetry at {:g} Hz)", listen.address, *port,
               cfg.http.stream_hz);
  if (token_file.empty()) {
    spdlog::info("console: control requests need the token of http.token");
  } else {
    // Never the token itself: the log may be readable by others.
    spdlog::info("console: the token is in {} (mode 0600; open the page as /#token=<it>)",
                 token_file);
  }
  return session;
#endif
}

}  // namespace snake3::app
