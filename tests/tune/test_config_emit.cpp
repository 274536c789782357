// config::to_yaml(): the configuration written back loads with load_config() to the same values,
// key by key, for every shipped configuration and for one with every optional value changed;
// the comments land in the text and do not change what loads.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "snake3/config/config.hpp"
#include "snake3/config/emit.hpp"

namespace snake3::config {
namespace {

namespace fs = std::filesystem;

std::string cfg_path(const char* name) {
  return (fs::path(SNAKE3_SOURCE_DIR) / "configs" / name).string();
}

void expect_same(const Config& a, const Config& b) {
  EXPECT_EQ(a.robot.name, b.robot.name);
  EXPECT_EQ(a.robot.links, b.robot.links);
  EXPECT_EQ(a.robot.link_length_m, b.robot.link_length_m);
  EXPECT_EQ(a.robot.link_mass_kg, b.robot.link_mass_kg);
  EXPECT_EQ(a.robot.com_offset_m, b.robot.com_offset_m);
  EXPECT_EQ(a.robot.inertia_kgm2, b.robot.inertia_kgm2);
  EXPECT_EQ(a.robot.width_m, b.robot.width_m);
  EXPECT_EQ(a.robot.height_m, b.robot.height_m);
  EXPECT_EQ(a.robot.joint_axis_height_m, b.robot.joint_axis_height_m);
  EXPECT_EQ(a.robot.link_end, b.robot.link_end);
  EXPECT_EQ(a.gait.alpha_rad, b.gait.alpha_rad);
  EXPECT_EQ(a.gait.kn, b.gait.kn);
  EXPECT_EQ(a.gait.body_length_m, b.gait.body_length_m);
  EXPECT_EQ(a.gait.profile, b.gait.profile);
  EXPECT_EQ(a.gait.duration_s, b.gait.duration_s);
  EXPECT_EQ(a.gait.accel_mps2, b.gait.accel_mps2);
  EXPECT_EQ(a.gait.wave_speed_mps, b.gait.wave_speed_mps);
  EXPECT_EQ(a.gait.ramp_s, b.gait.ramp_s);
  EXPECT_EQ(a.contact.mu, b.contact.mu);
  EXPECT_EQ(a.contact.gravity_mps2, b.contact.gravity_mps2);
  EXPECT_EQ(a.contact.support_rule, b.contact.support_rule);
  EXPECT_EQ(a.contact.touch_tolerance_m, b.contact.touch_tolerance_m);
  EXPECT_EQ(a.limits.joint_range_deg, b.limits.joint_range_deg);
  EXPECT_EQ(a.limits.max_joint_speed_dps, b.limits.max_joint_speed_dps);
  EXPECT_EQ(a.limits.max_torque_nm, b.limits.max_torque_nm);
  EXPECT_EQ(a.limits.torque_margin, b.limits.torque_margin);
  EXPECT_EQ(a.limits.check_stability, b.limits.check_stability);
  ASSERT_EQ(a.servos.size(), b.servos.size());
  for (std::size_t i = 0; i < a.servos.size(); ++i) {
    EXPECT_EQ(a.servos[i].id, b.servos[i].id) << i;
    EXPECT_EQ(a.servos[i].offset, b.servos[i].offset) << i;
    EXPECT_EQ(a.servos[i].direction, b.servos[i].direction) << i;
  }
  EXPECT_EQ(a.bus.baud_bps, b.bus.baud_bps);
  EXPECT_EQ(a.bus.return_delay_us, b.bus.return_delay_us);
  EXPECT_EQ(a.bus.reply_margin_us, b.bus.reply_margin_us);
  EXPECT_EQ(a.bus.echo, b.bus.echo);
  EXPECT_EQ(a.bus.direction_pin_gpio, b.bus.direction_pin_gpio);
  EXPECT_EQ(a.bus.retries, b.bus.retries);
  EXPECT_EQ(a.loop.rate_hz, b.loop.rate_hz);
  EXPECT_EQ(a.loop.on_fault, b.loop.on_fault);
  EXPECT_EQ(a.loop.missed_deadline_budget, b.loop.missed_deadline_budget);
  EXPECT_EQ(a.loop.overload_time_s, b.loop.overload_time_s);
  EXPECT_EQ(a.loop.max_tracking_error_deg, b.loop.max_tracking_error_deg);
  EXPECT_EQ(a.loop.tracking_fault_s, b.loop.tracking_fault_s);
  EXPECT_EQ(a.loop.max_stall_s, b.loop.max_stall_s);
  EXPECT_EQ(a.loop.approach_speed_dps, b.loop.approach_speed_dps);
  EXPECT_EQ(a.loop.feedback, b.loop.feedback);
  EXPECT_EQ(a.sim.backend, b.sim.backend);
  EXPECT_EQ(a.sim.seed, b.sim.seed);
  EXPECT_EQ(a.tune.duration_s, b.tune.duration_s);
  EXPECT_EQ(a.tune.settle_s, b.tune.settle_s);
  EXPECT_EQ(a.tune.robust, b.tune.robust);
  EXPECT_EQ(a.tune.bounds.alpha_rad, b.tune.bounds.alpha_rad);
  EXPECT_EQ(a.tune.bounds.kn, b.tune.bounds.kn);
  EXPECT_EQ(a.tune.bounds.wave_speed_mps, b.tune.bounds.wave_speed_mps);
  EXPECT_EQ(a.http.listen.has_value(), b.http.listen.has_value());
  if (a.http.listen && b.http.listen) {
    EXPECT_EQ(a.http.listen->address, b.http.listen->address);
    EXPECT_EQ(a.http.listen->port, b.http.listen->port);
  }
  EXPECT_EQ(a.http.token, b.http.token);
  EXPECT_EQ(a.http.stream_hz, b.http.stream_hz);
}

Config reload(const Config& c, const EmitComments& comments = {}) {
  const std::string text = to_yaml(c, comments);
  auto r = parse_config(text, "emitted");
  EXPECT_TRUE(r) << (r ? "" : r.error().describe()) << "\n" << text;
  return r ? std::move(r).value() : Config{};
}

TEST(ConfigEmit, ShippedConfigurationsRoundTrip) {
  for (const char* name : {"fum-snake3.yaml", "paper-table1.yaml"}) {
    SCOPED_TRACE(name);
    auto c = load_config(cfg_path(name));
    ASSERT_TRUE(c) << c.error().describe();
    expect_same(*c, reload(*c));
  }
}

TEST(ConfigEmit, EveryOptionalValueRoundTrips) {
  // Values away from every default, per-link lists that differ, a direction pin, the tune box.
  auto c = load_config(cfg_path("fum-snake3.yaml"),
                       std::vector<std::string>{
                           "robot.link_mass=[0.1, 0.2, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15, 0.3]",
                           "robot.link_end=flat",
                           "gait.alpha=0.1234567890123",
                           "gait.duration=30",
                           "contact.support_rule=outermost",
                           "limits.torque_margin=0.2",
                           "limits.check_stability=false",
                           "servos.2.offset=-7",
                           "servos.3.direction=-1",
                           "bus.direction_pin=17",
                           "bus.echo=true",
                           "loop.on_fault=relax",
                           "loop.feedback=round-robin",
                           "sim.backend=physics",
                           "sim.seed=42",
                           "tune.duration=7.5",
                           "tune.settle=0.5",
                           "tune.robust=true",
                           "tune.bounds.alpha=[0.2, 0.9]",
                           "tune.bounds.wave_speed=[0.02, 0.7]",
                           "http.listen=0.0.0.0:8080",
                           "http.token=abcdefghijklmnop0123",
                           "http.stream_hz=10"});
  ASSERT_TRUE(c) << c.error().describe();
  const Config back = reload(*c);
  expect_same(*c, back);
  ASSERT_TRUE(back.tune.bounds.alpha_rad.has_value());
  EXPECT_EQ(back.tune.bounds.alpha_rad->second, 0.9);
  EXPECT_FALSE(back.tune.bounds.kn.has_value());
  EXPECT_EQ(back.bus.direction_pin_gpio, 17);
  ASSERT_TRUE(back.http.listen.has_value());
  EXPECT_EQ(back.http.listen->port, 8080);
}

TEST(ConfigEmit, CommentsAreWrittenAndIgnoredOnLoad) {
  auto c = load_config(cfg_path("fum-snake3.yaml"));
  ASSERT_TRUE(c);
  EmitComments comments;
  comments.header = "tuned by a test\nsecond line";
  comments.keys["gait.alpha"] = "rad, tuned (was 0.6)";
  const std::string text = to_yaml(*c, comments);
  EXPECT_EQ(text.rfind("# tuned by a test\n# second line\n", 0), 0U) << text;
  EXPECT_NE(text.find("alpha: 0.6  # rad, tuned (was 0.6)"), std::string::npos) << text;
  expect_same(*c, reload(*c, comments));
}

TEST(ConfigTune, BoundsAreCheckedByTheLoader) {
  const auto bad = [](const std::string& set) {
    auto r = load_config(cfg_path("fum-snake3.yaml"), std::vector<std::string>{set});
    EXPECT_FALSE(r) << set;
    return r ? std::string() : r.error().describe();
  };
  EXPECT_NE(bad("tune.bounds.alpah=[0.1, 0.5]")
                .find("tune.bounds.alpah: unknown key (did you "
                      "mean 'tune.bounds.alpha'?)"),
            std::string::npos);
  EXPECT_NE(bad("tune.bounds.kn=[3, 2]").find("tune.bounds.kn: the lower bound must be below"),
            std::string::npos);
  EXPECT_NE(bad("tune.bounds.kn=2").find("tune.bounds.kn: expected a list [lo, hi]"),
            std::string::npos);
  EXPECT_NE(bad("tune.duration=0").find("tune.duration: must be > 0 s"), std::string::npos);
  EXPECT_NE(bad("tune.settle=-1").find("tune.settle: must be >= 0 s"), std::string::npos);
}

}  // namespace
}  // namespace snake3::config
