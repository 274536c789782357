// `snake3 run --sim --realtime --http 127.0.0.1:0` driven over HTTP as an operator would: the
// ephemeral port and the token read from the start-up log and the token file, reads without a
// token, 401 on control without it, a refused alpha (422 naming a joint) that changes nothing,
// an accepted one whose amplitude shows in the telemetry without a goal step beyond the planned
// speed, stop (exit 0, at rest), and with --wait-for-start: start, then relax (torque off).
// Bounds are counts and generous timeouts, never wall-clock durations.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

// A planner request (a gait change is checked before it is answered) takes seconds on the host
// and several times that emulated under qemu-arm (SNAKE3_UNDER_QEMU: the cross build's tests).
time_t read_timeout_s() {
  return std::getenv("SNAKE3_UNDER_QEMU") != nullptr ? 120 : 30;
}

using nlohmann::json;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// snake3 as a child process, stdout and stderr in files; killed if the test leaves it running.
struct Snake3 {
  pid_t pid = -1;
  fs::path dir, out, err;
  int exit_code = -1;

  // `prepare` runs in the fresh folder before snake3 starts (a file left there, say).
  Snake3(const std::string& name, std::vector<std::string> args,
         const std::function<void(const fs::path&)>& prepare = {}) {
    dir = fs::temp_directory_path() / ("snake3-console-" + name + "-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    if (prepare) prepare(dir);
    out = dir / "out.txt";
    err = dir / "err.txt";
    pid = fork();
    if (pid == 0) {
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(o, STDOUT_FILENO);
      dup2(e, STDERR_FILENO);
      if (chdir(dir.c_str()) != 0) _exit(126);
      std::vector<char*> argv;
      std::string exe = SNAKE3_BIN;
      argv.push_back(exe.data());
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Snake3() {
    if (pid > 0 && exit_code < 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    fs::remove_all(dir);
  }
  // The port of the console's URL in the log, waiting for it (generous timeout).
  std::optional<int> port() const {
    const std::regex url(R"(console: http://127\.0\.0\.1:([0-9]+)/)");
    for (int i = 0; i < 600; ++i) {
      std::smatch m;
      const std::string log = slurp(err);
      if (std::regex_search(log, m, url)) return std::stoi(m[1]);
      std::this_thread::sleep_for(50ms);
    }
    return std::nullopt;
  }
  bool wait_exit(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return true;
      }
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }
};

std::vector<std::string> run_args(std::vector<std::string> extra) {
  std::vector<std::string> a{
      "run",        "--config",   std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml",
      "--sim",      "--realtime", "--no-rt",
      "--duration", "60",         "--http",
      "127.0.0.1:0"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

json get_state(httplib::Client& c) {
  auto r = c.Get("/api/state");
  if (!r || r->status != 200) return json();
  return json::parse(r->body, nullptr, false);
}

// Polls the state until `pred` holds (at most `tries` polls 50 ms apart).
template <class Pred>
json wait_state(httplib::Client& c, Pred pred, int tries = 600) {
  json s;
  for (int i = 0; i < tries; ++i) {
    s = get_state(c);
    if (!s.is_discarded() && !s.is_null() && pred(s)) return s;
    std::this_thread::sleep_for(50ms);
  }
  return s;
}

struct Row {
  double t;
  std::vector<double> goal;
};
std::vector<Row> read_goals(const fs::path& csv, int joints) {
  std::vector<Row> rows;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f;
    Row r;
    std::getline(ss, f, ',');
    r.t = std::stod(f);
    for (int j = 0; j < joints && std::getline(ss, f, ','); ++j) r.goal.push_back(std::stod(f));
    if (static_cast<int>(r.goal.size()) == joints) rows.push_back(r);
  }
  return rows;
}

TEST(ConsoleRun, EveryEndpointOfARunningSim) {
  // A stale token file of ours from an earlier run, readable by all: replaced, mode 0600.
  Snake3 p("api", run_args({"--telemetry", "t.csv"}), [](const fs::path& d) {
    std::ofstream(d / "snake3-console.token") << "stale-token-of-an-earlier-run\n";
    ::chmod((d / "snake3-console.token").c_str(), 0644);
  });
  const auto port = p.port();
  ASSERT_TRUE(port.has_value()) << slurp(p.err);
  const std::string token = slurp(p.dir / "snake3-console.token");
  ASSERT_EQ(token.size(), 33U) << "32 hex digits and a newline";
  const std::string tok = token.substr(0, 32);
  // The log says where the token is, never the token (a log may be readable by others).
  EXPECT_EQ(slurp(p.err).find(tok), std::string::npos) << "the token is in the log";
  EXPECT_NE(slurp(p.err).find("snake3-console.token"), std::string::npos) << slurp(p.err);
  struct stat st {};
  ASSERT_EQ(::stat((p.dir / "snake3-console.token").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600U);

  httplib::Client c("127.0.0.1", *port);
  c.set_read_timeout(read_timeout_s(), 0);
  const httplib::Headers auth{{"Authorization", "Bearer " + tok}};

  // Reads need no token; the page is served.
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  json s = wait_state(c, [](const json& j) { return j["state"] == "gait" && j["t"] > 2.5; });
  ASSERT_EQ(s["state"], "gait") << s.dump();
  EXPECT_EQ(s["joints"].size(), 8U);
  EXPECT_NEAR(s["alpha"].get<double>(), 0.6, 1e-9);
  EXPECT_EQ(s["direction"], "head_first");

  // Control without the token, or with a wrong one: 401, nothing changes.
  for (const char* path : {"/api/stop", "/api/relax", "/api/gait"}) {
    auto r = c.Post(path, R"({"alpha": 0.4})", "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 401) << path;
    auto w =
        c.Post(path, {{"Authorization", "Bearer 0000"}}, R"({"alpha": 0.4})", "application/json");
    ASSERT_TRUE(w);
    EXPECT_EQ(w->status, 401) << path;
  }
  // Not started with --wait-for-start: 409.
  auto start = c.Post("/api/start", auth, "", "application/json");
  ASSERT_TRUE(start);
  EXPECT_EQ(start->status, 409);

  // A refused alpha: 422 naming a joint, the gait unchanged.
  auto refused = c.Post("/api/gait", auth, R"({"alpha": 1.3})", "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 422) << refused->body;
  const json rj = json::parse(refused->body);
  EXPECT_NE(rj["error"].get<std::string>().find("joint "), std::string::npos) << refused->body;
  EXPECT_GE(rj["joint"].get<int>(), 1);
  s = get_state(c);
  EXPECT_EQ(s["state"], "gait");
  EXPECT_NEAR(s["alpha"].get<double>(), 0.6, 1e-9);
  EXPECT_EQ(s["blending"], false);

  // An accepted alpha: 200, then the blend over gait.ramp (2 s) to the new amplitude.
  auto ok = c.Post("/api/gait", auth, R"({"alpha": 0.4})", "application/json");
  ASSERT_TRUE(ok);
  ASSERT_EQ(ok->status, 200) << ok->body;
  const json oj = json::parse(ok->body);
  const double t0 = oj["t0"].get<double>();
  const double ramp = oj["ramp_s"].get<double>();
  EXPECT_DOUBLE_EQ(ramp, 2.0);
  // 3.5 s past the end of the blend: the amplitude at alpha 0.4 across the joints.
  s = wait_state(c, [&](const json& j) { return j["t"].get<double>() > t0 + ramp + 3.5; });
  EXPECT_NEAR(s["alpha"].get<double>(), 0.4, 1e-9) << s.dump();
  EXPECT_EQ(s["blending"], false);

  // Stop: 200, the ramp to rest, the hold policy, exit 0.
  auto stop = c.Post("/api/stop", auth, "", "application/json");
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->status, 200) << stop->body;
  ASSERT_TRUE(p.wait_exit(60s)) << slurp(p.err);
  EXPECT_EQ(p.exit_code, 0) << slurp(p.err);
  const std::string summary = slurp(p.out);
  EXPECT_NE(summary.find("stopped by the console (POST /api/stop from 127.0.0.1), at rest"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("torque on servo 1,2,3,4,5,6,7,8"), std::string::npos) << summary;

  // The telemetry: the amplitude before and after the change, and no goal step beyond what
  // the planned speed allows (the steepest step of the steady gait before the change, with
  // room for the blend's own alpha-dot term).
  const auto rows = read_goals(p.dir / "t.csv", 8);
  ASSERT_GT(rows.size(), 500U);
  double before = 0, after = 0, steepest_before = 0, steepest_after = 0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const double t = rows[k].t;
    const double dt = t - rows[k - 1].t;
    ASSERT_GT(dt, 0.0);
    for (int j = 0; j < 8; ++j) {
      const double g = std::abs(rows[k].goal[static_cast<std::size_t>(j)]);
      const double rate = std::abs(rows[k].goal[static_cast<std::size_t>(j)] -
                                   rows[k - 1].goal[static_cast<std::size_t>(j)]) /
                          dt;
      if (t > 2.0 && t < t0) {
        before = std::max(before, g);
        steepest_before = std::max(steepest_before, rate);
      }
      if (t > t0 + ramp && t < t0 + ramp + 3.0) after = std::max(after, g);
      if (t >= t0 && t < t0 + ramp + 3.0) steepest_after = std::max(steepest_after, rate);
    }
  }
  ASSERT_GT(before, 0.3);
  EXPECT_NEAR(after / before, 0.4 / 0.6, 0.08) << "before " << before << " after " << after;
  EXPECT_LE(steepest_after, 1.5 * steepest_before)
      << "a goal step beyond the planned speed: " << steepest_after << " rad/s vs "
      << steepest_before;
}

TEST(ConsoleRun, WaitForStartThenRelax) {
  Snake3 p("relax", run_args({"--wait-for-start"}));
  const auto port = p.port();
  ASSERT_TRUE(port.has_value()) << slurp(p.err);
  const std::string tok = slurp(p.dir / "snake3-console.token").substr(0, 32);
  httplib::Client c("127.0.0.1", *port);
  c.set_read_timeout(read_timeout_s(), 0);
  const httplib::Headers auth{{"Authorization", "Bearer " + tok}};

  // Holding the present pose until told: the loop runs (ticks count) but the gait waits.
  json s = wait_state(c, [](const json& j) { return j["tick"].get<int>() > 50; });
  EXPECT_EQ(s["state"], "startup") << s.dump();
  EXPECT_EQ(s["waiting_for_start"], true);
  auto start = c.Post("/api/start", auth, "", "application/json");
  ASSERT_TRUE(start);
  EXPECT_EQ(start->status, 200) << start->body;
  s = wait_state(c, [](const json& j) { return j["state"] == "gait" && j["t"] > 0.5; });
  ASSERT_EQ(s["state"], "gait") << s.dump();
  // A second start: 409.
  auto again = c.Post("/api/start", auth, "", "application/json");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 409);

  auto relax = c.Post("/api/relax", auth, "", "application/json");
  ASSERT_TRUE(relax);
  EXPECT_EQ(relax->status, 200) << relax->body;
  ASSERT_TRUE(p.wait_exit(60s)) << slurp(p.err);
  EXPECT_EQ(p.exit_code, 0) << slurp(p.err);
  const std::string summary = slurp(p.out);
  EXPECT_NE(summary.find("relaxed by the console"), std::string::npos) << summary;
  EXPECT_NE(summary.find("torque on none, off servo 1,2,3,4,5,6,7,8"), std::string::npos)
      << summary;
}

// A stop while waiting for the start: the summary says so (not "during the approach") and who.
TEST(ConsoleRun, AStopWhileWaitingForTheStartIsSaidAsSuch) {
  Snake3 p("waitstop", run_args({"--wait-for-start"}));
  const auto port = p.port();
  ASSERT_TRUE(port.has_value()) << slurp(p.err);
  const std::string tok = slurp(p.dir / "snake3-console.token").substr(0, 32);
  httplib::Client c("127.0.0.1", *port);
  c.set_read_timeout(read_timeout_s(), 0);
  json s = wait_state(c, [](const json& j) { return j["tick"].get<int>() > 10; });
  EXPECT_EQ(s["waiting_for_start"], true) << s.dump();
  auto stop = c.Post("/api/stop", {{"Authorization", "Bearer " + tok}}, "", "application/json");
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->status, 200) << stop->body;
  ASSERT_TRUE(p.wait_exit(60s)) << slurp(p.err);
  EXPECT_EQ(p.exit_code, 0);
  const std::string summary = slurp(p.out);
  EXPECT_NE(summary.find("stopped by the console (POST /api/stop from 127.0.0.1) while waiting "
                         "for the start"),
            std::string::npos)
      << summary;
  EXPECT_NE(slurp(p.err).find("console: POST /api/stop from 127.0.0.1 -> 200"), std::string::npos)
      << "each control request in the log";
}

// A token file already there that is not a stale one of ours is refused (exit 2): another
// user's (who could hold it open and read the new token), or a symbolic link.
TEST(ConsoleRun, ATokenFileNotOursIsRefused) {
  {
    Snake3 p("tokenlink", run_args({}), [](const fs::path& d) {
      fs::create_symlink(d / "elsewhere", d / "snake3-console.token");
    });
    ASSERT_TRUE(p.wait_exit(60s));
    EXPECT_EQ(p.exit_code, 2) << slurp(p.err);
    EXPECT_NE(slurp(p.err).find("refusing the token file"), std::string::npos) << slurp(p.err);
    EXPECT_FALSE(fs::exists(p.dir / "elsewhere")) << "written through the link";
  }
  if (::geteuid() != 0) GTEST_SKIP() << "making a file of another user needs root";
  Snake3 p("tokenother", run_args({}), [](const fs::path& d) {
    const fs::path f = d / "snake3-console.token";
    std::ofstream(f) << "\n";
    ASSERT_EQ(::chown(f.c_str(), 65534, 65534), 0);
    ::chmod(f.c_str(), 0666);
  });
  ASSERT_TRUE(p.wait_exit(60s));
  EXPECT_EQ(p.exit_code, 2) << slurp(p.err);
  EXPECT_NE(slurp(p.err).find("belongs to user 65534"), std::string::npos) << slurp(p.err);
  EXPECT_EQ(slurp(p.dir / "snake3-console.token"), "\n") << "the other user's file was written";
}

}  // namespace
