// The telemetry CSV writer: header, row format, empty feedback fields, every row whole, and the
// flush on close and on destruction.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run/telemetry.hpp"

namespace snake3::app {
namespace {

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::string> v;
  for (std::string l; std::getline(f, l);) v.push_back(l);
  return v;
}

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() /
          (std::string(name) + "-" + std::to_string(::getpid()) + ".csv"))
      .string();
}

TEST(Telemetry, HeaderNamesEveryJointColumnInOrder) {
  EXPECT_EQ(TelemetryWriter::header(2),
            "t,goal1,goal2,pos1,pos2,speed1,speed2,load1,load2,err1,err2,tick_us,late_us");
}

TEST(Telemetry, RowsCarryValuesAndLeaveUnreadServosEmpty) {
  const auto path = temp_path("telemetry-rows");
  std::string err;
  auto w = TelemetryWriter::open(path, 2, true, err);
  ASSERT_TRUE(w) << err;
  TelemetryRow r;
  r.t_s = 0.01;
  r.goal_rad = {0.5, -0.25};
  r.pos_rad = {0.49, 0};
  r.speed_radps = {1.5, 0};
  r.load_nm = {-0.3, 0};
  r.err = {36, 0};
  r.have_feedback = {true, false};
  r.tick_us = 2300.04;
  r.late_us = 12;
  w->append(r);
  EXPECT_TRUE(w->close());
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 2U);
  EXPECT_EQ(lines[1], "0.0100,0.5,-0.25,0.49,,1.5,,-0.3,,36,,2300.0,12.0");
  std::filesystem::remove(path);
}

TEST(Telemetry, ExtraColumnsComeAfterEveryOtherColumn) {
  EXPECT_EQ(TelemetryWriter::header(1, {"com_x_m", "com_z_m"}),
            "t,goal1,pos1,speed1,load1,err1,tick_us,late_us,com_x_m,com_z_m");
  const auto path = temp_path("telemetry-extra");
  std::string err;
  auto w = TelemetryWriter::open(path, 1, true, err, {"com_x_m", "com_z_m"});
  ASSERT_TRUE(w) << err;
  TelemetryRow r;
  r.t_s = 1.5;
  r.goal_rad = {0.125};
  r.have_feedback = {false};
  r.tick_us = 100;
  r.extra = {0.31415926, 0.02875};
  w->append(r);
  EXPECT_TRUE(w->close());
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 2U);
  EXPECT_EQ(lines[0], TelemetryWriter::header(1, {"com_x_m", "com_z_m"}));
  EXPECT_EQ(lines[1], "1.5000,0.125,,,,,100.0,0.0,0.3141593,0.02875");
  std::filesystem::remove(path);
}

TEST(Telemetry, BadExtraColumnsAreRefused) {
  const auto path = temp_path("telemetry-extra-bad");
  std::string err;
  EXPECT_FALSE(TelemetryWriter::open(path, 1, true, err, {"a", "b", "c", "d", "e"}));
  EXPECT_NE(err.find("extra columns"), std::string::npos) << err;
  err.clear();
  EXPECT_FALSE(TelemetryWriter::open(path, 1, true, err, {"a,b"}));
  EXPECT_NE(err.find("a,b"), std::string::npos) << err;
  std::filesystem::remove(path);
}

TEST(Telemetry, ManyChunksOfRowsAllArriveWholeAndInOrderOnDestruction) {
  const auto path = temp_path("telemetry-many");
  constexpr int kRows = 20000;  // several 64 KiB chunks through the writer thread
  {
    std::string err;
    auto w = TelemetryWriter::open(path, 8, true, err);
    ASSERT_TRUE(w) << err;
    TelemetryRow r;
    r.have_feedback.fill(true);
    for (int i = 0; i < kRows; ++i) {
      r.t_s = i * 0.01;
      r.goal_rad.fill(0.123456789 * i);
      w->append(r);
    }
    EXPECT_EQ(w->rows_appended(), kRows);
    EXPECT_EQ(w->rows_dropped(), 0);
  }  // destructor flushes
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kRows) + 1);
  const std::size_t fields = 1 + 8 * 5 + 2;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    ASSERT_EQ(static_cast<std::size_t>(std::count(lines[i].begin(), lines[i].end(), ',')) + 1,
              fields)
        << "row " << i;
    std::istringstream s(lines[i]);
    double t = 0;
    s >> t;
    ASSERT_NEAR(t, static_cast<double>(i - 1) * 0.01, 1e-6);
  }
  std::filesystem::remove(path);
}

TEST(Telemetry, AnUnwritablePathIsAnErrorNamingIt) {
  std::string err;
  auto w = TelemetryWriter::open("/nonexistent-dir/x.csv", 8, true, err);
  EXPECT_FALSE(w);
  EXPECT_NE(err.find("/nonexistent-dir/x.csv"), std::string::npos);
}

TEST(Telemetry, ASymbolicLinkIsRefusedAndItsTargetLeftAlone) {
  const auto target = temp_path("telemetry-target");
  const auto link = temp_path("telemetry-link");
  { std::ofstream(target) << "keep me\n"; }
  std::filesystem::remove(link);
  std::filesystem::create_symlink(target, link);
  std::string err;
  EXPECT_FALSE(TelemetryWriter::open(link, 8, true, err));
  EXPECT_NE(err.find("symbolic link"), std::string::npos) << err;
  EXPECT_EQ(lines_of(target), std::vector<std::string>{"keep me"});
  std::filesystem::remove(link);
  std::filesystem::remove(target);
}

