// The YAML configuration: the shipped robot files load, defaults follow the schema, and every
// kind of mistake is refused with a message that says where (file:line or the --set) and which
// key, so a user can fix it without reading the parser.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "config_errors.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/emit.hpp"

namespace {

using snake3::config::Config;
using namespace snake3::config::testing;  // config_errors.hpp

std::filesystem::path configs_dir() {
  // The source tree from the build (not __FILE__: a compiler cache may make that relative).
  return std::filesystem::path(SNAKE3_SOURCE_DIR) / "configs";
}

// A small but complete robot: 4 links, 3 servos. Line numbers below refer to this text.
constexpr const char* kBase =
    "robot:\n"                                 // 1
    "  links: 4\n"                             // 2
    "  link_length: 0.1\n"                     // 3
    "  link_mass: 0.2\n"                       // 4
    "gait:\n"                                  // 5
    "  alpha: 0.5\n"                           // 6
    "  kn: 2.0\n"                              // 7
    "servos:\n"                                // 8
    "  - {id: 1, offset: 0, direction: 1}\n"   // 9
    "  - {id: 2, offset: 5, direction: -1}\n"  // 10
    "  - {id: 3, offset: 0, direction: 1}\n";  // 11

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

TEST(Config, TheRobotFileDescribesTheFumSnake3) {
  const auto r = snake3::config::load_config((configs_dir() / "fum-snake3.yaml").string());
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  const Config& c = *r;
  EXPECT_EQ(c.robot.links, 9);
  EXPECT_NEAR(c.robot.total_length_m(), 0.670, 1e-6);  // section 6: 670 mm fully flat
  EXPECT_NEAR(c.robot.total_mass_kg(), 1.4, 1e-6);     // 1.4 kg
  EXPECT_DOUBLE_EQ(c.robot.width_m, 0.075);
  EXPECT_DOUBLE_EQ(c.robot.height_m, 0.060);
  EXPECT_DOUBLE_EQ(c.gait.kn, 2.0);
  EXPECT_EQ(c.gait.profile, snake3::config::Profile::kContinuous);
  EXPECT_DOUBLE_EQ(c.limits.joint_range_deg, 125.0);
  EXPECT_DOUBLE_EQ(c.limits.max_joint_speed_dps, 360.0);
  EXPECT_DOUBLE_EQ(c.limits.max_torque_nm, 1.5);
  ASSERT_EQ(c.servos.size(), 8U);
  for (std::size_t i = 0; i < c.servos.size(); ++i) {
    EXPECT_EQ(c.servos[i].id, static_cast<int>(i) + 1);
  }
  EXPECT_EQ(c.bus.baud_bps, 1'000'000);
  EXPECT_EQ(c.bus.return_delay_us, 0);
  EXPECT_DOUBLE_EQ(c.loop.rate_hz, 100.0);
  EXPECT_FALSE(c.bus.direction_pin_gpio.has_value());
}

// The board profile: the robot file with the bus at a rate the Mini2440's UART makes from PCLK
// = 50 MHz (16 x (UBRDIV + 1) divides it) within 2 %, which an AX-12 register also gives.
TEST(Config, TheMini2440ProfileIsTheRobotFileWithTheBusAtARateTheBoardMakes) {
  const auto board = snake3::config::load_config((configs_dir() / "mini2440.yaml").string());
  ASSERT_TRUE(board.has_value()) << board.error().describe();
  const std::vector<std::string> at_board_rate{"bus.baud=285714"};
  const auto robot =
      snake3::config::load_config((configs_dir() / "fum-snake3.yaml").string(), at_board_rate);
  ASSERT_TRUE(robot.has_value()) << robot.error().describe();
  EXPECT_EQ(snake3::config::to_yaml(*board), snake3::config::to_yaml(*robot));
  const long baud = board->bus.baud_bps;
  EXPECT_EQ(baud, 285'714);
  EXPECT_EQ(2'000'000 / (6 + 1), baud);  // AX-12 Baud Rate register 6
  const double uart_clock = 50e6 / 16;
  const long divisor = std::lround(uart_clock / static_cast<double>(baud));  // UBRDIV + 1
  EXPECT_EQ(divisor, 11);
  EXPECT_LT(std::fabs(uart_clock / static_cast<double>(divisor) / static_cast<double>(baud) - 1),
            0.02);
}

TEST(Config, ThePaperFileIsTable1) {
  const auto r = snake3::config::load_config((configs_dir() / "paper-table1.yaml").string());
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  const Config& c = *r;
  EXPECT_EQ(c.robot.links, 16);
  for (double l : c.robot.link_length_m) EXPECT_DOUBLE_EQ(l, 0.1);
  for (double m : c.robot.link_mass_kg) EXPECT_DOUBLE_EQ(m, 0.1);
  EXPECT_DOUBLE_EQ(c.contact.mu, 0.3);
  EXPECT_NEAR(c.gait.alpha_rad, std::numbers::pi / 6.0, 1e-15);
  EXPECT_DOUBLE_EQ(c.gait.body_length_m, 1.6);
  EXPECT_DOUBLE_EQ(c.gait.kn, 2.0);
  EXPECT_EQ(c.gait.profile, snake3::config::Profile::kPaper);
  EXPECT_DOUBLE_EQ(c.gait.duration_s, 20.0);
  EXPECT_DOUBLE_EQ(c.gait.accel_mps2, 0.0625);
  EXPECT_EQ(c.servos.size(), 15U);  // no servos section: IDs 1..15 by default
}

TEST(Config, OmittedKeysTakeTheSchemaDefaults) {
  const auto r = parse_config(
      "robot: {links: 3, link_length: 0.2, link_mass: 0.3}\ngait: {alpha: 0.4, kn: 1.5}\n",
      "min.yaml");
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  const Config& c = *r;
  ASSERT_EQ(c.robot.com_offset_m.size(), 3U);
  EXPECT_DOUBLE_EQ(c.robot.com_offset_m[0], 0.1);                   // half the link
  EXPECT_DOUBLE_EQ(c.robot.inertia_kgm2[0], 0.3 * 0.2 * 0.2 / 12);  // slender rod
  EXPECT_DOUBLE_EQ(c.gait.body_length_m, 0.6);                      // links x length
  EXPECT_EQ(c.robot.link_end, snake3::config::LinkEnd::kRounded);
  EXPECT_DOUBLE_EQ(c.contact.mu, 0.3);
  EXPECT_DOUBLE_EQ(c.contact.gravity_mps2, 9.81);
  EXPECT_DOUBLE_EQ(c.limits.torque_margin, 0.0);
  EXPECT_TRUE(c.limits.check_stability);
  EXPECT_EQ(c.bus.reply_margin_us, 200);
  EXPECT_EQ(c.bus.retries, 2);
  EXPECT_EQ(c.loop.on_fault, snake3::config::OnFault::kHold);
  EXPECT_EQ(c.loop.missed_deadline_budget, 10);
  EXPECT_EQ(c.loop.feedback, snake3::config::Feedback::kFull);
  EXPECT_EQ(c.sim.backend, snake3::config::SimBackend::kSimple);
  EXPECT_EQ(c.sim.seed, 1U);
  ASSERT_EQ(c.servos.size(), 2U);
  EXPECT_EQ(c.servos[1].id, 2);
  EXPECT_EQ(c.servos[1].direction, 1);
}

TEST(Config, PerLinkValuesMayBeLists) {
  const auto r =
      parse_config(replace(kBase, "link_mass: 0.2", "link_mass: [0.1, 0.2, 0.3, 0.4]"), "t.yaml");
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  EXPECT_DOUBLE_EQ(r->robot.link_mass_kg[2], 0.3);
  EXPECT_DOUBLE_EQ(r->robot.total_mass_kg(), 1.0);
  EXPECT_EQ(r->servos[1].offset, 5);
  EXPECT_EQ(r->servos[1].direction, -1);
}

TEST(Config, AnUnknownKeyIsAnErrorWithItsLineAndASuggestion) {
  const auto e = expect_error(replace(kBase, "  alpha: 0.5\n", "  alpah: 0.5\n  alpha: 0.5\n"));
  EXPECT_EQ(e.kind, Kind::kUnknownKey);
  EXPECT_EQ(e.key, "gait.alpah");
  EXPECT_EQ(e.line, 6);
  EXPECT_EQ(e.describe(), "test.yaml:6: gait.alpah: unknown key (did you mean 'gait.alpha'?)");
}

TEST(Config, AKeyInTheWrongSectionPointsToTheRightOne) {
  const auto e = expect_error(replace(kBase, "  kn: 2.0\n", "  kn: 2.0\n  mu: 0.3\n"));
  EXPECT_EQ(e.kind, Kind::kUnknownKey);
  EXPECT_EQ(e.key, "gait.mu");
  EXPECT_EQ(e.line, 8);
  EXPECT_NE(e.message.find("did you mean 'contact.mu'"), std::string::npos) << e.message;
}

TEST(Config, UnknownSectionsAndServoKeysAreErrorsToo) {
  auto e = expect_error(std::string(kBase) + "limit:\n  max_torque_nm: 1.0\n");
  EXPECT_EQ(e.kind, Kind::kUnknownKey);
  EXPECT_EQ(e.key, "limit");
  EXPECT_EQ(e.line, 12);
  EXPECT_NE(e.message.find("'limits'"), std::string::npos) << e.message;

  e = expect_error(replace(kBase, "{id: 2, offset: 5", "{id: 2, ofset: 5"));
  EXPECT_EQ(e.kind, Kind::kUnknownKey);
  EXPECT_EQ(e.key, "servos[1].ofset");
  EXPECT_EQ(e.line, 10);
  EXPECT_NE(e.message.find("'offset'"), std::string::npos) << e.message;
}

TEST(Config, WrongTypesNameTheKeyAndWhatWasFound) {
  struct Case {
    std::string from, to, key;
    int line;
  };
  const std::vector<Case> cases{
      {"alpha: 0.5", "alpha: abc", "gait.alpha", 6},
      {"alpha: 0.5", "alpha: \"0.5\"", "gait.alpha", 6},  // a quoted number is a string
      {"links: 4", "links: 4.5", "robot.links", 2},
      {"links: 4", "links: [4]", "robot.links", 2},
      {"link_length: 0.1", "link_length: {a: 1}", "robot.link_length", 3},
      {"link_mass: 0.2", "link_mass: [0.1, x, 0.3, 0.4]", "robot.link_mass[1]", 4},
      {"{id: 3,", "{id: three,", "servos[2].id", 11},
  };
  for (const auto& c : cases) {
    const auto e = expect_error(replace(kBase, c.from, c.to));
    EXPECT_EQ(e.kind, Kind::kWrongType) << c.to << ": " << e.describe();
    EXPECT_EQ(e.key, c.key) << c.to;
    EXPECT_EQ(e.line, c.line) << c.to;
  }
  const auto e = expect_error(std::string(kBase) + "limits:\n  check_stability: maybe\n");
  EXPECT_EQ(e.describe(),
            "test.yaml:13: limits.check_stability: expected true or false, got 'maybe'");
}

TEST(Config, ImpossibleValuesAreRefusedWithTheReason) {
  struct Case {
    std::string extra;  // appended sections, or a replacement "from=>to"
    std::string key;
    std::string says;
  };
  const std::vector<Case> cases{
      {"links: 4=>links: 1", "robot.links", "2..32"},
      {"links: 4=>links: 33", "robot.links", "2..32"},
      {"link_length: 0.1=>link_length: -0.1", "robot.link_length", "0.01..1 m"},
      {"link_length: 0.1=>link_length: [0.1, 0.1, 0, 0.1]", "robot.link_length[2]", "0.01..1 m"},
      {"link_length: 0.1=>link_length: [0.1, 0.1]", "robot.link_length", "4 links, got 2"},
      {"link_mass: 0.2=>link_mass: 0", "robot.link_mass", "0.001..10 kg"},
      {"alpha: 0.5=>alpha: 3.5", "gait.alpha", "(0, 1.5707"},
      {"alpha: 0.5=>alpha: 0", "gait.alpha", "(0, 1.5707"},
      {"kn: 2.0=>kn: -1", "gait.kn", "0.5..2"},
      {"direction: -1=>direction: 0", "servos[1].direction", "1 or -1"},
      {"direction: -1=>direction: 2", "servos[1].direction", "-1..1"},
      {"offset: 5=>offset: 600", "servos[1].offset", "-512..511"},
      {"{id: 3,=>{id: 1,", "servos[2].id", "already used by servos[0] (line 9)"},
      {"{id: 3,=>{id: 254,", "servos[2].id", "0..253"},
      {"  - {id: 3, offset: 0, direction: 1}\n=>", "servos", "need links - 1 = 3"},
      {"loop:\n  rate_hz: 0\n", "loop.rate_hz", "(0, 1000]"},
      {"loop:\n  rate_hz: -5\n", "loop.rate_hz", "(0, 1000]"},
      {"loop:\n  approach_speed_dps: 400\n", "loop.approach_speed_dps", "max_joint_speed"},
      {"loop:\n  on_fault: explode\n", "loop.on_fault", "hold | relax"},
      {"bus:\n  baud: 700000\n", "bus.baud", "cannot run at 700000"},
      {"bus:\n  return_delay_us: 3\n", "bus.return_delay_us", "even"},
      {"contact:\n  mu: -0.1\n", "contact.mu", ">= 0"},
      {"contact:\n  support_rule: middle\n", "contact.support_rule", "outermost | minimum-norm"},
      {"contact:\n  touch_tolerance: 0\n", "contact.touch_tolerance", "> 0 m"},
      {"limits:\n  torque_margin: 1.0\n", "limits.torque_margin", "[0, 1)"},
      {"limits:\n  max_torque_nm: 0\n", "limits.max_torque_nm", "> 0"},
  };
  for (const auto& c : cases) {
    std::string text = kBase;
    if (const auto arrow = c.extra.find("=>"); arrow != std::string::npos) {
      text = replace(text, c.extra.substr(0, arrow), c.extra.substr(arrow + 2));
    } else {
      text += c.extra;
    }
    const auto e = expect_error(text);
    EXPECT_EQ(e.kind, Kind::kBadValue) << c.extra << ": " << e.describe();
    EXPECT_EQ(e.key, c.key) << c.extra;
    EXPECT_GT(e.line, 0) << c.extra;
    EXPECT_NE(e.message.find(c.says), std::string::npos) << c.extra << ": " << e.describe();
  }
}

TEST(Config, GaitProfilesCheckTheirOwnParameters) {
  const std::string paper = replace(kBase, "kn: 2.0", "kn: 2.0\n  profile: paper\n  accel: 0");
  auto e = expect_error(paper);
  EXPECT_EQ(e.key, "gait.accel");
  EXPECT_NE(e.message.find("eq. 49"), std::string::npos);

  e = expect_error(replace(kBase, "kn: 2.0", "kn: 2.0\n  ramp: 0"));
  EXPECT_EQ(e.key, "gait.ramp");
  e = expect_error(replace(kBase, "kn: 2.0", "kn: 2.0\n  duration: 3\n  ramp: 2"));
  EXPECT_EQ(e.key, "gait.ramp");
  EXPECT_NE(e.message.find("do not fit"), std::string::npos) << e.message;
  e = expect_error(replace(kBase, "kn: 2.0", "kn: 2.0\n  wave_speed: 0"));
  EXPECT_EQ(e.key, "gait.wave_speed");
  e = expect_error(replace(kBase, "kn: 2.0", "kn: 2.0\n  profile: walk"));
  EXPECT_EQ(e.key, "gait.profile");
  EXPECT_NE(e.message.find("paper | continuous"), std::string::npos);
}

TEST(Config, TheCentreOfMassMustLieOnTheLink) {
  const auto e =
      expect_error(replace(kBase, "link_mass: 0.2", "link_mass: 0.2\n  com_offset: 0.15"));
  EXPECT_EQ(e.kind, Kind::kBadValue);
  EXPECT_EQ(e.key, "robot.com_offset");
  EXPECT_EQ(e.line, 5);
}

TEST(Config, RequiredKeysMissingAreNamed) {
  auto e = expect_error(replace(kBase, "  links: 4\n", ""));
  EXPECT_EQ(e.kind, Kind::kMissing);
  EXPECT_EQ(e.key, "robot.links");
  EXPECT_EQ(e.line, 2);  // the robot mapping starts on its first key

  e = expect_error("robot: {links: 2, link_length: 0.1, link_mass: 0.1}\n");
  EXPECT_EQ(e.kind, Kind::kMissing);
  EXPECT_EQ(e.key, "gait");

  e = expect_error("");
  EXPECT_EQ(e.kind, Kind::kMissing);
}

// A value derived from what the user wrote is refused under the key the user wrote: the default
// inertia m l^2 / 12 of a 1e300 m link overflows, and the error names robot.link_length.
TEST(Config, ADerivedValueErrorNamesTheSourceKey) {
  auto e = expect_error(replace(kBase, "  link_length: 0.1\n", "  link_length: 1e300\n"));
  EXPECT_EQ(e.kind, Kind::kBadValue);
  EXPECT_EQ(e.key, "robot.link_length") << e.describe();
  EXPECT_EQ(e.line, 3);
  EXPECT_EQ(e.describe().find("inertia["), std::string::npos) << e.describe();

  e = expect_error(
      replace(kBase, "  link_length: 0.1\n", "  link_length: [0.1, 1e300, 0.1, 0.1]\n"));
  EXPECT_EQ(e.key, "robot.link_length[1]") << e.describe();

  e = expect_error(replace(kBase, "  link_mass: 0.2\n", "  link_mass: 1e308\n"),
                   {"robot.link_length=1"});
  EXPECT_EQ(e.key, "robot.link_mass") << e.describe();

  // Through --set the error still names the key and the override that supplied it.
  e = expect_error(kBase, {"robot.link_length=1e300"});
  EXPECT_EQ(e.key, "robot.link_length") << e.describe();
  EXPECT_EQ(e.override_text, "robot.link_length=1e300");

  // An inertia the user gives is not derived: no overflow check stands in its way.
  const auto ok = parse_config(
      replace(kBase, "  link_mass: 0.2\n", "  link_mass: 0.2\n  inertia: 0.001\n"), "test.yaml");
  EXPECT_TRUE(ok.has_value()) << ok.error().describe();
}

// robot and gait are required; every other section may be left out, takes the schema's
// defaults and is listed in defaulted_sections (the firmware logs that list at start-up).
TEST(Config, AMissingSectionIsAnErrorOrADefaultListedForTheLog) {
  const std::pair<const char*, const char*> required[] = {
      {"robot", "robot:\n  links: 4\n  link_length: 0.1\n  link_mass: 0.2\n"},
      {"gait", "gait:\n  alpha: 0.5\n  kn: 2.0\n"},
  };
  for (const auto& [name, section] : required) {
    const auto e = expect_error(replace(kBase, section, ""));
    EXPECT_EQ(e.kind, Kind::kMissing) << name;
    EXPECT_EQ(e.key, name) << e.describe();
  }

  const auto all = parse_config(kBase, "test.yaml");
  ASSERT_TRUE(all.has_value()) << all.error().describe();
  // kBase has robot, gait and servos: the other five optional sections are defaulted.
  EXPECT_EQ(all->defaulted_sections,
            (std::vector<std::string>{"contact", "limits", "bus", "loop", "sim"}));
  const snake3::config::Config defaults{};
  EXPECT_DOUBLE_EQ(all->contact.mu, defaults.contact.mu);
  EXPECT_DOUBLE_EQ(all->limits.max_torque_nm, defaults.limits.max_torque_nm);
  EXPECT_EQ(all->bus.baud_bps, defaults.bus.baud_bps);
  EXPECT_DOUBLE_EQ(all->loop.rate_hz, defaults.loop.rate_hz);
  EXPECT_EQ(all->sim.backend, defaults.sim.backend);

  // Each optional section, given (even with one key), is not listed; left empty, it is.
  for (const auto section : snake3::config::optional_sections()) {
    const std::string name(section);
    std::string text = kBase;
    if (name == "servos") {
      text = replace(text,
                     "servos:\n  - {id: 1, offset: 0, direction: 1}\n  - {id: 2, offset: 5, "
                     "direction: -1}\n  - {id: 3, offset: 0, direction: 1}\n",
                     "");
      const auto r = parse_config(text, "test.yaml");
      ASSERT_TRUE(r.has_value()) << r.error().describe();
      EXPECT_NE(std::find(r->defaulted_sections.begin(), r->defaulted_sections.end(), "servos"),
                r->defaulted_sections.end());
      ASSERT_EQ(r->servos.size(), 3U);  // IDs 1..n-1
      EXPECT_EQ(r->servos[2].id, 3);
      continue;
    }
    const std::string key = name == "contact"  ? "mu: 0.3"
                            : name == "limits" ? "torque_margin: 0.1"
                            : name == "bus"    ? "retries: 3"
                            : name == "loop"   ? "rate_hz: 50"
                                               : "seed: 4";
    const auto given = parse_config(text + name + ":\n  " + key + "\n", "test.yaml");
    ASSERT_TRUE(given.has_value()) << name << ": " << given.error().describe();
    EXPECT_EQ(std::find(given->defaulted_sections.begin(), given->defaulted_sections.end(), name),
              given->defaulted_sections.end())
        << name;
    const auto empty = parse_config(text + name + ":\n", "test.yaml");
    ASSERT_TRUE(empty.has_value()) << name << ": " << empty.error().describe();
    EXPECT_NE(std::find(empty->defaulted_sections.begin(), empty->defaulted_sections.end(), name),
              empty->defaulted_sections.end())
        << name;
  }
}

TEST(Config, ADuplicateKeyIsAnError) {
  const auto e = expect_error(replace(kBase, "  kn: 2.0\n", "  kn: 2.0\n  kn: 1.0\n"));
  EXPECT_EQ(e.kind, Kind::kDuplicateKey);
  EXPECT_EQ(e.key, "gait.kn");
  EXPECT_EQ(e.line, 8);
  EXPECT_NE(e.message.find("line 7"), std::string::npos) << e.message;
}

TEST(Config, BrokenYamlGivesItsLine) {
  const auto e = expect_error(replace(kBase, "  kn: 2.0\n", "  kn: [2.0\n"));
  EXPECT_EQ(e.kind, Kind::kSyntax);
  EXPECT_GT(e.line, 6);
  EXPECT_EQ(e.describe().rfind("test.yaml:", 0), 0U) << e.describe();
}

TEST(Config, AMissingFileIsAnIoError) {
  const auto r = snake3::config::load_config("/nonexistent/robot.yaml");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, Kind::kIo);
  EXPECT_EQ(r.error().describe().rfind("/nonexistent/robot.yaml: ", 0), 0U);
}

TEST(ConfigOverrides, SetReplacesAValueBeforeValidation) {
  const auto r = parse_config(kBase, "t.yaml",
                              std::vector<std::string>{"gait.alpha=0.3", "loop.rate_hz=50",
                                                       "servos.1.id=7", "robot.name=test bed"});
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  EXPECT_DOUBLE_EQ(r->gait.alpha_rad, 0.3);
  EXPECT_DOUBLE_EQ(r->loop.rate_hz, 50.0);  // a section the file did not have
  EXPECT_EQ(r->servos[1].id, 7);
  EXPECT_EQ(r->robot.name, "test bed");
}

TEST(ConfigOverrides, TheLastSetWinsAndListsCanBeGiven) {
  const auto r = parse_config(
      kBase, "t.yaml",
      std::vector<std::string>{"gait.kn=1", "gait.kn=1.5", "robot.link_length=[0.1,0.2,0.1,0.2]"});
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  EXPECT_DOUBLE_EQ(r->gait.kn, 1.5);
  EXPECT_DOUBLE_EQ(r->robot.link_length_m[1], 0.2);
  EXPECT_NEAR(r->gait.body_length_m, 0.6, 1e-12);
}

TEST(ConfigOverrides, ABadValueNamesTheSetAndTheKey) {
  auto e = expect_error(kBase, {"gait.alpha=abc"});
  EXPECT_EQ(e.kind, Kind::kWrongType);
  EXPECT_EQ(e.describe(), "--set gait.alpha=abc: gait.alpha: expected a number, got 'abc'");

  e = expect_error(kBase, {"loop.rate_hz=0"});
  EXPECT_EQ(e.kind, Kind::kBadValue);
  EXPECT_EQ(e.override_text, "loop.rate_hz=0");
  EXPECT_EQ(e.key, "loop.rate_hz");

  e = expect_error(kBase, {"servos.2.id=1"});
  EXPECT_EQ(e.key, "servos[2].id");
  EXPECT_EQ(e.override_text, "servos.2.id=1");
  EXPECT_NE(e.message.find("already used"), std::string::npos);
}

TEST(ConfigOverrides, AnUnknownKeyInASetIsSpelledOut) {
  const auto e = expect_error(kBase, {"gait.alpah=0.4"});
  EXPECT_EQ(e.kind, Kind::kUnknownKey);
  EXPECT_EQ(e.describe(),
            "--set gait.alpah=0.4: gait.alpah: unknown key (did you mean 'gait.alpha'?)");
}

TEST(ConfigOverrides, ChangingTheLinkCountChecksTheServoList) {
  const auto e = expect_error(kBase, {"robot.links=5"});
  EXPECT_EQ(e.key, "servos");
  EXPECT_EQ(e.line, 9);  // the servo list in the file is what no longer fits
  EXPECT_NE(e.message.find("need links - 1 = 4"), std::string::npos) << e.message;
}

TEST(ConfigOverrides, MalformedSetsAreRefused) {
  for (const std::string bad : {"gait.alpha", "=3", "gait..alpha=1", "robot.links.x=1",
                                "servos.9.id=1", "servos.x.id=1", "gait.alpha=[1"}) {
    const auto e = expect_error(kBase, {bad});
    EXPECT_EQ(e.kind, Kind::kOverride) << bad << ": " << e.describe();
    EXPECT_EQ(e.override_text, bad);
  }
}

}  // namespace

