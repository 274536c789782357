// Every vector of docs/protocol.md, byte for byte: the encoder, the parser,
// and the whole bus master over a port whose far end is a golden servo answering with the
// vectors' replies (label conformance).
#include <gtest/gtest.h>

#include "conformance_suite.hpp"
#include "fake_port.hpp"

namespace snake3::conformance {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

TEST(Conformance, TheTableHoldsEveryVectorOfTheReference) {
  EXPECT_EQ(vectors().size(), 13U);
}

TEST(Conformance, EncoderProducesEveryInstructionByteForByte) {
  const auto failures = check_encoder();
  EXPECT_TRUE(failures.empty()) << join(failures);
}

TEST(Conformance, ParserDecodesEveryReply) {
  const auto failures = check_parser();
  EXPECT_TRUE(failures.empty()) << join(failures);
}

struct OverPort : ::testing::TestWithParam<bool> {};

TEST_P(OverPort, BusExchangesEveryVectorWithAGoldenServo) {
  testing::FakeClock clock;
  testing::ScriptedPort port(clock);
  port.echo = GetParam();
  port.responder = [](std::span<const std::uint8_t> w) {
    return testing::Script{testing::Chunk{golden_reply(w), std::chrono::microseconds{100}}};
  };
  RunOptions options;
  options.allow_motion = true;
  options.allow_eeprom = true;
  options.echo = GetParam();
  const auto report = run_on_port(port, clock, options);
  EXPECT_TRUE(report.failures.empty()) << join(report.failures);
  EXPECT_EQ(report.ran.size(), 12U);  // all but the status-only vector
}

TEST_P(OverPort, AServoThatAnswersWronglyFailsTheRun) {
  testing::FakeClock clock;
  testing::ScriptedPort port(clock);
  port.echo = GetParam();
  port.responder = [](std::span<const std::uint8_t> w) {
    auto r = golden_reply(w);
    if (!r.empty() && w[4] == 0x02) r = {0xFF, 0xFF, 0x01, 0x03, 0x00, 0x21, 0xDA};  // 33 degC
    return testing::Script{testing::Chunk{r, std::chrono::microseconds{100}}};
  };
  RunOptions options;
  options.echo = GetParam();
  const auto report = run_on_port(port, clock, options);
  ASSERT_EQ(report.failures.size(), 1U);
  EXPECT_NE(report.failures[0].find("temperature"), std::string::npos);
  // With exact values off (a real servo) the same reply passes: only the shape is checked.
  options.exact_values = false;
  EXPECT_TRUE(run_on_port(port, clock, options).failures.empty());
}

INSTANTIATE_TEST_SUITE_P(Echo, OverPort, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? "WithEcho" : "NoEcho";
                         });

}  // namespace
}  // namespace snake3::conformance
