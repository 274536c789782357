// A configuration that leaves out optional sections runs on the schema's defaults, and the
// start-up log says which sections those were, so a forgotten section is seen, not silently
// replaced. The real binary, on the in-process virtual bus.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "../support/subprocess.hpp"

namespace {

std::string write_temp(const std::string& text) {
  std::string path = "/tmp/snake3-config-log-XXXXXX.yaml";
  const int fd = mkstemps(path.data(), 5);
  if (fd < 0) return {};
  ::close(fd);
  std::ofstream(path) << text;
  return path;
}

TEST(ConfigLog, DefaultedSectionsAreNamedAtStartUp) {
  // robot and gait only (the shipped FUM Snake-3 figures); every other section defaulted.
  const std::string path = write_temp(
      "robot:\n  links: 9\n  link_length: 0.07444\n  link_mass: 0.15556\n"
      "gait:\n  alpha: 0.6\n  kn: 2.0\n  duration: 5.0\n");
  ASSERT_FALSE(path.empty());
  const auto r = snake3::test::run_program(SNAKE3_BIN, {"run", "--config", path, "--sim"});
  std::remove(path.c_str());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("no contact, limits, servos, bus, loop, sim section; using the schema's "
                       "defaults"),
            std::string::npos)
      << r.err;
}

TEST(ConfigLog, AFullConfigurationLogsNoDefaultedSection) {
  const auto r = snake3::test::run_program(
      SNAKE3_BIN, {"run", "--config", std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml",
                   "--sim", "--duration", "5"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("using the schema's defaults"), std::string::npos) << r.err;
}

}  // namespace
