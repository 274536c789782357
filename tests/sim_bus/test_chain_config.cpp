// ChainConfig and its YAML form: IDs, initial registers, faults; errors name file, line, key.
#include <gtest/gtest.h>

#include "snake3/sim/chain.hpp"
#include "snake3/sim/chain_config.hpp"

namespace snake3::sim {
namespace {

using namespace std::chrono_literals;

struct BadCase {
  const char* yaml;
  const char* expect;  // substring of the message
};

TEST(ParseIds, ListsAndRanges) {
  EXPECT_EQ(parse_ids("1-8"), (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(parse_ids("5,1,3-4,3"), (std::vector<int>{1, 3, 4, 5}));
  EXPECT_FALSE(parse_ids(""));
  EXPECT_FALSE(parse_ids("8-1"));
  EXPECT_FALSE(parse_ids("1,x"));
  EXPECT_FALSE(parse_ids("254"));
}

TEST(ChainYaml, AFullDescription) {
  auto c = parse_chain_config(R"(
seed: 7
bus_baud: 57600
echo: true
wire_timing: false
ids: 1-3
defaults: {return_delay_time: 0, status_return_level: 1}
servos:
  - {id: 2, registers: {present_position: 300, baud_rate: 34}}
  - {id: 9}
faults:
  drop: 0.01
  corrupt: 0.001
  corrupt_replies: 0.02
  delay_us: 150
  silent: [{id: 3, at: 2.5}]
  stuck: [{id: 1, at: 1}]
  alarm: [{id: 2, kind: overload, at: 0.5}]
  vanish_at: 10
)",
                              "chain.yaml");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->seed, 7U);
  EXPECT_EQ(c->bus_baud, 57600U);
  EXPECT_TRUE(c->echo);
  EXPECT_FALSE(c->wire_timing);
  ASSERT_EQ(c->servos.size(), 4U);
  EXPECT_EQ(c->faults.reply_delay, 150us);
  EXPECT_EQ(c->faults.corrupt_reply_probability, 0.02);
  ASSERT_EQ(c->faults.silent.size(), 1U);
  EXPECT_EQ(c->faults.silent[0].at, 2500ms);
  ASSERT_EQ(c->faults.alarms.size(), 1U);
  EXPECT_EQ(c->faults.alarms[0].kind, AlarmKind::kOverload);
  EXPECT_EQ(c->faults.vanish_at, 10s);

  Chain chain(*c);
  ASSERT_NE(chain.find(2), nullptr);
  EXPECT_EQ(chain.find(2)->reg(reg::kPresentPosition), 300);
  EXPECT_EQ(chain.find(2)->reg(reg::kGoalPosition), 300);
  EXPECT_EQ(chain.find(2)->reg(reg::kBaudRate), 34);
  EXPECT_EQ(chain.find(2)->reg(reg::kReturnDelayTime), 0);  // defaults kept
  EXPECT_EQ(chain.find(9)->reg(reg::kReturnDelayTime), 0);
  EXPECT_EQ(chain.find(1)->reg(reg::kStatusReturnLevel), 1);
}

TEST(ChainYaml, TorqueOffAndBrownoutFaults) {
  auto c = parse_chain_config(R"(
ids: 1-8
faults:
  torque_off: [{id: 5, at: 3}, {id: 6, at: 4.5}]
  brownout: [{id: 7, at: 2.25}]
)",
                              "chain.yaml");
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->faults.torque_off.size(), 2U);
  EXPECT_EQ(c->faults.torque_off[0].id, 5);
  EXPECT_EQ(c->faults.torque_off[0].at, 3s);
  EXPECT_EQ(c->faults.torque_off[1].at, 4500ms);
  ASSERT_EQ(c->faults.brownout.size(), 1U);
  EXPECT_EQ(c->faults.brownout[0].id, 7);
  EXPECT_EQ(c->faults.brownout[0].at, 2250ms);

  auto bad = parse_chain_config("ids: 1\nfaults:\n  brownout: [{id: 1}]\n", "chain.yaml");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("faults.brownout[0]"), std::string::npos) << bad.error();
  auto typo = parse_chain_config("ids: 1\nfaults:\n  torque_of: []\n", "chain.yaml");
  ASSERT_FALSE(typo);
  EXPECT_NE(typo.error().find("torque_of"), std::string::npos) << typo.error();
}

