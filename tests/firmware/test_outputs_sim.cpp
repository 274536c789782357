// Every output is checked before torque, every write checked after: a telemetry path that
// cannot be a regular file is exit 2 before the first byte on the bus (torque never on), and a
// write that fails during the run is a fault (exit 3, said so) with the summary's row count
// what reached the file, every row whole.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>

#include "sim_fixture.hpp"

namespace snake3::app {
namespace {

using namespace testing;  // sim_fixture.hpp

TEST(Outputs, ATelemetryPathThatIsNotARegularFileIsExit2BeforeAnyByteOnTheBus) {
  const auto target = temp_csv("outputs-target");
  const auto link = temp_csv("outputs-link");
  std::filesystem::remove(link);
  std::filesystem::create_symlink(target, link);
  for (const std::string& path :
       {std::string("/nonexistent-dir/t.csv"), std::filesystem::temp_directory_path().string(),
        std::string("/proc/x.csv"), std::string("/dev/full"), link}) {
    sim::VirtualBus vb(chain_1_to_8());
    int packets = 0;
    vb.chain().set_packet_observer([&](const sim::PacketEvent& e) {
      if (e.from_master) ++packets;
    });
    hal::NoDirectionPin pin;
    Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(5.0, path));
    EXPECT_EQ(robot.run(), 2) << path;
    EXPECT_EQ(packets, 0) << path;
    for (std::uint8_t id = 1; id <= 8; ++id) EXPECT_FALSE(vb.servo(id)->torque_on()) << path;
  }
  EXPECT_FALSE(std::filesystem::exists(target));
  std::filesystem::remove(link);
}

TEST(Outputs, AWriteErrorDuringTheRunIsExit3AndTheRowCountIsWhatReachedTheFile) {
  const auto csv = temp_csv("outputs-full");
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), sim_options(10.0, csv));
  // A file size limit stands for a full disk: about 1 s of rows fit.
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* const old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 60000;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const int rc = robot.run();
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(rc, 3);
  const auto& s = robot.summary();
  EXPECT_EQ(s.fault.kind, FaultKind::kTelemetry) << s.fault_text;
  EXPECT_NE(s.fault_text.find("telemetry: telemetry write failed: writing " + csv + " failed"),
            std::string::npos)
      << s.fault_text;
  // Stopped within a batch or two of the failure, long before the 10 s gait ended.
  EXPECT_LT(s.gait_time_s, 5.0);
  const auto c = read_csv(csv);
  EXPECT_GT(s.telemetry_rows, 10);
  EXPECT_LT(s.telemetry_rows, s.ticks);
  ASSERT_EQ(static_cast<std::int64_t>(c.rows.size()), s.telemetry_rows);
  for (const auto& row : c.rows) ASSERT_EQ(row.size(), c.header.size());
  // The policy held the robot where it was, torque on.
  ASSERT_EQ(s.final_state.size(), 8U);
  for (const auto& f : s.final_state) EXPECT_TRUE(f.torque_known && f.torque_on);
  std::filesystem::remove(csv);
}

}  // namespace
}  // namespace snake3::app
