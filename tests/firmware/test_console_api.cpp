// The console's request rules and API without a loop: bodies (size, JSON, fields, types, NaN),
// the token, the JSON of the state and of a telemetry sample, the planning of a gait change;
// and the server in-process: every bad request gets its 4xx with a JSON error and never reaches
// the loop's queue.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "console/console_api.hpp"
#include "console/console_server.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"

namespace snake3::app {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

TEST(ConsoleApi, GaitBodyRules) {
  struct Case {
    std::string body;
    int status;
    const char* says;
  };
  const Case bad[] = {
      {"", 400, "not JSON"},
      {"alpha=0.4", 400, "not JSON"},
      {"{\"alpha\": NaN}", 400, "not JSON"},  // JSON has no NaN
      {"[0.4]", 400, "expected a JSON object"},
      {"{}", 400, "nothing to change"},
      {"{\"alfa\": 0.4}", 400, "unknown field 'alfa'"},
      {"{\"alpha\": \"0.4\"}", 400, "alpha: expected a number, got string"},
      {"{\"alpha\": true}", 400, "alpha: expected a number, got boolean"},
      {"{\"kn\": null}", 400, "kn: expected a number, got null"},
      {"{\"alpha\": 1e999}", 400, "not JSON"},  // out of a double's range
      {"{\"wave_speed\": -0.05}", 400, "the sign is direction's"},
      {"{\"alpha\": 0}", 400, "must be > 0"},
      {"{\"direction\": \"backwards\"}", 400, "head_first"},
      {"{\"direction\": 1}", 400, "head_first"},
      {"{\"alpha\": 0.4" + std::string(kMaxBodyBytes, ' ') + "}", 413, "more than 4096"},
  };
  for (const Case& c : bad) {
    const auto r = parse_gait_request(c.body);
    ASSERT_FALSE(r.has_value()) << c.body;
    EXPECT_EQ(r.error().status, c.status) << c.body;
    EXPECT_NE(r.error().message.find(c.says), std::string::npos)
        << c.body << ": " << r.error().message;
    const json j = json::parse(r.error().json());
    EXPECT_EQ(j["error"], r.error().message);
  }
  const auto ok = parse_gait_request(
      R"({"alpha": 0.4, "kn": 2.5, "wave_speed": 0.03, "direction": "tail_first"})");
  ASSERT_TRUE(ok.has_value()) << ok.error().message;
  EXPECT_DOUBLE_EQ(*ok->alpha_rad, 0.4);
  EXPECT_DOUBLE_EQ(*ok->kn, 2.5);
  EXPECT_DOUBLE_EQ(*ok->wave_speed_mps, 0.03);
  EXPECT_EQ(*ok->direction, -1);
  const auto one = parse_gait_request(R"({"alpha": 0.4})");
  ASSERT_TRUE(one.has_value());
  EXPECT_FALSE(one->kn.has_value());
}

TEST(ConsoleApi, ControlBodiesTakeNoFields) {
  EXPECT_FALSE(check_empty_request("").has_value());
  EXPECT_FALSE(check_empty_request(" {} ").has_value());
  EXPECT_FALSE(check_empty_request("{}").has_value());
  ASSERT_TRUE(check_empty_request("{\"now\": true}").has_value());
  EXPECT_EQ(check_empty_request("{\"now\": true}")->status, 400);
  EXPECT_EQ(check_empty_request("stop")->status, 400);
}

TEST(ConsoleApi, TokenMustMatchExactly) {
  EXPECT_TRUE(token_ok("Bearer abc123", "abc123"));
  EXPECT_FALSE(token_ok("Bearer abc124", "abc123"));
  EXPECT_FALSE(token_ok("Bearer abc1234", "abc123"));
  EXPECT_FALSE(token_ok("bearer abc123", "abc123"));
  EXPECT_FALSE(token_ok("abc123", "abc123"));
  EXPECT_FALSE(token_ok("", "abc123"));
  EXPECT_FALSE(token_ok("Bearer ", ""));  // no token configured: nothing matches
  const std::string t = random_token();
  EXPECT_EQ(t.size(), 32U);  // 128 bits in hex
  EXPECT_NE(t, random_token());
}

// The FUM robot's configuration, as the run loads it.
struct Fum {
  config::Config cfg;
  config::GaitInputs in;
  ConsoleSetup setup;
  Fum() {
    auto c = config::load_config(std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml");
    EXPECT_TRUE(c.has_value());
    cfg = *c;
    auto g = config::to_gait(cfg);
    EXPECT_TRUE(g.has_value());
    in = *g;
    setup.robot = in.robot;
    setup.contact = in.contact;
    setup.limits = in.limits;
    setup.ramp_s = in.gait.ramp_s;
    setup.span.stop_ramp_s = 1.0;
    setup.token = "0123456789abcdef0123";
    setup.telemetry_columns = {"t"};
    for (const char* k : {"goal", "pos", "speed", "load", "err"}) {
      for (int j = 1; j <= 8; ++j) setup.telemetry_columns.push_back(k + std::to_string(j));
    }
    setup.telemetry_columns.push_back("tick_us");
    setup.telemetry_columns.push_back("late_us");
    // As console_run.cpp makes it (config::crossing_run_options) from crossing: of the file,
    // written out here: terrain_plan.hpp brings Eigen, whose parameters named _res collide with
    // the <resolv.h> macro that <httplib.h> (included above) defines.
    gait::CrossingRunOptions o;
    o.stride_m = cfg.crossing.stride_m.value_or(0.0);
    o.tolerance = cfg.crossing.tolerance;
    o.margin_m = cfg.crossing.margin_m;
    o.ramp_s = cfg.crossing.ramp_s;
    o.lift_deg = cfg.crossing.lift_deg;
    o.lift_links = cfg.crossing.lift_links;
    o.gap_lift_deg = cfg.crossing.gap_lift_deg;
    setup.crossing = o;
  }
  [[nodiscard]] ConsoleSnapshot running(double t_s) const {
    ConsoleSnapshot s;
    s.tick = 500;
    s.state = RunState::kGait;
    s.t_s = t_s;
    s.gait = gait::LiveGait(in.robot, in.gait);
    s.params = s.gait.params_at(t_s);
    s.joints = 8;
    for (int j = 0; j < 8; ++j) {
      auto& js = s.joint[static_cast<std::size_t>(j)];
      js.id = j + 1;
      js.goal_rad = 0.1 * j;
      js.pos_rad = 0.1 * j + 0.01;
      js.have_feedback = j != 3;  // joint 4 not read this tick
      js.read_once = true;
    }
    return s;
  }
};

TEST(ConsoleApi, PlanRefusesWhatSnake3PlanRefusesAndNamesTheJoint) {
  const Fum f;
  GaitRequest r;
  r.alpha_rad = 1.3;
  const auto cmd = plan_gait_change(f.setup, r, [&] { return f.running(5.0); });
  ASSERT_FALSE(cmd.has_value());
  EXPECT_EQ(cmd.error().status, 422);
  EXPECT_NE(cmd.error().message.find("joint "), std::string::npos) << cmd.error().message;
  EXPECT_NE(cmd.error().message.find("gait.alpha"), std::string::npos) << cmd.error().message;
  ASSERT_TRUE(cmd.error().violation.has_value());
  const json j = json::parse(cmd.error().json());
  EXPECT_GE(j["joint"].get<int>(), 1);
  EXPECT_GT(j["value"].get<double>(), j["limit"].get<double>());
}

TEST(ConsoleApi, PlanAcceptsASmallerAlphaStartingAheadOfTheLoop) {
  const Fum f;
  GaitRequest r;
  r.alpha_rad = 0.4;
  const auto cmd = plan_gait_change(f.setup, r, [&] { return f.running(5.0); });
  ASSERT_TRUE(cmd.has_value()) << cmd.error().message;
  EXPECT_EQ(cmd->kind, ConsoleCommand::Kind::kGait);
  EXPECT_DOUBLE_EQ(cmd->to.alpha_rad, 0.4);
  EXPECT_DOUBLE_EQ(cmd->to.kn, 2.0);
  EXPECT_DOUBLE_EQ(cmd->to.wave_speed_mps, 0.05);
  EXPECT_DOUBLE_EQ(cmd->t0_s, 5.0 + f.setup.lead_s);
  EXPECT_DOUBLE_EQ(cmd->ramp_s, 2.0);
  EXPECT_EQ(cmd->base_changes, 0);
  GaitRequest back;
  back.direction = -1;
  const auto rev = plan_gait_change(f.setup, back, [&] { return f.running(5.0); });
  ASSERT_TRUE(rev.has_value()) << rev.error().message;
  EXPECT_DOUBLE_EQ(rev->to.wave_speed_mps, -0.05);
}

TEST(ConsoleApi, PlanRefusesABlendFasterThanTheJointsCanTurn) {
  Fum f;
  f.setup.ramp_s = 0.05;  // K_n 2 -> 3.5 in 50 ms: the steady gaits pass, the blend does not
  GaitRequest r;
  r.kn = 3.5;
  r.alpha_rad = 0.3;
  const auto cmd = plan_gait_change(f.setup, r, [&] { return f.running(5.0); });
  ASSERT_FALSE(cmd.has_value());
  EXPECT_EQ(cmd.error().status, 422);
  EXPECT_NE(cmd.error().message.find("blend"), std::string::npos) << cmd.error().message;
  EXPECT_NE(cmd.error().message.find("°/s"), std::string::npos) << cmd.error().message;
}

TEST(ConsoleApi, PlanAnswers409WhenTheGaitCannotChangeNow) {
  const Fum f;
  GaitRequest r;
  r.alpha_rad = 0.4;
  ConsoleSnapshot s = f.running(5.0);
  s.state = RunState::kApproach;
  auto cmd = plan_gait_change(f.setup, r, [&] { return s; });
  ASSERT_FALSE(cmd.has_value());
  EXPECT_EQ(cmd.error().status, 409);
  s = f.running(5.0);
  ASSERT_EQ(s.gait.retarget(4.0, {0.5, 2.0, 0.05}, 2.0), gait::RetargetRefusal::kNone);
  s.blending = true;
  cmd = plan_gait_change(f.setup, r, [&] { return s; });
  ASSERT_FALSE(cmd.has_value());
  EXPECT_EQ(cmd.error().status, 409);
  EXPECT_NE(cmd.error().message.find("blending"), std::string::npos);
}

// Numbers no real snake has are refused at once naming the key (422), never planned for
// minutes (K_n 1e6..1e15) nor passed on zero samples (1e20).
TEST(ConsoleApi, PlanRefusesAbsurdNumbersAtOnceNamingTheKey) {
  const Fum f;
  const auto t0 = std::chrono::steady_clock::now();
  for (const double kn : {1e6, 1e8, 1e15, 1e20, 1e300, 4.6}) {
    GaitRequest r;
    r.kn = kn;
    const auto cmd = plan_gait_change(f.setup, r, [&] { return f.running(5.0); });
    ASSERT_FALSE(cmd.has_value()) << kn;
    EXPECT_EQ(cmd.error().status, 422) << kn;
    EXPECT_EQ(cmd.error().message.rfind("gait.kn must be in 0.5..4.5", 0), 0U)
        << cmd.error().message;
  }
  GaitRequest fast;
  fast.wave_speed_mps = 50;
  const auto cmd = plan_gait_change(f.setup, fast, [&] { return f.running(5.0); });
  ASSERT_FALSE(cmd.has_value());
  EXPECT_EQ(cmd.error().status, 422);
  EXPECT_NE(cmd.error().message.find("gait.wave_speed"), std::string::npos);
  GaitRequest wide;
  wide.alpha_rad = 2.5;
  const auto a = plan_gait_change(f.setup, wide, [&] { return f.running(5.0); });
  ASSERT_FALSE(a.has_value());
  EXPECT_NE(a.error().message.find("gait.alpha"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

TEST(ConsoleApi, StateHasTheContractsFields) {
  const Fum f;
  const json j = json::parse(state_json(f.setup, f.running(3.0)));
  for (const char* k : {"state", "t", "alpha", "kn", "wave_speed", "direction", "rate_hz",
                        "worst_late_us", "bus", "joints", "fault"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["state"], "gait");
  EXPECT_EQ(j["direction"], "head_first");
  EXPECT_NEAR(j["alpha"].get<double>(), 0.6, 1e-12);
  EXPECT_TRUE(j["fault"].is_null());
  ASSERT_EQ(j["joints"].size(), 8U);
  for (const char* k : {"id", "goal", "pos", "speed", "load", "err"}) {
    EXPECT_TRUE(j["joints"][0].contains(k)) << k;
  }
  EXPECT_EQ(j["joints"][2]["id"], 3);
  EXPECT_FALSE(j.contains("com_x_m"));  // not the physics backend
}

TEST(ConsoleApi, TelemetrySampleIsNamedAsTheCsvHeader) {
  const Fum f;
  const auto j = nlohmann::ordered_json::parse(telemetry_json(f.setup, f.running(3.0)));
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, f.setup.telemetry_columns);
  EXPECT_NEAR(j["goal3"].get<double>(), 0.2, 1e-12);
  EXPECT_TRUE(j["pos4"].is_null());  // not read this tick: the CSV's empty field
  EXPECT_NEAR(j["pos5"].get<double>(), 0.41, 1e-12);
}

// The server with nobody draining its queue: a bad request must leave the queue empty.
class ConsoleServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ConsoleServer>(fum_.setup, link_);
    auto p = server_->start("127.0.0.1", 0);
    ASSERT_TRUE(p.has_value()) << p.error();
    port_ = *p;
    link_.write_slot() = fum_.running(3.0);
    link_.publish();
  }
  void TearDown() override { server_->stop(); }
  httplib::Client client() {
    httplib::Client c("127.0.0.1", port_);
    // A planner request takes well under a second on the host and tens of seconds emulated
    // under qemu-arm (SNAKE3_UNDER_QEMU: the cross build's tests).
    c.set_read_timeout(std::getenv("SNAKE3_UNDER_QEMU") != nullptr ? 120 : 10, 0);
    return c;
  }
  httplib::Headers auth() const { return {{"Authorization", "Bearer " + fum_.setup.token}}; }

  Fum fum_;
  ConsoleLink link_;
  std::unique_ptr<ConsoleServer> server_;
  int port_ = 0;
};

void expect_json_error(const httplib::Result& r, int status) {
  ASSERT_TRUE(r) << "no answer";
  EXPECT_EQ(r->status, status) << r->body;
  const json j = json::parse(r->body, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r->body;
  EXPECT_TRUE(j.contains("error")) << r->body;
}

TEST_F(ConsoleServerTest, ReadsNeedNoToken) {
  auto c = client();
  auto s = c.Get("/api/state");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->status, 200);
  EXPECT_EQ(json::parse(s->body)["state"], "gait");
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("uPlot"), std::string::npos);
  auto js = c.Get("/assets/uPlot.iife.min.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_GT(js->body.size(), 40000U);
}

TEST_F(ConsoleServerTest, BadRequestsGetA4xxAndNeverReachTheLoop) {
  auto c = client();
  expect_json_error(c.Get("/api/nothing"), 404);
  expect_json_error(c.Get("/api/stop"), 405);
  expect_json_error(c.Post("/api/state", auth(), "{}", "application/json"), 405);
  expect_json_error(c.Delete("/api/gait", auth()), 405);
  // No token, a wrong one: 401 whatever the body.
  expect_json_error(c.Post("/api/stop", "", "application/json"), 401);
  expect_json_error(c.Post("/api/relax", {{"Authorization", "Bearer wrong-token-value!!"}}, "",
                           "application/json"),
                    401);
  expect_json_error(c.Post("/api/gait", R"({"alpha": 0.4})", "application/json"), 401);
  // With the token: bodies the rules refuse.
  expect_json_error(c.Post("/api/gait", auth(), "not json", "application/json"), 400);
  expect_json_error(
      c.Post("/api/gait", auth(), R"({"alpha": 0.4, "speed": 1})", "application/json"), 400);
  expect_json_error(c.Post("/api/gait", auth(), R"({"alpha": "big"})", "application/json"), 400);
  expect_json_error(c.Post("/api/gait", auth(), std::string(5000, ' '), "application/json"), 413);
  expect_json_error(c.Post("/api/stop", auth(), R"({"now": 1})", "application/json"), 400);
  // The planner's refusal: 422 with the joint; nothing queued either.
  auto refused = c.Post("/api/gait", auth(), R"({"alpha": 1.3})", "application/json");
  expect_json_error(refused, 422);
  ASSERT_TRUE(refused) << "no answer to the planner's request";
  EXPECT_NE(refused->body.find("joint"), std::string::npos);
  // A start without --wait-for-start: 409.
  expect_json_error(c.Post("/api/start", auth(), "", "application/json"), 409);
  EXPECT_EQ(link_.queued(), 0U);
}

TEST_F(ConsoleServerTest, AStopWithTheTokenIsQueuedForTheLoop) {
  auto c = client();
  c.set_read_timeout(5, 0);
  // Nobody answers the command: the server says 200 once queued and not yet applied.
  auto r = c.Post("/api/stop", auth(), "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(r->body)["applied"], false);
  ConsoleCommand cmd;
  ASSERT_TRUE(link_.pop_command(cmd));
  EXPECT_EQ(cmd.kind, ConsoleCommand::Kind::kStop);
}

// A raw TCP connection to the server (for what httplib's client will not do: a header sent a
// byte at a time, a Host header of another name, a stream held open).
class Raw {
 public:
  explicit Raw(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    timeval tv{2, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~Raw() { ::close(fd_); }
  Raw(const Raw&) = delete;
  Raw& operator=(const Raw&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }
  bool send(const std::string& s) {
    return ::send(fd_, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size());
  }
  // What arrives until `until` is in it, the peer closes, or 3 s pass.
  std::string read_until(const std::string& until) {
    std::string got;
    char b[4096];
    const auto deadline = std::chrono::steady_clock::now() + 3s;
    while (got.find(until) == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      const ssize_t n = ::recv(fd_, b, sizeof b, 0);
      if (n <= 0) break;
      got.append(b, static_cast<std::size_t>(n));
    }
    return got;
  }
  // True when the server closed the connection (end of file within 2 s).
  bool closed_by_peer() {
    char b[256];
    for (;;) {
      const ssize_t n = ::recv(fd_, b, sizeof b, 0);
      if (n == 0 || (n < 0 && errno == ECONNRESET)) return true;
      if (n < 0) return false;
    }
  }
  [[nodiscard]] int fd() const { return fd_; }

 private:
  int fd_ = -1;
  bool ok_ = false;
};

std::string request(const std::string& method, const std::string& path, const std::string& host,
                    const std::string& extra = "") {
  return method + " " + path + " HTTP/1.1\r\nHost: " + host + "\r\n" + extra + "\r\n";
}

TEST_F(ConsoleServerTest, AHostOfAnotherNameIsRefused) {
  // DNS rebinding: a page of evil.example whose name resolves to the robot.
  for (const char* path : {"/api/state", "/", "/api/telemetry"}) {
    Raw r(port_);
    ASSERT_TRUE(r.ok());
    r.send(request("GET", path, "evil.example", "Connection: close\r\n"));
    const std::string got = r.read_until("}");
    EXPECT_EQ(got.rfind("HTTP/1.1 403", 0), 0U) << path << ": " << got;
    EXPECT_NE(got.find("evil.example"), std::string::npos) << got;
  }
  Raw stop(port_);
  stop.send(request("POST", "/api/stop", "evil.example:" + std::to_string(port_),
                    "Authorization: Bearer " + fum_.setup.token + "\r\nContent-Length: 0\r\n"));
  EXPECT_EQ(stop.read_until("}").rfind("HTTP/1.1 403", 0), 0U);
  EXPECT_EQ(link_.queued(), 0U) << "a refused Host never reaches the loop";
  // The served address and localhost, with or without a port, are this console.
  for (const std::string& host : {"127.0.0.1:" + std::to_string(port_), std::string("localhost"),
                                  std::string("LOCALHOST:8080")}) {
    Raw r(port_);
    r.send(request("GET", "/api/state", host, "Connection: close\r\n"));
    EXPECT_EQ(r.read_until("\r\n").rfind("HTTP/1.1 200", 0), 0U) << host;
  }
}

// A refusal before the body is read (401) leaves the connection usable: the next request on it
// starts after that body (a page retrying with the token reuses its connection).
TEST_F(ConsoleServerTest, ARefusedBodyDoesNotSpoilTheNextRequestOnTheConnection) {
  Raw r(port_);
  const std::string body = R"({"alpha": 0.4})";
  r.send(request("POST", "/api/gait", "127.0.0.1",
                 "Content-Type: application/json\r\nContent-Length: " +
                     std::to_string(body.size()) + "\r\n") +
         body);
  EXPECT_EQ(r.read_until("}").rfind("HTTP/1.1 401", 0), 0U);
  r.send(request("GET", "/api/state", "127.0.0.1", "Connection: close\r\n"));
  EXPECT_EQ(r.read_until("\r\n").rfind("HTTP/1.1 200", 0), 0U) << "the body read as a request";
}

TEST_F(ConsoleServerTest, EveryAnswerCarriesTheBrowserSecurityHeaders) {
  auto c = client();
  for (const char* path : {"/", "/api/state", "/api/nothing", "/assets/console.js"}) {
    auto r = c.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff") << path;
    EXPECT_EQ(r->get_header_value("X-Frame-Options"), "DENY") << path;
    EXPECT_NE(r->get_header_value("Content-Security-Policy").find("frame-ancestors 'none'"),
              std::string::npos)
        << path;
  }
  Raw s(port_);
  s.send(request("GET", "/api/telemetry", "127.0.0.1"));
  const std::string head = s.read_until("\r\n\r\n");
  EXPECT_NE(head.find("text/event-stream"), std::string::npos) << head;
  EXPECT_NE(head.find("X-Frame-Options: DENY"), std::string::npos) << head;
  EXPECT_NE(head.find("frame-ancestors 'none'"), std::string::npos) << head;
}

TEST_F(ConsoleServerTest, StaticAssetsAreRevalidatedByETag) {
  auto c = client();
  auto first = c.Get("/assets/uPlot.iife.min.js");
  ASSERT_TRUE(first);
  const std::string tag = first->get_header_value("ETag");
  ASSERT_FALSE(tag.empty());
  EXPECT_EQ(first->get_header_value("Cache-Control"), "no-cache");
  auto again = c.Get("/assets/uPlot.iife.min.js", {{"If-None-Match", tag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  EXPECT_TRUE(again->body.empty());
  auto other = c.Get("/assets/uPlot.iife.min.js", {{"If-None-Match", "\"0000\""}});
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 200);
  EXPECT_EQ(other->body.size(), first->body.size());
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_NE(page->get_header_value("ETag"), tag) << "one tag an asset";
  auto icon = c.Get("/favicon.ico");
  ASSERT_TRUE(icon);
  EXPECT_EQ(icon->status, 200) << "no 404 on every load";
}

TEST_F(ConsoleServerTest, TheStateAndTheStreamNameTheRun) {
  auto c = client();
  auto r = c.Get("/api/state");
  ASSERT_TRUE(r);
  const json j = json::parse(r->body);
  const std::string id = j["run_id"].get<std::string>();
  EXPECT_EQ(id, server_->run_id());
  EXPECT_EQ(id.size(), 12U);
  EXPECT_DOUBLE_EQ(j["usable_torque_nm"].get<double>(), fum_.setup.limits.usable_torque_nm());
  ASSERT_TRUE(j["ranges"].is_object());
  Raw s(port_);
  s.send(request("GET", "/api/telemetry", "127.0.0.1"));
  const std::string got = s.read_until("\"run_id\":\"" + id + "\"");
  EXPECT_NE(got.find("event: state\ndata: {"), std::string::npos) << got;
  EXPECT_NE(got.find("\"run_id\":\"" + id + "\""), std::string::npos) << got;
  // Another server is another run.
  ConsoleLink other_link;
  ConsoleServer other(fum_.setup, other_link);
  EXPECT_NE(other.run_id(), id);
}

// A stand-in for the loop: pops commands and answers them every 10 ms, as a 100 Hz tick, and
// keeps its worst wake-up lateness.
class FakeLoop {
 public:
  explicit FakeLoop(ConsoleLink& link, ConsoleSnapshot base) : link_(link), base_(base) {
    th_ = std::thread([this] { run(); });
  }
  ~FakeLoop() {
    stop_ = true;
    th_.join();
  }
  FakeLoop(const FakeLoop&) = delete;
  FakeLoop& operator=(const FakeLoop&) = delete;
  double worst_late_ms() const { return worst_late_us_.load() / 1000.0; }
  void reset_late() { worst_late_us_ = 0; }

 private:
  void run() {
    std::array<CommandAck, kConsoleQueueSlots> acks{};
    auto next = std::chrono::steady_clock::now();
    std::uint32_t tick = base_.tick;
    while (!stop_) {
      next += std::chrono::milliseconds(10);
      std::this_thread::sleep_until(next);
      const auto late = std::chrono::steady_clock::now() - next;
      const auto us =
          static_cast<int>(std::chrono::duration_cast<std::chrono::microseconds>(late).count());
      if (us > worst_late_us_) worst_late_us_ = us;
      ConsoleCommand c;
      while (link_.pop_command(c))
        acks[c.seq % kConsoleQueueSlots] = {c.seq, CommandResult::kApplied};
      ConsoleSnapshot& s = link_.write_slot();
      s = base_;
      s.tick = ++tick;
      s.acks = acks;
      link_.publish();
    }
  }
  ConsoleLink& link_;
  ConsoleSnapshot base_;
  std::atomic<bool> stop_{false};
  std::atomic<int> worst_late_us_{0};
  std::thread th_;
};

TEST_F(ConsoleServerTest, AControlIsAnsweredWithin200msBeside50SlowClientsAnd50Streams) {
  FakeLoop loop(link_, fum_.running(3.0));
  const auto stop_once = [&] {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(5, 0);
    const auto t0 = std::chrono::steady_clock::now();
    auto r = c.Post("/api/stop", auth(), "", "application/json");
    const auto ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_TRUE(r) << "no answer";
    if (r) {
      EXPECT_EQ(r->status, 200) << r->body;
      EXPECT_EQ(json::parse(r->body)["applied"], true) << r->body;
    }
    return ms;
  };
  double quiet = 0;
  for (int i = 0; i < 5; ++i) quiet = std::max(quiet, stop_once());
  const double late_quiet = loop.worst_late_ms();
  loop.reset_late();

  // 50 connections that send their header a byte at a time (never whole), 50 streams held open
  // and read.
  std::vector<std::unique_ptr<Raw>> slow, streams;
  for (int i = 0; i < 50; ++i) {
    slow.push_back(std::make_unique<Raw>(port_));
    ASSERT_TRUE(slow.back()->ok());
    slow.back()->send("G");
  }
  for (int i = 0; i < 50; ++i) {
    streams.push_back(std::make_unique<Raw>(port_));
    ASSERT_TRUE(streams.back()->ok());
    streams.back()->send(request("GET", "/api/telemetry", "127.0.0.1"));
  }
  for (auto& s : streams) {
    EXPECT_NE(s->read_until("\r\n\r\n").find("200 OK"), std::string::npos) << "a stream refused";
  }
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    const std::string line = "GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ";
    for (std::size_t k = 1; !done && k < line.size(); ++k) {
      for (auto& c : slow) c->send(std::string(1, line[k]));
      char b[4096];
      for (auto& s : streams) (void)::recv(s->fd(), b, sizeof b, MSG_DONTWAIT);
      for (int w = 0; w < 10 && !done; ++w) std::this_thread::sleep_for(100ms);
    }
  });
  std::this_thread::sleep_for(1500ms);
  EXPECT_EQ(server_->streams(), 50);
  double loaded = 0;
  for (int i = 0; i < 10; ++i) loaded = std::max(loaded, stop_once());
  // A page load and the state are answered too.
  auto c = client();
  auto st = c.Get("/api/state");
  ASSERT_TRUE(st);
  EXPECT_EQ(st->status, 200);
  const double late_loaded = loop.worst_late_ms();
  done = true;
  trickle.join();
  std::printf(
      "control answered in %.1f ms at worst alone, %.1f ms beside 50 slow clients and 50 "
      "streams; the loop's worst lateness %.2f ms / %.2f ms\n",
      quiet, loaded, late_quiet, late_loaded);
  EXPECT_LT(loaded, 200.0);

  // A request that never arrives whole is dropped (408) after the request timeout.
  std::this_thread::sleep_for(kConsoleRequestTimeout);
  EXPECT_TRUE(slow.front()->closed_by_peer()) << "a slow client outlived the request timeout";
}

TEST_F(ConsoleServerTest, HalfSentRequestsFromOneAddressAreBounded) {
  std::vector<std::unique_ptr<Raw>> held;
  for (int i = 0; i < kConsoleMaxPendingPerPeer; ++i) {
    held.push_back(std::make_unique<Raw>(port_));
    held.back()->send("G");
  }
  std::this_thread::sleep_for(200ms);
  Raw extra(port_);
  extra.send("G");
  EXPECT_TRUE(extra.closed_by_peer())
      << "one address may hold at most " << kConsoleMaxPendingPerPeer << " half-sent requests";
  held.clear();
  std::this_thread::sleep_for(200ms);
  auto c = client();
  auto r = c.Get("/api/state");
  ASSERT_TRUE(r) << "served again once they left";
  EXPECT_EQ(r->status, 200);
}

TEST(ConsoleServerStop, DoesNotWaitForAPlanningThatNeverEnds) {
  Fum f;
  // A planner that blocks until released (it outlives the server: what it uses is its own).
  struct Gate {
    std::mutex m;
    std::condition_variable cv;
    bool entered = false, released = false;
  };
  auto gate = std::make_shared<Gate>();
  f.setup.planner =
      [gate](const ConsoleSetup&, const GaitRequest&,
             const std::function<ConsoleSnapshot()>& latest) -> Result<ConsoleCommand, ApiError> {
    std::unique_lock<std::mutex> lock(gate->m);
    gate->entered = true;
    gate->cv.notify_all();
    gate->cv.wait(lock, [&] { return gate->released; });
    (void)latest();  // after the server stopped: the link is let go of, a final snapshot
    return fail(ApiError{409, "released", std::nullopt});
  };
  ConsoleLink link;
  link.write_slot() = f.running(3.0);
  link.publish();
  auto server = std::make_unique<ConsoleServer>(f.setup, link);
  auto port = server->start("127.0.0.1", 0);
  ASSERT_TRUE(port.has_value());
  std::thread client([&] {
    httplib::Client c("127.0.0.1", *port);
    c.set_read_timeout(20, 0);
    auto r = c.Post("/api/gait", {{"Authorization", "Bearer " + f.setup.token}}, R"({"kn": 1e8})",
                    "application/json");
    EXPECT_FALSE(r && r->status == 200);
  });
  {
    std::unique_lock<std::mutex> lock(gate->m);
    ASSERT_TRUE(gate->cv.wait_for(lock, 5s, [&] { return gate->entered; }));
  }
  const auto t0 = std::chrono::steady_clock::now();
  server->stop();
  server.reset();
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(ms, 1000.0) << "stop() waited on the planning";
  client.join();  // the client saw its connection end, not an answer
  {
    const std::lock_guard<std::mutex> lock(gate->m);
    gate->released = true;
  }
  gate->cv.notify_all();
  std::this_thread::sleep_for(100ms);  // the worker finishes on its own, the link untouched
}

}  // namespace
}  // namespace snake3::app

namespace snake3::app {
namespace {

// POST /api/maneuver: lift_head and lower_head planned like a gait change and applied to the
// loop's gait; a lift beyond the limits 422 naming the limit and the most links; a cross_gap
// the planner refuses 422 naming the widest gap, one it accepts without crossing.stride 501.
TEST(ConsoleApiManeuver, LiftAndLowerThenRefusedLiftAndCrossGap) {
  Fum f;
  f.setup.limits.torque_margin = 0.2;
  ConsoleSnapshot s = f.running(5.0);
  auto lift = parse_maneuver_request(R"({"kind": "lift_head", "links": 2})");
  ASSERT_TRUE(lift.has_value()) << lift.error().message;
  const auto cmd = plan_maneuver(f.setup, *lift, [&] { return s; });
  ASSERT_TRUE(cmd.has_value()) << cmd.error().message;
  EXPECT_EQ(cmd->kind, ConsoleCommand::Kind::kLiftHead);
  EXPECT_EQ(cmd->links, 2);
  EXPECT_DOUBLE_EQ(cmd->t0_s, 5.0 + f.setup.lead_s);
  EXPECT_NEAR(cmd->angle_rad, 30.0 * std::acos(-1.0) / 180.0, 1e-12);
  EXPECT_EQ(cmd->base_lifts, 0);
  // The loop applies it (runtime_console.cpp does exactly this call).
  ASSERT_EQ(s.gait.lift_head(cmd->t0_s, cmd->links, cmd->angle_rad, cmd->ramp_s),
            gait::RetargetRefusal::kNone);
  // Lowering while the lift still blends: 409; once held: planned, 200 on the server.
  auto lower = parse_maneuver_request(R"({"kind": "lower_head"})");
  ASSERT_TRUE(lower.has_value());
  auto early = plan_maneuver(f.setup, *lower, [&] { return s; });
  ASSERT_FALSE(early.has_value());
  EXPECT_EQ(early.error().status, 409);
  EXPECT_NE(early.error().message.find("blending"), std::string::npos) << early.error().message;
  s.t_s = cmd->t0_s + cmd->ramp_s + 1.0;
  const auto down = plan_maneuver(f.setup, *lower, [&] { return s; });
  ASSERT_TRUE(down.has_value()) << down.error().message;
  EXPECT_EQ(down->kind, ConsoleCommand::Kind::kLowerHead);
  EXPECT_EQ(down->base_lifts, 1);
  // A second lift while lifted: 409.
  auto again = plan_maneuver(f.setup, *lift, [&] { return s; });
  ASSERT_FALSE(again.has_value());
  EXPECT_EQ(again.error().status, 409);
  EXPECT_NE(again.error().message.find("lifted already"), std::string::npos);

  // Five links: 422 naming the limit and the most links this body lifts.
  ConsoleSnapshot flat = f.running(5.0);
  auto five = parse_maneuver_request(R"({"kind": "lift_head", "links": 5})");
  ASSERT_TRUE(five.has_value());
  const auto no = plan_maneuver(f.setup, *five, [&] { return flat; });
  ASSERT_FALSE(no.has_value());
  EXPECT_EQ(no.error().status, 422);
  EXPECT_NE(no.error().message.find("clearance"), std::string::npos) << no.error().message;
  EXPECT_NE(no.error().message.find("the most links this body lifts at 30 deg within the limits "
                                    "is 4"),
            std::string::npos)
      << no.error().message;
  // Lowering a head that is not lifted: 409.
  const auto not_lifted = plan_maneuver(f.setup, *lower, [&] { return flat; });
  ASSERT_FALSE(not_lifted.has_value());
  EXPECT_EQ(not_lifted.error().status, 409);

  // A gap too wide: 422 naming the widest one; one within the limits: 501, never a fake 200.
  auto wide = parse_maneuver_request(R"({"kind": "cross_gap", "ahead_m": 0.3, "width_m": 0.4})");
  ASSERT_TRUE(wide.has_value());
  const auto refused = plan_maneuver(f.setup, *wide, [&] { return flat; });
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().status, 422);
  EXPECT_NE(refused.error().message.find("the widest gap this body crosses within the limits is "
                                         "0.29"),
            std::string::npos)
      << refused.error().message;
  auto ok = parse_maneuver_request(R"({"kind": "cross_gap", "ahead_m": 0.3, "width_m": 0.15})");
  ASSERT_TRUE(ok.has_value());
  // Without crossing.stride the loop cannot place it: 501 naming the key, never a fake 200.
  ConsoleSetup uncalibrated = f.setup;
  uncalibrated.crossing.reset();
  const auto feasible = plan_maneuver(uncalibrated, *ok, [&] { return flat; });
  ASSERT_FALSE(feasible.has_value());
  EXPECT_EQ(feasible.error().status, 501);
  EXPECT_NE(feasible.error().message.find("crossing.stride is not set"), std::string::npos)
      << feasible.error().message;
  auto step = parse_maneuver_request(R"({"kind": "climb_step", "ahead_m": 0.3, "height_m": 0.5})");
  ASSERT_TRUE(step.has_value());
  const auto tall = plan_maneuver(f.setup, *step, [&] { return flat; });
  ASSERT_FALSE(tall.has_value());
  EXPECT_EQ(tall.error().status, 422);
  EXPECT_NE(tall.error().message.find("tallest step up"), std::string::npos);
}

// GET /api/state carries the held lift (down, lifting, lifted, lowering with its links, angle
// and times) and the configuration's terrain, for the page's badge and side view.
TEST(ConsoleApiManeuver, TheStateSaysTheLiftAndTheTerrain) {
  Fum f;
  f.setup.terrain = {{true, 0.3, 0.15}, {false, 0.9, -0.03}};
  ConsoleSnapshot s = f.running(5.0);
  json j = json::parse(state_json(f.setup, s));
  EXPECT_EQ(j["head_lift"]["state"], "down");
  EXPECT_FALSE(j["head_lift"].contains("links"));
  ASSERT_EQ(j["terrain"].size(), 2U);
  EXPECT_DOUBLE_EQ(j["terrain"][0]["gap"]["at"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(j["terrain"][0]["gap"]["width"].get<double>(), 0.15);
  EXPECT_DOUBLE_EQ(j["terrain"][1]["step"]["at"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(j["terrain"][1]["step"]["height"].get<double>(), -0.03);

  const double deg = std::acos(-1.0) / 180.0;
  ASSERT_EQ(s.gait.lift_head(5.1, 2, 25 * deg, 1.5), gait::RetargetRefusal::kNone);
  s.t_s = 5.5;
  j = json::parse(state_json(f.setup, s));
  EXPECT_EQ(j["head_lift"]["state"], "lifting");
  EXPECT_EQ(j["head_lift"]["links"], 2);
  EXPECT_NEAR(j["head_lift"]["angle_deg"].get<double>(), 25.0, 1e-9);
  EXPECT_DOUBLE_EQ(j["head_lift"]["t0"].get<double>(), 5.1);
  EXPECT_DOUBLE_EQ(j["head_lift"]["t_end"].get<double>(), 6.6);
  s.t_s = 7.0;
  EXPECT_EQ(json::parse(state_json(f.setup, s))["head_lift"]["state"], "lifted");
  ASSERT_EQ(s.gait.lower_head(7.1, 1.5), gait::RetargetRefusal::kNone);
  s.t_s = 7.5;
  EXPECT_EQ(json::parse(state_json(f.setup, s))["head_lift"]["state"], "lowering");
  s.t_s = 9.0;
  j = json::parse(state_json(f.setup, s));
  EXPECT_EQ(j["head_lift"]["state"], "down");
  EXPECT_EQ(j["head_lift"]["links"], 2);  // the last lift's, for the record

  // The flat floor: an empty list.
  EXPECT_TRUE(json::parse(state_json(Fum().setup, Fum().running(1.0)))["terrain"].empty());
}

TEST(ConsoleApiManeuver, BadBodiesAre400) {
  for (const char* b :
       {R"({})", R"({"kind": "jump"})", R"({"kind": "lift_head"})",
        R"({"kind": "lift_head", "links": 2.5})", R"({"kind": "lower_head", "links": 2})",
        R"({"kind": "cross_gap", "ahead_m": 0.3})",
        R"({"kind": "climb_step", "ahead_m": 0.3, "height_m": 0})"}) {
    const auto r = parse_maneuver_request(b);
    ASSERT_FALSE(r.has_value()) << b;
    EXPECT_EQ(r.error().status, 400) << b;
  }
}

}  // namespace
}  // namespace snake3::app

namespace snake3::app {
namespace {

// cross_gap / climb_step within the limits: 200 and the crossing blends in ahead_m ahead of the
// head's present estimated position (crossing.stride per wave cycle so far); the loop applies
// the schedule; a second one while it runs 409; one too near for the blends 422 naming the
// nearest ahead_m.
TEST(ConsoleApiManeuver, ACrossingWithinTheLimitsBlendsInAheadOfTheHeadsEstimate) {
  Fum f;
  f.setup.limits.torque_margin = 0.2;
  ASSERT_TRUE(f.setup.crossing.has_value());
  ConsoleSnapshot s = f.running(30.0);
  // The estimate: a stride per wave period at full amplitude, less over the 2 s start ramp.
  const double stride = *f.cfg.crossing.stride_m;
  const double period = f.in.gait.body_length_m / f.in.gait.kn / f.in.gait.wave_speed_mps;
  auto gap = parse_maneuver_request(R"({"kind": "cross_gap", "ahead_m": 0.2, "width_m": 0.15})");
  ASSERT_TRUE(gap.has_value());
  const auto cmd = plan_maneuver(f.setup, *gap, [&] { return s; });
  ASSERT_TRUE(cmd.has_value()) << cmd.error().message;
  EXPECT_EQ(cmd->kind, ConsoleCommand::Kind::kCross);
  EXPECT_GT(cmd->head_m, stride * 28.0 / period);
  EXPECT_LT(cmd->head_m, stride * 30.0 / period);
  EXPECT_DOUBLE_EQ(cmd->ahead_m, 0.2);
  EXPECT_GE(cmd->t0_s, 30.0 + f.setup.lead_s);
  EXPECT_FALSE(cmd->schedule.empty());
  // The head is lifted from the margin before the gap by the fastest estimate: the first blend
  // begins some seconds on (0.2 m less the margin and the tolerance at 13 mm/s), not at once,
  // and the last ends after the tail has passed.
  const double lead_m = 0.2 - f.cfg.crossing.margin_m - f.cfg.crossing.tolerance * 0.6;
  EXPECT_NEAR(cmd->schedule.begin_s(), 30.0 + lead_m / (stride / period) - f.cfg.crossing.ramp_s,
              1.0);
  EXPECT_GT(cmd->schedule.end_s(), cmd->t0_s + 40.0);
  // The loop applies it (runtime_console.cpp does exactly this call).
  ASSERT_EQ(s.gait.cross(cmd->schedule), gait::RetargetRefusal::kNone);
  const auto second = plan_maneuver(f.setup, *gap, [&] { return s; });
  ASSERT_FALSE(second.has_value());
  EXPECT_EQ(second.error().status, 409);
  EXPECT_NE(second.error().message.find("a crossing is under way"), std::string::npos)
      << second.error().message;
  // A lift while it runs: 409.
  auto lift = parse_maneuver_request(R"({"kind": "lift_head", "links": 2})");
  const auto no_lift = plan_maneuver(f.setup, *lift, [&] { return s; });
  ASSERT_FALSE(no_lift.has_value());
  EXPECT_EQ(no_lift.error().status, 409);

  // Too near: the blends cannot begin in time; 422 naming the nearest ahead_m.
  ConsoleSnapshot flat = f.running(30.0);
  auto near = parse_maneuver_request(R"({"kind": "cross_gap", "ahead_m": 0.01, "width_m": 0.15})");
  const auto too_near = plan_maneuver(f.setup, *near, [&] { return flat; });
  ASSERT_FALSE(too_near.has_value());
  EXPECT_EQ(too_near.error().status, 422);
  EXPECT_NE(too_near.error().message.find("ahead_m at least"), std::string::npos)
      << too_near.error().message;
  // A 20 mm step up within the limits: 200 as well.
  auto step = parse_maneuver_request(R"({"kind": "climb_step", "ahead_m": 0.2, "height_m": 0.02})");
  const auto climb = plan_maneuver(f.setup, *step, [&] { return flat; });
  ASSERT_TRUE(climb.has_value()) << climb.error().message;
  EXPECT_EQ(climb->kind, ConsoleCommand::Kind::kCross);
  // Not while the gait is not running: 409.
  ConsoleSnapshot holding = flat;
  holding.state = RunState::kHolding;
  const auto idle = plan_maneuver(f.setup, *gap, [&] { return holding; });
  ASSERT_FALSE(idle.has_value());
  EXPECT_EQ(idle.error().status, 409);
}

}  // namespace
}  // namespace snake3::app
