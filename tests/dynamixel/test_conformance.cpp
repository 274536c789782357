// Every vector of docs/protocol.md, byte for byte: the encoder, the parser,
// and the whole bus master over a port whose far end is a golden servo answering with the
// vectors' replies (label conformance).
#include <gtest/gtest.h>

#include "fake_port.hpp"
#include "snake3/conformance/report.hpp"
#include "snake3/conformance/vectors.hpp"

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

namespace snake3::conformance {
namespace {

// The report's two forms (conformance/report.hpp): a FAIL line carries the bytes both ways
// and the figures; the JSON escapes what RFC 8259 requires and keeps every field.
TEST(ConformanceReport, AFailLineShowsTheBytesAndTheFigures) {
  CheckResult r;
  r.name = "id 2: return delay kept (register 250)";
  r.outcome = Outcome::kFail;
  r.timing = true;
  r.detail = "reply latency 80 us, earlier than the 455 us allowed";
  r.sent = {0xFF, 0xFF, 0x02, 0x02, 0x01, 0xFA};
  r.received = {0xFF, 0xFF, 0x02, 0x02, 0x00, 0xFB};
  r.figures = {{"min", 80.0, "us"}, {"samples", 20.0, ""}};
  EXPECT_EQ(format_line(r),
            "FAIL  id 2: return delay kept (register 250): reply latency 80 us, earlier than the "
            "455 us allowed  sent [FF FF 02 02 01 FA] received [FF FF 02 02 00 FB]  (min 80 us, "
            "samples 20)");
  r.outcome = Outcome::kPass;
  r.detail = "reply latency 560 us (455..905 us allowed)";
  EXPECT_EQ(format_line(r),
            "PASS  id 2: return delay kept (register 250): reply latency 560 us (455..905 us "
            "allowed)");
}

TEST(ConformanceReport, JsonEscapesAndKeepsEveryField) {
  EXPECT_EQ(json_string("a\"b\\c\nd\te\x01"), "\"a\\\"b\\\\c\\nd\\te\\u0001\"");
  EXPECT_EQ(json_string("µs"), "\"µs\"");
  Report rep;
  rep.found = {1, 3};
  rep.baud = 1'000'000;
  CheckResult c;
  c.name = "broadcast READ: no reply";
  c.outcome = Outcome::kFail;
  c.detail = "a \"reply\"";
  c.sent = {0xFF, 0xFF, 0xFE, 0x04, 0x02, 0x2B, 0x01, 0xCF};
  c.received = {0xFF, 0xFF, 0x03, 0x03, 0x00, 0x20, 0xD9};
  c.figures = {{"latency", 12.5, "us"}};
  rep.checks.push_back(c);
  EXPECT_EQ(to_json(rep, "/dev/ttyUSB0"),
            "{\"port\":\"/dev/ttyUSB0\",\"baud\":1000000,\"found\":[1,3],\"host_wake_us\":0,"
            "\"summary\":{\"pass\":0,\"fail\":1,\"skip\":0},\"checks\":[\n"
            "{\"check\":\"broadcast READ: no reply\",\"outcome\":\"FAIL\",\"kind\":\"bytes\","
            "\"detail\":\"a \\\"reply\\\"\",\"sent\":\"FF FF FE 04 02 2B 01 CF\","
            "\"received\":\"FF FF 03 03 00 20 D9\",\"figures\":[{\"name\":\"latency\","
            "\"value\":12.500,\"unit\":\"us\"}]}\n]}\n");
}

}  // namespace
}  // namespace snake3::conformance