TEST(ChainYaml, ProtocolViolationFaults) {
  auto c = parse_chain_config(R"(
ids: 1-4
faults:
  ignore_return_delay: [3]
  answer_broadcast: [2, 4]
  bad_checksum: [{id: 1, probability: 0.25}]
)",
                              "chain.yaml");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->faults.ignore_return_delay, (std::vector<std::uint8_t>{3}));
  EXPECT_EQ(c->faults.answer_broadcast, (std::vector<std::uint8_t>{2, 4}));
  ASSERT_EQ(c->faults.bad_checksum.size(), 1U);
  EXPECT_EQ(c->faults.bad_checksum[0].id, 1);
  EXPECT_DOUBLE_EQ(c->faults.bad_checksum[0].probability, 0.25);

  const BadCase bad[] = {
      {"ids: 1\nfaults:\n  ignore_return_delay: 3\n", "faults.ignore_return_delay: must be a list"},
      {"ids: 1\nfaults:\n  answer_broadcast: [300]\n", "faults.answer_broadcast[0]"},
      {"ids: 1\nfaults:\n  bad_checksum: [{id: 1}]\n", "needs id and probability"},
      {"ids: 1\nfaults:\n  bad_checksum: [{id: 1, probability: 2}]\n", "probability"},
  };
  for (const auto& bc : bad) {
    auto r = parse_chain_config(bc.yaml, "c.yaml");
    ASSERT_FALSE(r) << bc.yaml;
    EXPECT_NE(r.error().find(bc.expect), std::string::npos) << r.error();
  }
}

TEST(ChainYaml, AWornEepromCell) {
  auto c =
      parse_chain_config("ids: 1-2\nfaults:\n  worn_eeprom: [{id: 2, address: 5}]\n", "c.yaml");
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->faults.worn_eeprom.size(), 1U);
  EXPECT_EQ(c->faults.worn_eeprom[0].id, 2);
  EXPECT_EQ(c->faults.worn_eeprom[0].address, 5);
  const BadCase bad[] = {
      {"ids: 1\nfaults:\n  worn_eeprom: [{id: 1}]\n", "needs id and address"},
      {"ids: 1\nfaults:\n  worn_eeprom: [{id: 1, address: 25}]\n",
       "faults.worn_eeprom[0].address: must be the address of an EEPROM register"},
      {"ids: 1\nfaults:\n  worn_eeprom: [{id: 1, address: 10}]\n", "EEPROM register"},
      {"ids: 1\nfaults:\n  worn_eeprom: {id: 1, address: 5}\n", "must be a list"},
  };
  for (const auto& bc : bad) {
    auto r = parse_chain_config(bc.yaml, "c.yaml");
    ASSERT_FALSE(r) << bc.yaml;
    EXPECT_NE(r.error().find(bc.expect), std::string::npos) << r.error();
  }
}

TEST(ChainYaml, RegistersByAddressToo) {
  auto c = parse_chain_config("servos:\n  - {id: 1, registers: {5: 10}}\n", "x.yaml");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->servos[0].registers.front(), (std::pair<std::uint8_t, std::uint16_t>{5, 10}));
}

TEST(ChainYaml, ErrorsNameLineAndKey) {
  const BadCase cases[] = {
      {"ids: 1-2\nfaults:\n  drop: 1.5\n", "c.yaml:3: faults.drop: must be a probability"},
      {"ids: 1-2\nbogus: 1\n", "c.yaml:2: bogus: unknown key"},
      {"servos:\n  - {id: 1, registers: {goal_position: 2000}}\n", "goal_position: value out"},
      {"servos:\n  - {id: 1, registers: {nonsense: 1}}\n", "no such register"},
      {"ids: 300\n", "ids: expected a list"},
      {"ids: 1\nfaults:\n  alarm: [{id: 1, kind: fire, at: 1}]\n", "overload|overheat|voltage"},
      {"seed: 1\n", "the chain has no servo"},
      {"ids: [1, 2\n", "c.yaml:"},
  };
  for (const auto& bc : cases) {
    auto c = parse_chain_config(bc.yaml, "c.yaml");
    ASSERT_FALSE(c) << bc.yaml;
    EXPECT_NE(c.error().find(bc.expect), std::string::npos) << c.error();
  }
}

TEST(ChainYaml, MissingFile) {
  auto c = load_chain_config("/nonexistent/chain.yaml");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace snake3::sim
