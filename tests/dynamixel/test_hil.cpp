// The conformance run against a real AX-12 chain (label hil): SNAKE3_HIL_PORT names the port
// (SNAKE3_HIL_BAUD its rate, default 1000000; SNAKE3_HIL_ECHO=1 for a TX/RX-tied adapter).
// Only vectors that neither move a servo nor touch EEPROM run; ID 1 must be on the chain.
// Skipped when SNAKE3_HIL_PORT is not set.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "conformance_suite.hpp"
#include "snake3/hal/linux_clock.hpp"
#include "snake3/hal/tty_port.hpp"

namespace snake3::conformance {
namespace {

TEST(Hil, ConformanceOnARealChain) {
  const char* path = std::getenv("SNAKE3_HIL_PORT");
  if (path == nullptr || *path == '\0') GTEST_SKIP() << "SNAKE3_HIL_PORT not set";
  const char* baud_env = std::getenv("SNAKE3_HIL_BAUD");
  const char* echo_env = std::getenv("SNAKE3_HIL_ECHO");
  RunOptions options;
  options.baud =
      baud_env != nullptr ? static_cast<std::uint32_t>(std::stoul(baud_env)) : 1'000'000U;
  options.echo = echo_env != nullptr && std::string(echo_env) == "1";
  options.exact_values = false;  // a real servo is not at the manual's 32 degC
  hal::LinuxClock clock;
  hal::TtyPort port;
  const auto opened = port.open(path, options.baud);
  ASSERT_TRUE(opened) << path << ": " << hal::to_string(opened.error());
  const auto report = run_on_port(port, clock, options);
  std::string failures;
  for (const auto& f : report.failures) failures += f + "\n";
  EXPECT_TRUE(report.failures.empty()) << failures;
  EXPECT_FALSE(report.ran.empty());
}

}  // namespace
}  // namespace snake3::conformance
