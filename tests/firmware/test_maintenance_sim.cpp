// The maintenance commands' logic (maintenance.hpp) against the in-process virtual chain, under
// reply loss, with the chain itself inspected afterwards: set-id at 50 % loss never makes a
// duplicate ID and never reports success falsely; set-baud at 20 % loss ends with every servo at
// one rate or with a report that says where each one is, and --recover brings a split chain
// back to one rate. Also the line edit calibrate --write uses.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "cli/exit_codes.hpp"
#include "maintenance/maintenance.hpp"
#include "snake3/dxl/units.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/sim/control_table.hpp"
#include "snake3/sim/virtual_bus.hpp"

namespace snake3::app {
namespace {

struct Rig {
  sim::VirtualBus vb;
  hal::NoDirectionPin pin;
  dxl::Bus bus;
  explicit Rig(const sim::ChainConfig& c) : vb(c), bus(vb.port(), vb.clock(), pin, {}) {
    EXPECT_TRUE(vb.port().open("sim", c.bus_baud));
  }
  std::map<int, int> id_count() {
    std::map<int, int> n;
    for (const auto& s : vb.chain().servos()) ++n[s.id()];
    return n;
  }
  std::map<std::uint32_t, std::vector<int>> by_rate() {
    std::map<std::uint32_t, std::vector<int>> r;
    for (const auto& s : vb.chain().servos()) r[s.bps()].push_back(s.id());
    return r;
  }
};

sim::ChainConfig chain(double drop, std::uint64_t seed) {
  auto c = sim::ChainConfig::with_ids({1, 2, 3, 4, 5, 6, 7, 8});
  c.faults.drop_probability = drop;
  c.seed = seed;
  return c;
}

std::string text(const Outcome& o) {
  std::string s;
  for (const auto& l : o.lines) s += l + "\n";
  return s;
}

const std::vector<std::uint8_t> kIds = {1, 2, 3, 4, 5, 6, 7, 8};

TEST(MaintenanceSim, SetIdOntoAnIdInUseIsRefusedAtHalfLossAndNeverMakesADuplicate) {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    Rig rig(chain(0.5, seed));
    const Outcome o = set_servo_id(rig.bus, 1, 2);
    EXPECT_EQ(o.exit_code, kExitStartup) << "seed " << seed << "\n" << text(o);
    EXPECT_NE(text(o).find("ID 2 is already in use"), std::string::npos) << text(o);
    const auto n = rig.id_count();
    EXPECT_EQ(n.at(1), 1) << "seed " << seed;
    EXPECT_EQ(n.at(2), 1) << "seed " << seed;
  }
}

TEST(MaintenanceSim, SetIdAtHalfLossReportsSuccessOnlyWhenTheServoMoved) {
  int successes = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    Rig rig(chain(0.5, seed));
    const Outcome o = set_servo_id(rig.bus, 3, 9);
    const auto n = rig.id_count();
    for (const auto& [id, count] : n)
      EXPECT_EQ(count, 1) << "duplicate ID " << id << " seed " << seed;
    const bool moved = n.count(9) == 1 && n.count(3) == 0;
    EXPECT_EQ(o.exit_code == kExitOk, moved) << "seed " << seed << "\n" << text(o);
    if (o.exit_code == kExitOk) {
      ++successes;
      EXPECT_EQ(text(o), "servo 3 is now ID 9\n");
    } else {
      EXPECT_FALSE(o.lines.empty());
    }
  }
  // Repeated pings and idempotent retries make a half-deaf bus workable, not only safe.
  EXPECT_GE(successes, 36);
}

TEST(MaintenanceSim, SetIdOfAMissingServoWritesNothing) {
  Rig rig(chain(0.0, 1));
  const Outcome o = set_servo_id(rig.bus, 20, 21);
  EXPECT_EQ(o.exit_code, kExitStartup);
  EXPECT_NE(text(o).find("servo 20 does not answer"), std::string::npos) << text(o);
  EXPECT_EQ(rig.id_count().size(), 8U);
}