namespace {

// loop.max_stall_s: at least two loop periods, at most 10 s; by default 0.1 s, or three periods
// when the rate is low enough that 0.1 s would be less.
TEST(Config, MaxStallIsAtLeastTwoPeriodsAndDefaultsToATenthOfASecond) {
  auto ok = parse_config(kBase, "test.yaml");
  ASSERT_TRUE(ok) << ok.error().describe();
  EXPECT_DOUBLE_EQ(ok->loop.max_stall_s, 0.1);
  ok = parse_config(kBase + std::string("loop:\n  rate_hz: 5\n"), "test.yaml");
  ASSERT_TRUE(ok) << ok.error().describe();
  EXPECT_DOUBLE_EQ(ok->loop.max_stall_s, 0.6);
  ok = parse_config(kBase + std::string("loop:\n  max_stall_s: 2.5\n"), "test.yaml");
  ASSERT_TRUE(ok) << ok.error().describe();
  EXPECT_DOUBLE_EQ(ok->loop.max_stall_s, 2.5);
  for (const char* bad : {"0.01", "0", "-1", "11"}) {
    const auto e = expect_error(kBase + std::string("loop:\n  max_stall_s: ") + bad + "\n");
    EXPECT_EQ(e.kind, Kind::kBadValue) << bad << ": " << e.describe();
    EXPECT_EQ(e.key, "loop.max_stall_s") << bad;
    EXPECT_NE(e.message.find("at least two loop periods"), std::string::npos) << e.message;
  }
  const auto e = expect_error(kBase, {"loop.max_stall_s=0.05", "loop.rate_hz=20"});
  EXPECT_EQ(e.key, "loop.max_stall_s") << e.describe();
}

}  // namespace
