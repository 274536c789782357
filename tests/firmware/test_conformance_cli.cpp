// `snake3 conformance`, the real binary as a subprocess: on the in-process chain (`--sim`, clean
// and with each protocol-violation fault of --sim-chain), against dxl-sim on a pty (clean: exit
// 0; each fault: exit 3 naming the failing check), --destructive (an ID, a baud and the angle
// limits changed and restored, a RESET and every EEPROM value put back; on dxl-sim the tables
// read back afterwards, and a servo whose restore fails reported), the --json report, and the
// usage errors.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/pty_child.hpp"
#include "snake3/dxl/bus.hpp"
#include "snake3/hal/direction_pin.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_port.hpp"

namespace {

using namespace std::chrono_literals;
using namespace snake3_test;

std::string write_file(const std::string& name, const std::string& text) {
  const auto path = tmp(name);
  std::ofstream(path) << text;
  return path;
}

using Run = Outcome;

Run snake3(const std::vector<std::string>& args, std::chrono::milliseconds timeout = kRunTimeout) {
  return run_snake3(args, timeout);
}

// The report's lines of one outcome ("FAIL  ..."), each on its own line of stdout.
std::vector<std::string> lines(const std::string& out, const std::string& outcome) {
  std::vector<std::string> v;
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) {
    if (l.rfind(outcome + "  ", 0) == 0) v.push_back(l);
  }
  return v;
}

bool has_line(const std::string& out, const std::string& outcome, const std::string& part) {
  for (const auto& l : lines(out, outcome)) {
    if (l.find(part) != std::string::npos) return true;
  }
  return false;
}

// Every check a clean chain gets, by the part of its name the report must show.
const char* const kChecks[] = {
    "vector: ping ID 1",
    "broadcast READ: no reply",
    "broadcast PING: no reply",
    ": PING reply",
    "READ of the whole control table",
    "READs (36, 6)",
    "status return level 2",
    "RAM WRITE (LED)",
    "WRITE out of range refused",
    "bad checksum not executed",
    "unknown instruction 0x09",
    "return delay kept",
    "reply bytes back to back",
};

