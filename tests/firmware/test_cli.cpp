#include <gtest/gtest.h>

#include <array>

#include "src/cli.hpp"

namespace snake3::app {
namespace {

const std::vector<FlagSpec> kSpecs = {
    {"port", true, false, "PATH"}, {"set", true, true, "K=V"}, {"sim", false, false, ""}};

TEST(Cli, ParsesValuesInlineValuesBooleansAndRepeats) {
  std::array<std::string_view, 7> a = {"--port", "/dev/x", "--set=a=1", "--set",
                                       "b=2",    "--sim",  "-h"};
  auto r = parse_flags(a, kSpecs);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.flags.get("port"), "/dev/x");
  EXPECT_EQ(r.flags.all("set"), (std::vector<std::string>{"a=1", "b=2"}));
  EXPECT_TRUE(r.flags.has("sim"));
  EXPECT_TRUE(r.help);
}

TEST(Cli, RejectsUnknownMissingAndDuplicateFlags) {
  std::array<std::string_view, 1> unknown = {"--bogus"};
  EXPECT_EQ(parse_flags(unknown, kSpecs).error, "unknown flag --bogus");
  std::array<std::string_view, 1> missing = {"--port"};
  EXPECT_EQ(parse_flags(missing, kSpecs).error, "flag --port needs a value");
  std::array<std::string_view, 4> twice = {"--port", "a", "--port", "b"};
  EXPECT_EQ(parse_flags(twice, kSpecs).error, "flag --port given twice");
  std::array<std::string_view, 1> valued_bool = {"--sim=1"};
  EXPECT_EQ(parse_flags(valued_bool, kSpecs).error, "flag --sim takes no value");
  std::array<std::string_view, 1> stray = {"stray"};
  EXPECT_FALSE(parse_flags(stray, kSpecs).error.empty());
}

TEST(Cli, IdListsAcceptRangesAndRejectJunk) {
  EXPECT_EQ(parse_id_list("1-3,7,5-5", 0, 253), (std::vector<int>{1, 2, 3, 5, 7}));
  EXPECT_EQ(parse_id_list("8,1-2,2", 0, 253), (std::vector<int>{1, 2, 8}));
  EXPECT_FALSE(parse_id_list("", 0, 253));
  EXPECT_FALSE(parse_id_list("3-1", 0, 253));
  EXPECT_FALSE(parse_id_list("1,", 0, 253));
  EXPECT_FALSE(parse_id_list("254", 0, 253));
  EXPECT_FALSE(parse_id_list("a-b", 0, 253));
}

TEST(Cli, NumbersAreStrict) {
  EXPECT_EQ(parse_double("1.5"), 1.5);
  EXPECT_FALSE(parse_double("1.5x"));
  EXPECT_FALSE(parse_double("nan"));
  EXPECT_EQ(parse_int("-12"), -12);
  EXPECT_FALSE(parse_int("12.0"));
  EXPECT_FALSE(parse_int(""));
}

}  // namespace
}  // namespace snake3::app
