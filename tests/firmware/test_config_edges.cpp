// Configuration inputs that are not what they seem: numbers no real snake has (refused naming
// the key, with the line), a --set that names no key (blamed on the --set, not the file),
// a robot name that is not printable UTF-8 or too long, and files that are not a configuration
// at all (/dev/zero, a FIFO, a directory, a file over 1 MiB) refused before they are read.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../support/temp_files.hpp"
#include "config_errors.hpp"
#include "snake3/config/config.hpp"
#include "snake3/config/gait_params.hpp"
#include "snake3/core/input_file.hpp"

namespace {

using namespace snake3::config::testing;  // config_errors.hpp
using snake3_test::tmp;

constexpr const char* kBase =
    "robot:\n"                                 // 1
    "  name: test bed\n"                       // 2
    "  links: 4\n"                             // 3
    "  link_length: 0.1\n"                     // 4
    "  link_mass: 0.2\n"                       // 5
    "gait:\n"                                  // 6
    "  alpha: 0.5\n"                           // 7
    "  kn: 2.0\n"                              // 8
    "servos:\n"                                // 9
    "  - {id: 1, offset: 0, direction: 1}\n"   // 10
    "  - {id: 2, offset: 5, direction: -1}\n"  // 11
    "  - {id: 3, offset: 0, direction: 1}\n";  // 12

std::string shipped() {
  return std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml";
}

// Every gait and robot number outside a real snake's range: refused under its own key.
TEST(ConfigRanges, AbsurdNumbersAreRefusedNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"gait.kn=1e20", "gait.kn"},
      {"gait.kn=1e300", "gait.kn"},
      {"gait.kn=1e6", "gait.kn"},
      {"gait.kn=2.5", "gait.kn"},  // 4 links: at most 2 waves
      {"gait.kn=0.1", "gait.kn"},
      {"gait.alpha=2.0", "gait.alpha"},
      {"gait.wave_speed=5", "gait.wave_speed"},
      {"gait.wave_speed=-1e-9", "gait.wave_speed"},
      {"gait.ramp=0.001", "gait.ramp"},
      {"gait.ramp=100", "gait.ramp"},  // with duration 0 the ramp fits, but no snake ramps 100 s
      {"gait.duration=1e12", "gait.duration"},
      {"gait.body_length=40", "gait.body_length"},
      {"robot.link_length=20", "robot.link_length"},
      {"robot.link_length=0.0001", "robot.link_length"},
      {"robot.link_mass=1e6", "robot.link_mass"},
      {"robot.inertia=5", "robot.inertia"},
      {"robot.width=30", "robot.width"},
      {"robot.height=0.0001", "robot.height"},
  };
  for (const auto& [set, key] : cases) {
    std::vector<std::string> sets{set};
    if (set.rfind("gait.ramp=100", 0) == 0) sets.push_back("gait.duration=0");
    const auto e = expect_error(kBase, sets);
    EXPECT_EQ(e.key, key) << set << ": " << e.describe();
    EXPECT_EQ(e.kind, Kind::kBadValue) << set;
    EXPECT_EQ(e.override_text, set) << e.describe();
    EXPECT_NE(e.message.find("must be in"), std::string::npos) << e.describe();
  }
  // In the file: the line of the key.
  const auto e =
      expect_error(std::string(kBase).replace(std::string(kBase).find("kn: 2.0"), 7, "kn: 1e20"));
  EXPECT_EQ(e.key, "gait.kn");
  EXPECT_EQ(e.line, 8);
  EXPECT_EQ(e.describe().rfind("test.yaml:8: gait.kn: the number of waves must be in 0.5..2", 0),
            0U)
      << e.describe();
}

TEST(ConfigRanges, TheShippedConfigurationsAreWithinTheRanges) {
  for (const auto& f :
       std::filesystem::directory_iterator(std::string(SNAKE3_SOURCE_DIR) + "/configs")) {
    if (f.path().extension() != ".yaml") continue;
    const auto r = snake3::config::load_config(f.path().string());
    ASSERT_TRUE(r.has_value()) << r.error().describe();
    EXPECT_TRUE(snake3::config::to_gait(*r).has_value()) << f.path();
  }
}