TEST(ConformanceSim, ACleanChainPassesEveryCheckExit0AndTheJsonSaysTheSame) {
  const auto json = tmp("clean.json");
  const auto r = snake3({"conformance", "--sim", "--ids", "1-8", "--json", json});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(lines(r.out, "FAIL").empty()) << r.out;
  for (const char* c : kChecks) EXPECT_TRUE(has_line(r.out, "PASS", c)) << c << "\n" << r.out;
  // Eight servos, each with its own lines.
  EXPECT_TRUE(has_line(r.out, "PASS", "id 8: return delay kept (register 250)")) << r.out;
  EXPECT_TRUE(has_line(r.out, "SKIP", "needs --destructive")) << r.out;

  const auto j = nlohmann::json::parse(slurp(json));
  std::filesystem::remove(json);
  EXPECT_EQ(j["port"], "sim:");
  EXPECT_EQ(j["baud"], 1000000);
  EXPECT_EQ(j["found"], (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(j["summary"]["fail"], 0);
  EXPECT_EQ(j["checks"].size(), lines(r.out, "PASS").size() + lines(r.out, "SKIP").size());
  bool timing_seen = false;
  for (const auto& c : j["checks"]) {
    ASSERT_TRUE(c.contains("check") && c.contains("outcome") && c.contains("sent") &&
                c.contains("received") && c.contains("figures"))
        << c.dump();
    if (c["kind"] == "timing") {
      timing_seen = true;
      EXPECT_EQ(c["figures"][0]["name"], "min");
      EXPECT_EQ(c["figures"][0]["unit"], "us");
    }
  }
  EXPECT_TRUE(timing_seen);
}

struct Fault {
  const char* yaml;   // the chain's faults section
  const char* check;  // the failing check's name (part)
};
const Fault kFaults[] = {
    {"  ignore_return_delay: [2]\n", "id 2: return delay kept"},
    {"  answer_broadcast: [3]\n", "broadcast READ: no reply"},
    {"  bad_checksum: [{id: 1, probability: 0.1}]\n",
     "id 1: 100 READs (36, 6), every reply well formed"},
};

TEST(ConformanceSim, EachProtocolViolationIsExit3NamingTheCheck) {
  for (const auto& f : kFaults) {
    const auto chain = write_file("chain.yaml", std::string("ids: 1-3\nfaults:\n") + f.yaml);
    const auto r = snake3({"conformance", "--sim", "--sim-chain", chain, "--ids", "1-3"});
    std::filesystem::remove(chain);
    EXPECT_EQ(r.code, 3) << f.yaml << r.out << r.err;
    EXPECT_TRUE(has_line(r.out, "FAIL", f.check)) << f.check << "\n" << r.out;
    // On FAIL the line shows the bytes both ways.
    for (const auto& l : lines(r.out, "FAIL")) {
      EXPECT_NE(l.find("sent [FF FF"), std::string::npos) << l;
      EXPECT_NE(l.find("received ["), std::string::npos) << l;
    }
  }
}

// TX/RX-tied wiring: every echo is read back and compared, and the checks judge what follows.
TEST(ConformanceSim, WithEchoEveryCheckPasses) {
  const auto r = snake3({"conformance", "--sim", "--ids", "1-2", "--echo"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(lines(r.out, "FAIL").empty()) << r.out;
  EXPECT_TRUE(has_line(r.out, "PASS", "id 2: return delay kept")) << r.out;
}

TEST(ConformanceSim, DestructiveChangesAnIdAndABaudAndRestoresThem) {
  const auto r = snake3({"conformance", "--sim", "--ids", "1-2", "--destructive"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  for (const char* id : {"id 1", "id 2"}) {
    EXPECT_TRUE(has_line(r.out, "PASS", std::string(id) + ": EEPROM WRITE of the ID, restored"))
        << r.out;
    EXPECT_TRUE(has_line(r.out, "PASS", std::string(id) + ": EEPROM WRITE of the baud, restored"))
        << r.out;
    EXPECT_TRUE(
        has_line(r.out, "PASS", std::string(id) + ": EEPROM WRITE of the angle limits, restored"))
        << r.out;
  }
  EXPECT_TRUE(has_line(r.out, "PASS", "id 1: RESET to factory settings, restored: found at ID 1"))
      << r.out;
  // Reset to ID 1, servo 2 would collide with servo 1: said, not done.
  EXPECT_TRUE(has_line(r.out, "SKIP", "id 2: RESET to factory settings, restored: ID 1 answers"))
      << r.out;
}

// Servos with EEPROM values of their own (not factory), at IDs 2 and 3 so that both can be reset.
const char* const kOwnSettings = R"(ids: 2-3
servos:
  - {id: 2, registers: {return_delay_time: 10, cw_angle_limit: 100, ccw_angle_limit: 900,
                        alarm_led: 4, max_torque: 800, highest_limit_temperature: 65}}
  - {id: 3, registers: {status_return_level: 1, alarm_shutdown: 32, present_position: 700}}
)";

TEST(ConformanceSim, DestructiveResetPutsBackEveryEepromValueAServoHad) {
  const auto chain = write_file("own.yaml", kOwnSettings);
  const auto r =
      snake3({"conformance", "--sim", "--sim-chain", chain, "--ids", "2-3", "--destructive"});
  std::filesystem::remove(chain);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  for (const char* id : {"id 2", "id 3"}) {
    EXPECT_TRUE(has_line(r.out, "PASS", std::string(id) + ": RESET to factory settings, restored"))
        << r.out;
    EXPECT_TRUE(
        has_line(r.out, "PASS", std::string(id) + ": EEPROM WRITE of the angle limits, restored"))
        << r.out;
  }
}

// A worn EEPROM cell: the restore after RESET cannot put register 5 back, and the line says so.
TEST(ConformanceSim, AServoRestoredWronglyIsReportedExactly) {
  const auto chain = write_file(
      "worn.yaml", std::string(kOwnSettings) + "faults:\n  worn_eeprom: [{id: 2, address: 5}]\n");
  const auto r =
      snake3({"conformance", "--sim", "--sim-chain", chain, "--ids", "2-3", "--destructive"});
  std::filesystem::remove(chain);
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_TRUE(has_line(r.out, "FAIL",
                       "id 2: RESET to factory settings, restored: NOT RESTORED: register 5 "
                       "(Return Delay Time) reads 250, was 10"))
      << r.out;
  EXPECT_EQ(lines(r.out, "FAIL").size(), 1U) << r.out;  // nothing else
  EXPECT_TRUE(has_line(r.out, "PASS", "id 3: RESET to factory settings, restored")) << r.out;
}

TEST(ConformanceCli, UsageErrorsAreExit2AndNoServoIsExit5) {
  const auto help = snake3({"conformance", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("usage: snake3 conformance"), std::string::npos) << help.out;
  for (const char* flag : {"--port", "--baud", "--ids", "--id", "--echo", "--json", "--destructive",
                           "--sim", "--sim-chain"}) {
    EXPECT_NE(help.out.find(flag), std::string::npos) << flag;
  }
  EXPECT_EQ(snake3({"conformance"}).code, 2);  // neither --sim nor --port
  EXPECT_EQ(snake3({"conformance", "--sim", "--ids", "1-2", "--id", "3"}).code, 2);
  EXPECT_EQ(snake3({"conformance", "--sim", "--ids", "9-x"}).code, 2);
  EXPECT_EQ(snake3({"conformance", "--sim", "--id", "254"}).code, 2);
  const auto nojson = snake3({"conformance", "--sim", "--json", "/nonexistent/dir/r.json"});
  EXPECT_EQ(nojson.code, 2);
  EXPECT_NE(nojson.err.find("/nonexistent/dir/r.json"), std::string::npos) << nojson.err;
  EXPECT_EQ(snake3({"conformance", "--port", "/dev/null"}).code, 5);  // not a terminal
  const auto none = snake3({"conformance", "--sim", "--ids", "100-101"});
  EXPECT_EQ(none.code, 5) << none.out << none.err;
  EXPECT_NE(none.err.find("no servo answered"), std::string::npos) << none.err;
}

// dxl-sim keeps the return delay only with --wire-timing (its default answers at once).
std::vector<std::string> sim_flags(std::vector<std::string> more) {
  std::vector<std::string> f{"--ids", "1-3", "--wire-timing"};
  f.insert(f.end(), more.begin(), more.end());
  return f;
}

TEST(ConformancePty, DxlSimPassesEveryCheckExit0) {
  DxlSim sim(sim_flags({}), "dxl-clean");
  ASSERT_FALSE(sim.pty.empty());
  const auto r = snake3({"conformance", "--port", sim.pty, "--ids", "1-3"});
  // A timing figure may be left unjudged on a loaded host ("host too slow to judge": a SKIP
  // that says so); nothing may fail.
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(lines(r.out, "FAIL").empty()) << r.out;
  for (const char* c : {"vector: ping ID 1", "broadcast READ: no reply", "id 3: PING reply",
                        "id 3: 100 READs", "id 3: packet with a bad checksum not executed"}) {
    EXPECT_TRUE(has_line(r.out, "PASS", c)) << c << "\n" << r.out;
  }
  for (const auto& l : lines(r.out, "SKIP")) {
    if (l.find("needs --destructive") == std::string::npos) {
      EXPECT_NE(l.find("host too slow to judge"), std::string::npos) << l;
    }
  }
}

TEST(ConformancePty, EachDxlSimFaultIsExit3NamingTheCheck) {
  for (const auto& f : kFaults) {
    const auto chain = write_file("pty-chain.yaml", std::string("ids: 1-3\nfaults:\n") + f.yaml);
    DxlSim sim(sim_flags({"--config", chain}), "dxl-fault");
    ASSERT_FALSE(sim.pty.empty());
    const auto r = snake3({"conformance", "--port", sim.pty, "--ids", "1-3"});
    std::filesystem::remove(chain);
    EXPECT_EQ(r.code, 3) << f.yaml << r.out << r.err;
    EXPECT_TRUE(has_line(r.out, "FAIL", f.check)) << f.check << "\n" << r.out;
  }
}

// Every servo's control table, read over the pty with the driver (20 ms margins: a loaded
// host's pty); a servo that does not answer is missing from the map.
std::map<int, std::vector<std::uint8_t>> tables(const std::string& pty, int lo, int hi) {
  std::map<int, std::vector<std::uint8_t>> out;
  snake3::hal::LinuxClock clock;
  snake3::hal::TtyPort port;
  snake3::hal::NoDirectionPin pin;
  if (!port.open(pty, 1'000'000)) return out;
  snake3::dxl::BusOptions o;
  o.reply_margin = 20ms;
  snake3::dxl::Bus bus(port, clock, pin, o);
  for (int id = lo; id <= hi; ++id) {
    std::vector<std::uint8_t> t(50);
    if (bus.read(static_cast<std::uint8_t>(id), 0, t)) out[id] = t;
  }
  return out;
}

// The registers a run may change and must put back: EEPROM (ID .. Alarm Shutdown), Torque
// Enable, LED, Goal Position.
std::vector<std::uint8_t> restorable(const std::vector<std::uint8_t>& t) {
  std::vector<std::uint8_t> v;
  for (const int a : {3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14, 15, 16, 17, 18, 24, 25, 30, 31}) {
    v.push_back(t.at(static_cast<std::size_t>(a)));
  }
  return v;
}

TEST(ConformancePty, DestructiveResetOnDxlSimLeavesEveryTableAsFound) {
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) {
    // The baud checks move the chain to 500 000 bps and back: qemu-user passes no rate change
    // to the host's pty, so dxl-sim never follows (the --sim tests run the same checks).
    GTEST_SKIP() << "qemu-user: no baud change reaches the pty";
  }
  const auto chain = write_file("pty-own.yaml", kOwnSettings);
  DxlSim sim({"--config", chain, "--wire-timing", "--follow-line-rate"}, "dxl-own");
  ASSERT_FALSE(sim.pty.empty());
  const auto before = tables(sim.pty, 1, 3);
  ASSERT_EQ(before.size(), 2U);
  const auto r = snake3({"conformance", "--port", sim.pty, "--ids", "2-3", "--destructive"});
  EXPECT_TRUE(lines(r.out, "FAIL").empty()) << r.out << r.err;
  for (const char* id : {"id 2", "id 3"}) {
    for (const char* c :
         {": EEPROM WRITE of the ID, restored", ": EEPROM WRITE of the baud, restored",
          ": EEPROM WRITE of the angle limits, restored",
          ": RESET to factory settings, restored"}) {
      EXPECT_TRUE(has_line(r.out, "PASS", std::string(id) + c)) << id << c << "\n" << r.out;
    }
  }
  const auto after = tables(sim.pty, 1, 3);
  std::filesystem::remove(chain);
  ASSERT_EQ(after.size(), 2U) << "a servo left at another ID (1?) or rate";
  for (const auto& [id, t] : before) {
    ASSERT_TRUE(after.count(id)) << id;
    EXPECT_EQ(restorable(after.at(id)), restorable(t)) << "id " << id;
  }
}

TEST(ConformancePty, AServoRestoredWronglyOnDxlSimIsReported) {
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) {
    // The baud checks move the chain to 500 000 bps and back: qemu-user passes no rate change
    // to the host's pty, so dxl-sim never follows (the --sim tests run the same checks).
    GTEST_SKIP() << "qemu-user: no baud change reaches the pty";
  }
  const auto chain =
      write_file("pty-worn.yaml",
                 std::string(kOwnSettings) + "faults:\n  worn_eeprom: [{id: 3, address: 18}]\n");
  DxlSim sim({"--config", chain, "--wire-timing", "--follow-line-rate"}, "dxl-worn");
  ASSERT_FALSE(sim.pty.empty());
  const auto r = snake3({"conformance", "--port", sim.pty, "--ids", "2-3", "--destructive"});
  std::filesystem::remove(chain);
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_TRUE(has_line(r.out, "FAIL",
                       "id 3: RESET to factory settings, restored: NOT RESTORED: register 18 "
                       "(Alarm Shutdown) reads 36, was 32"))
      << r.out;
}

TEST(ConformancePty, DestructiveOnDxlSimChangesAnIdAndABaudAndLeavesTheChainAsFound) {
  if (std::getenv("SNAKE3_UNDER_QEMU") != nullptr) {
    // The baud checks move the chain to 500 000 bps and back: qemu-user passes no rate change
    // to the host's pty, so dxl-sim never follows (the --sim tests run the same checks).
    GTEST_SKIP() << "qemu-user: no baud change reaches the pty";
  }
  DxlSim sim(sim_flags({"--follow-line-rate"}), "dxl-destructive");
  ASSERT_FALSE(sim.pty.empty());
  const auto r = snake3({"conformance", "--port", sim.pty, "--ids", "1-3", "--destructive"});
  EXPECT_TRUE(lines(r.out, "FAIL").empty()) << r.out << r.err;
  for (const char* id : {"id 1", "id 2", "id 3"}) {
    EXPECT_TRUE(has_line(r.out, "PASS", std::string(id) + ": EEPROM WRITE of the ID, restored"))
        << r.out;
    EXPECT_TRUE(has_line(r.out, "PASS", std::string(id) + ": EEPROM WRITE of the baud, restored"))
        << r.out;
  }
  // Read back from outside: the same three IDs answer at 1 Mbps, and the spare ID does not.
  const auto scan =
      snake3({"scan", "--port", sim.pty, "--ids", "1-3,250-253", "--margin-us", "20000"});
  ASSERT_EQ(scan.code, 0) << scan.err;
  EXPECT_EQ(scan.out,
            "id 1 model 12 firmware 24\nid 2 model 12 firmware 24\nid 3 model 12 "
            "firmware 24\n");
}

}  // namespace