TEST(MaintenanceSim, SetBaudAtOneFifthLossEndsAtOneRateOrSaysWhereEachServoIs) {
  const auto reg = dxl::bps_to_baud_register(57'600);
  const std::uint32_t servo_bps = sim::baud_reg_to_bps(reg.value);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Rig rig(chain(0.2, seed));
    const Outcome o = set_chain_baud(rig.bus, rig.vb.port(), kIds, 1'000'000, 57'600, reg.value);
    const auto rates = rig.by_rate();
    if (o.exit_code == kExitOk) {
      ASSERT_EQ(rates.size(), 1U) << "seed " << seed;
      EXPECT_EQ(rates.begin()->first, servo_bps) << "seed " << seed;
      EXPECT_EQ(rates.begin()->second.size(), 8U);
    } else {
      EXPECT_EQ(o.exit_code, kExitFault) << text(o);
      EXPECT_NE(text(o).find("set-baud --recover --to 57600"), std::string::npos) << text(o);
      const Outcome r = recover_chain_baud(rig.bus, rig.vb.port(), kIds, dxl::kAxStandardBauds,
                                           57'600, reg.value);
      EXPECT_EQ(r.exit_code, kExitOk) << text(r);
      EXPECT_EQ(rig.by_rate().size(), 1U);
    }
  }
}

TEST(MaintenanceSim, ALockedServoSplitsTheChainTheReportSaysWhereAndRecoverJoinsItAgain) {
  auto c = chain(0.2, 7);
  c.servos[4].registers.push_back({sim::reg::kLock, 1});  // servo 5 refuses EEPROM writes
  Rig rig(c);
  const auto reg = dxl::bps_to_baud_register(57'600);
  const Outcome o = set_chain_baud(rig.bus, rig.vb.port(), kIds, 1'000'000, 57'600, reg.value);
  EXPECT_EQ(o.exit_code, kExitFault);
  const std::string t = text(o);
  EXPECT_NE(t.find("at 57600 bps (new): servo 1, 2, 3, 4, 6, 7, 8"), std::string::npos) << t;
  EXPECT_NE(t.find("at 1000000 bps (old): servo 5"), std::string::npos) << t;
  EXPECT_EQ(rig.by_rate().size(), 2U);
  // Servo 5 cannot move: bring the others back to its rate.
  const auto back = dxl::bps_to_baud_register(1'000'000);
  const Outcome r = recover_chain_baud(rig.bus, rig.vb.port(), kIds, dxl::kAxStandardBauds,
                                       1'000'000, back.value);
  EXPECT_EQ(r.exit_code, kExitOk) << text(r);
  const auto rates = rig.by_rate();
  ASSERT_EQ(rates.size(), 1U);
  EXPECT_EQ(rates.begin()->first, 1'000'000U);
  EXPECT_NE(text(r).find("servo 5 found at 1000000 bps"), std::string::npos) << text(r);
  EXPECT_NE(text(r).find("servo 1 found at 57600 bps"), std::string::npos) << text(r);
}

TEST(MaintenanceSim, RecoverNamesTheServosItCannotFind) {
  auto c = sim::ChainConfig::with_ids({1, 2});
  Rig rig(c);
  const std::vector<std::uint8_t> ids = {1, 2, 3};
  const auto reg = dxl::bps_to_baud_register(1'000'000);
  const Outcome r =
      recover_chain_baud(rig.bus, rig.vb.port(), ids, dxl::kAxStandardBauds, 1'000'000, reg.value);
  EXPECT_EQ(r.exit_code, kExitFault);
  EXPECT_NE(text(r).find("servo 3 not found at any rate"), std::string::npos) << text(r);
}

const std::vector<ServoOffset> kOffsets = {{1, 17}, {2, -4}};

TEST(ServoOffsets, FlowStyleEntriesChangeAndEveryCommentStays) {
  const std::string in =
      "# robot\nservos:   # joint 1 first\n  - {id: 1, offset: 0, direction: 1}  # head\n"
      "  - {id: 2, offset: 12, direction: -1}\nbus:\n  baud: 1000000 # offset: 3\n";
  const auto out = with_servo_offsets(in, kOffsets);
  ASSERT_TRUE(out) << out.error();
  EXPECT_EQ(*out,
            "# robot\nservos:   # joint 1 first\n  - {id: 1, offset: 17, direction: 1}  # head\n"
            "  - {id: 2, offset: -4, direction: -1}\nbus:\n  baud: 1000000 # offset: 3\n");
}

TEST(ServoOffsets, BlockStyleEntriesAndOrderAreKept) {
  const std::string in =
      "servos:\n- id: 2\n  direction: 1\n  offset: 5   # trimmed\n- id: 1\n  offset: 0\n"
      "loop:\n  rate_hz: 100\n";
  const auto out = with_servo_offsets(in, kOffsets);
  ASSERT_TRUE(out) << out.error();
  EXPECT_EQ(*out,
            "servos:\n- id: 2\n  direction: 1\n  offset: -4   # trimmed\n- id: 1\n  offset: 17\n"
            "loop:\n  rate_hz: 100\n");
}

TEST(ServoOffsets, AMissingEntryOrOffsetKeyIsAnErrorNamingTheId) {
  auto r = with_servo_offsets("servos:\n  - {id: 1, offset: 0}\n", kOffsets);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), "no servos entry with id: 2");
  r = with_servo_offsets("servos:\n  - {id: 1, offset: 0}\n  - {id: 2, direction: 1}\n", kOffsets);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), "the servos entry of id 2 has no offset: key");
  // An `id:` outside the servos list is not a servo.
  r = with_servo_offsets("robot:\n  id: 2\n  offset: 1\nservos:\n  - {id: 1, offset: 0}\n",
                         kOffsets);
  ASSERT_FALSE(r);
}

}  // namespace
}  // namespace snake3::app
