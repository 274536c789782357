// The conformance suite against a real AX-12 chain (label hil): the same code as
// `snake3 conformance --port` (conformance/checks.hpp run_checks) and the reference vectors that
// change nothing. SNAKE3_HIL_PORT names the port (SNAKE3_HIL_BAUD its rate, default 1000000;
// SNAKE3_HIL_ECHO=1 for a TX/RX-tied adapter; SNAKE3_HIL_IDS the IDs, default 1-8). Safe:
// nothing moves, no EEPROM write. Skipped when SNAKE3_HIL_PORT is not set.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "snake3/conformance/checks.hpp"
#include "snake3/conformance/report.hpp"
#include "snake3/conformance/vectors.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_port.hpp"

namespace snake3::conformance {
namespace {

TEST(Hil, ConformanceOnARealChain) {
  const char* path = std::getenv("SNAKE3_HIL_PORT");
  if (path == nullptr || *path == '\0') GTEST_SKIP() << "SNAKE3_HIL_PORT not set";
  const char* baud_env = std::getenv("SNAKE3_HIL_BAUD");
  const char* echo_env = std::getenv("SNAKE3_HIL_ECHO");
  const char* ids_env = std::getenv("SNAKE3_HIL_IDS");
  const auto baud =
      baud_env != nullptr ? static_cast<std::uint32_t>(std::stoul(baud_env)) : 1'000'000U;
  Options options;
  options.echo = echo_env != nullptr && std::string(echo_env) == "1";
  const std::string ids = ids_env != nullptr ? ids_env : "1-8";
  const auto dash = ids.find('-');
  const int lo = std::stoi(ids.substr(0, dash));
  const int hi = dash == std::string::npos ? lo : std::stoi(ids.substr(dash + 1));
  for (int id = lo; id <= hi; ++id) options.ids.push_back(static_cast<std::uint8_t>(id));
  hal::LinuxClock clock;
  hal::TtyPort port;
  const auto opened = port.open(path, baud);
  ASSERT_TRUE(opened) << path << ": " << hal::to_string(opened.error());
  options.link_latency = port.info().extra_latency;
  const auto report = run_checks(port, clock, options);
  ASSERT_TRUE(report.port_error.empty()) << report.port_error;
  ASSERT_FALSE(report.found.empty()) << "no servo answered on " << path;
  std::string lines;
  for (const auto& c : report.checks) lines += format_line(c) + "\n";
  EXPECT_EQ(report.count(Outcome::kFail), 0U) << lines;
}

}  // namespace
}  // namespace snake3::conformance
