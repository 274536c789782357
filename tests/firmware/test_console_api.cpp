// The console's request rules and API without a loop: bodies (size, JSON, fields, types, NaN),
// the token, the JSON of the state and of a telemetry sample, the planning of a gait change;
// and the server in-process: every bad request gets its 4xx with a JSON error and never reaches
// the loop's queue.
#include <gtest/gtest.h>
#include <httplib.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "src/console_api.hpp"
#include "src/console_server.hpp"

namespace snake3::app {
namespace {

using nlohmann::json;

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
    c.set_read_timeout(10, 0);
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

}  // namespace
}  // namespace snake3::app