TEST(Telemetry, ADirectoryADeviceAndAFifoAreRefusedWithoutHanging) {
  const auto fifo = temp_path("telemetry-fifo");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& p : {std::filesystem::temp_directory_path().string(),
                               std::string("/dev/null"), std::string("/dev/full"), fifo}) {
    std::string err;
    EXPECT_FALSE(TelemetryWriter::open(p, 8, true, err)) << p;
    EXPECT_NE(err.find(p), std::string::npos) << err;
  }
  std::filesystem::remove(fifo);
}

TEST(Telemetry, TheFileIsCreatedWithMode0644) {
  const auto path = temp_path("telemetry-mode");
  std::filesystem::remove(path);
  const mode_t old = ::umask(0);
  std::string err;
  auto w = TelemetryWriter::open(path, 1, true, err);
  ::umask(old);
  ASSERT_TRUE(w) << err;
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0644U);
  w.reset();
  std::filesystem::remove(path);
}

TEST(Telemetry, ABatchReachesTheFileWholeBeforeClose) {
  const auto path = temp_path("telemetry-batch");
  std::string err;
  auto w = TelemetryWriter::open(path, 8, false, err);
  ASSERT_TRUE(w) << err;
  TelemetryRow r;
  r.have_feedback.fill(true);
  for (int i = 0; i < 7; ++i) {
    r.t_s = i * 0.01;
    w->append(r);
  }
  w->flush_batch();
  // The writer thread writes it: wait (bounded) for the 7 rows, never a part of one.
  for (int i = 0; i < 200 && w->rows_written() < 7; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(w->rows_written(), 7);
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 8U);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    EXPECT_EQ(std::count(lines[i].begin(), lines[i].end(), ','), 8 * 5 + 2) << i;
  }
  w.reset();
  std::filesystem::remove(path);
}

TEST(Telemetry, AFailedWriteIsLatchedAndOnlyWholeRowsReachTheFile) {
  // A file size limit is a full disk for this process: write(2) fails with EFBIG.
  const auto path = temp_path("telemetry-full");
  std::string err;
  auto w = TelemetryWriter::open(path, 8, true, err);
  ASSERT_TRUE(w) << err;
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* const old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 20000;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  TelemetryRow r;
  r.have_feedback.fill(true);
  for (int i = 0; i < 2000; ++i) {
    r.t_s = i * 0.01;
    r.goal_rad.fill(0.123456789 * i);
    w->append(r);
    if (i % 10 == 9) w->flush_batch();
  }
  EXPECT_FALSE(w->close());
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(w->failed());
  EXPECT_EQ(w->write_errno(), EFBIG);
  const auto lines = lines_of(path);
  EXPECT_LT(w->rows_written(), 2000);
  EXPECT_GT(w->rows_written(), 0);
  // Every row counted is in the file, whole; nothing after the first failed write.
  ASSERT_EQ(static_cast<std::int64_t>(lines.size()), w->rows_written() + 1);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    ASSERT_EQ(std::count(lines[i].begin(), lines[i].end(), ','), 8 * 5 + 2) << i;
  }
  std::filesystem::remove(path);
}

// A second writer of the same file (another run) is refused while the first holds it, naming
// the holder's PID; the first run's rows are untouched. Once it is closed the file is free.
TEST(Telemetry, ASecondRunOnTheSameFileIsRefusedNamingTheHolder) {
  const std::string path = temp_path("telemetry-two");
  std::string err;
  auto first = TelemetryWriter::open(path, 2, true, err);
  ASSERT_TRUE(first) << err;
  TelemetryRow row;
  row.t_s = 1.5;
  first->append(row);
  first->flush_batch();
  std::string err2;
  auto second = TelemetryWriter::open(path, 2, true, err2);
  EXPECT_FALSE(second);
  EXPECT_NE(err2.find("being written by another run (PID " + std::to_string(::getpid()) + ")"),
            std::string::npos)
      << err2;
  ASSERT_TRUE(first->close());
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 2U);  // the header and the first run's row, not truncated
  EXPECT_EQ(lines[1].rfind("1.5", 0), 0U) << lines[1];
  first.reset();
  auto third = TelemetryWriter::open(path, 2, true, err2);
  EXPECT_TRUE(third) << err2;
  third.reset();
  std::filesystem::remove(path);
}

// An input of the run (by device and inode: the file, a hard link to it) is never truncated.
TEST(Telemetry, AnInputOfTheRunIsRefusedAndLeftAsItWas) {
  const std::string input = temp_path("telemetry-input");
  const std::string hard = temp_path("telemetry-input-hard");
  std::ofstream(input) << "robot: {}\n";
  std::filesystem::remove(hard);
  std::filesystem::create_hard_link(input, hard);
  const std::vector<TelemetryInput> inputs{{"the configuration (--config)", input}};
  for (const std::string& path : {input, hard}) {
    std::string err;
    EXPECT_FALSE(TelemetryWriter::open(path, 2, true, err, {}, inputs)) << path;
    EXPECT_NE(err.find("is the configuration (--config) " + input), std::string::npos) << err;
    EXPECT_EQ(lines_of(input), std::vector<std::string>{"robot: {}"});
  }
  // Another file is fine, and an input that does not exist is no obstacle.
  const std::string other = temp_path("telemetry-other");
  std::string err;
  EXPECT_TRUE(TelemetryWriter::open(
      other, 2, true, err, {}, {{"the configuration (--config)", input}, {"x", "/nonexistent"}}))
      << err;
  for (const auto& p : {input, hard, other}) std::filesystem::remove(p);
}

}  // namespace
}  // namespace snake3::app
