// yaml-cpp-lite against yaml-cpp 0.7's behaviour as snake3 relies on it: the shapes of the
// project's configs, where each node starts (0-based marks), quoted vs plain tags, null forms,
// conversions, handle semantics of assignment/reset/lazy insertion, and errors with a line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "yaml-cpp/yaml.h"

namespace {

TEST(YamlLite, ReadsNestedBlockMapsSequencesAndFlowLists) {
  const YAML::Node root = YAML::Load(
      "# a config\n"
      "robot:\n"
      "  name: FUM Snake-3   # trailing comment\n"
      "  links: 9\n"
      "  link_length: [0.07, 0.08,\n"
      "                0.09]\n"
      "servos:\n"
      "  - {id: 1, offset: -3}\n"
      "  - id: 2\n"
      "    direction: -1\n"
      "faults:\n"
      "- silent\n"
      "-\n");
  ASSERT_TRUE(root.IsMap());
  EXPECT_EQ(root.size(), 3U);
  EXPECT_EQ(root["robot"]["name"].as<std::string>(), "FUM Snake-3");
  EXPECT_EQ(root["robot"]["links"].as<int>(), 9);
  ASSERT_TRUE(root["robot"]["link_length"].IsSequence());
  EXPECT_DOUBLE_EQ(root["robot"]["link_length"][2].as<double>(), 0.09);
  EXPECT_EQ(root["servos"].size(), 2U);
  EXPECT_EQ(root["servos"][0]["offset"].as<int>(), -3);
  EXPECT_EQ(root["servos"][1]["direction"].as<int>(), -1);
  ASSERT_TRUE(root["faults"].IsSequence());  // a sequence at its key's indentation
  EXPECT_EQ(root["faults"][0].Scalar(), "silent");
  EXPECT_TRUE(root["faults"][1].IsNull());
}

TEST(YamlLite, MarksAreZeroBasedLineAndColumnOfEachNode) {
  const YAML::Node root = YAML::Load("a: 1\nb:\n  c:   x\n  d: [1, 2]\n");
  EXPECT_EQ(root["a"].Mark().line, 0);
  EXPECT_EQ(root["a"].Mark().column, 3);
  EXPECT_EQ(root["b"]["c"].Mark().line, 2);
  EXPECT_EQ(root["b"]["c"].Mark().column, 7);
  EXPECT_EQ(root["b"]["d"][1].Mark().line, 3);
  EXPECT_EQ(root["b"]["d"][1].Mark().column, 9);
  for (auto it = root.begin(); it != root.end(); ++it) {
    EXPECT_EQ(it->first.Mark().column, 0);  // keys start their lines
  }
}

TEST(YamlLite, QuotedScalarsAreTaggedBangAndNullFormsAreNull) {
  const YAML::Node root = YAML::Load(
      "a: \"5\"\nb: 'it''s # not a comment'\nc: 5\nd: ~\ne: null\nf:\ng: \"tab\\tend\"\n");
  EXPECT_EQ(root["a"].Tag(), "!");
  EXPECT_EQ(root["a"].Scalar(), "5");
  EXPECT_EQ(root["b"].Scalar(), "it's # not a comment");
  EXPECT_EQ(root["c"].Tag(), "?");
  EXPECT_TRUE(root["d"].IsNull());
  EXPECT_TRUE(root["e"].IsNull());
  EXPECT_TRUE(root["f"].IsNull());
  EXPECT_TRUE(root["f"].IsDefined());
  EXPECT_EQ(root["g"].Scalar(), "tab\tend");
  EXPECT_FALSE(root["missing"].IsDefined());
  EXPECT_EQ(root["d"].as<std::string>(), "null");
}

TEST(YamlLite, ConversionsFollowYamlCpp) {
  const YAML::Node n = YAML::Load("[1.5, -2, 0x10, yes, Off, abc, 3 , .inf, 300]");
  EXPECT_DOUBLE_EQ(n[0].as<double>(), 1.5);
  EXPECT_EQ(n[1].as<int>(), -2);
  EXPECT_EQ(n[2].as<int>(), 16);
  EXPECT_TRUE(n[3].as<bool>());
  EXPECT_FALSE(n[4].as<bool>());
  EXPECT_THROW((void)n[5].as<int>(), YAML::BadConversion);
  EXPECT_THROW((void)n[1].as<unsigned>(), YAML::BadConversion);
  EXPECT_EQ(n[6].as<int>(), 3);
  EXPECT_TRUE(std::isinf(n[7].as<double>()));
  EXPECT_THROW((void)n[8].as<std::uint8_t>(), YAML::BadConversion);
  EXPECT_EQ(n[5].as<int>(7), 7);
  EXPECT_THROW((void)n[9].as<int>(), YAML::InvalidNode);
}

TEST(YamlLite, AssignmentWritesThroughTheHandleAndResetRebinds) {
  YAML::Node root = YAML::Load("robot:\n  links: 9\n");
  YAML::Node cur;
  cur.reset(root);
  const YAML::Node robot = cur["robot"];
  cur.reset(robot);
  cur["links"] = YAML::Load("12");  // writes into the tree
  EXPECT_EQ(root["robot"]["links"].as<int>(), 12);
  // A lazy key appears only once assigned.
  (void)cur["absent"];
  EXPECT_EQ(root["robot"].size(), 1U);
  if (!cur["gait"].IsDefined()) cur["gait"] = YAML::Node(YAML::NodeType::Map);
  EXPECT_TRUE(root["robot"]["gait"].IsMap());
  // A null section turned into a map in place.
  YAML::Node doc = YAML::Load("sim:\n");
  YAML::Node sim;
  sim.reset(doc["sim"]);
  sim = YAML::Node(YAML::NodeType::Map);
  sim["seed"] = YAML::Load("4");
  EXPECT_EQ(doc["sim"]["seed"].as<int>(), 4);
}

TEST(YamlLite, DuplicateKeysAreKeptForTheCallerToReport) {
  const YAML::Node root = YAML::Load("a: 1\nb: 2\na: 3\n");
  std::vector<std::string> keys;
  for (const auto& kv : root) keys.push_back(kv.first.as<std::string>());
  EXPECT_EQ(keys, (std::vector<std::string>{"a", "b", "a"}));
  EXPECT_EQ(root["a"].as<int>(), 1);
}

TEST(YamlLite, SyntaxErrorsAreParserExceptionsWithTheirLine) {
  const auto line_of = [](const std::string& text) {
    try {
      (void)YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      return e.mark.line;
    }
    return -1;
  };
  // The same lines as yaml-cpp 0.7 reports (checked against Debian's libyaml-cpp).
  EXPECT_EQ(line_of("a: 1\n  b: 2\n"), 1);  // bad indentation
  EXPECT_EQ(line_of("a: b: c\n"), 0);       // a map value inside a plain value
  EXPECT_EQ(line_of("a: 1\n\tb: 2\n"), 1);  // tab indentation
  EXPECT_EQ(line_of("a: 1\n# only a comment\n"), -1);
  // yaml-cpp names the end of the input (line 2) for an unclosed flow sequence; this names the
  // line that opened it.
  EXPECT_EQ(line_of("a: 1\nb: [1, 2\n"), 1);
}

TEST(YamlLite, WhatItDoesNotReadIsAnErrorNotAGuess) {
  // yaml-cpp reads these; the project's configs use none of them, so they are refused.
  EXPECT_THROW((void)YAML::Load("a: &x 1\nb: *x\n"), YAML::ParserException);
  EXPECT_THROW((void)YAML::Load("a: |\n  text\n"), YAML::ParserException);
  EXPECT_THROW((void)YAML::Load("a: one\n  two\n"), YAML::ParserException);
  EXPECT_THROW((void)YAML::Load("a: \"open\n"), YAML::ParserException);
}

TEST(YamlLite, DocumentsEmptyInputAndMarkers) {
  EXPECT_TRUE(YAML::Load("").IsNull());
  EXPECT_TRUE(YAML::Load("# nothing\n").IsNull());
  EXPECT_EQ(YAML::Load("---\na: 1\n...\nignored: [\n").size(), 1U);
  EXPECT_EQ(YAML::Load("--- 5\n").as<int>(), 5);
  EXPECT_EQ(YAML::Load("1e3").as<double>(), 1000.0);
}

}  // namespace