// --set text naming no key of the schema: the message names the --set and its text.
TEST(ConfigOverrides, AnUnknownKeyIsBlamedOnTheSetNotTheFile) {
  for (const char* text : {"unknown.key=1", "servos[0].id=5", "gait.bogus=1", "robot.links.x=1"}) {
    const std::string set = text;
    const auto e = expect_error(kBase, {set});
    EXPECT_EQ(e.override_text, set) << e.describe();
    EXPECT_TRUE(e.file.empty()) << e.describe();
    EXPECT_EQ(e.describe().rfind("--set " + set + ": ", 0), 0U) << e.describe();
  }
  const auto e = expect_error(kBase, {"servos[0].id=5"});
  EXPECT_NE(e.message.find("servos.0.<key>"), std::string::npos) << e.message;
}

// robot.name reaches the logs, the plan report and the console's JSON.
TEST(ConfigText, TheRobotNameMustBePrintableUtf8OfBoundedLength) {
  const std::string base(kBase);
  const auto with_name = [&](const std::string& name) {
    std::string t = base;
    t.replace(t.find("test bed"), 8, name);
    return t;
  };
  // Raw bytes FF FE, an overlong '/', a UTF-16 surrogate, a control character (a YAML escape),
  // 65 characters.
  for (const std::string& bad :
       {std::string("ab\xFF\xFE"), std::string("a\xC0\xAF"), std::string("a\xED\xA0\x80"),
        std::string("\"a\\x01b\""), std::string(65, 'x')}) {
    const auto e = expect_error(with_name(bad));
    EXPECT_EQ(e.key, "robot.name") << e.describe();
    EXPECT_EQ(e.line, 2) << e.describe();
  }
  // UTF-8 of any script, up to 64 characters (not bytes).
  EXPECT_TRUE(parse_config(with_name("Змея-3 蛇"), "test.yaml").has_value());
  std::string sixty_four;
  for (int i = 0; i < 64; ++i) sixty_four += "é";
  EXPECT_TRUE(parse_config(with_name(sixty_four), "test.yaml").has_value());
  // A message quoting bytes from the file is printable itself.
  const auto e = expect_error(base + "\"\\xFF\": 1\n");
  for (const char c : e.describe()) EXPECT_NE(static_cast<unsigned char>(c), 0xFF);
  EXPECT_EQ(snake3::config::printable("a\xFF\n"), "a\\xFF\\x0A");
}

// Not a configuration file at all: refused at once, before a byte is read.
TEST(ConfigFiles, DevicesFifosDirectoriesAndHugeFilesAreRefusedAtOnce) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string fifo = tmp("fifo.yaml");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string big = tmp("big.yaml");
  {
    std::ofstream f(big);
    std::ifstream in(shipped());
    f << in.rdbuf() << "\nbulk:\n";
    const std::string line = "  - 0123456789012345678901234567890123456789012345678901234567\n";
    for (std::size_t n = 0; n < 15'000'000 / line.size(); ++n) f << line;
  }
  for (const std::string& path : {std::string("/dev/zero"), std::string("/dev/urandom"), fifo, big,
                                  std::filesystem::temp_directory_path().string()}) {
    const auto r = snake3::config::load_config(path);
    ASSERT_FALSE(r.has_value()) << path;
    EXPECT_EQ(r.error().kind, Kind::kIo) << path;
    const std::string d = r.error().describe();
    EXPECT_TRUE(d.find("not a regular file") != std::string::npos ||
                d.find("larger than the 1048576") != std::string::npos)
        << d;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  std::filesystem::remove(fifo);
  std::filesystem::remove(big);
  // At the cap exactly is still read; one byte more is not.
  const std::string edge = tmp("edge.txt");
  std::ofstream(edge) << std::string(snake3::kMaxInputFileBytes, 'x');
  EXPECT_TRUE(snake3::read_input_file(edge).has_value());
  std::ofstream(edge, std::ios::app) << 'x';
  EXPECT_FALSE(snake3::read_input_file(edge).has_value());
  std::filesystem::remove(edge);
}

}  // namespace
