#pragma once
// Shared by the configuration tests: the error a configuration text must be refused with, and
// the names they all use.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "snake3/config/config.hpp"

namespace snake3::config::testing {

// What every configuration test names (`using namespace snake3::config::testing;`).
using config::ConfigError;
using config::parse_config;
using Kind = ConfigError::Kind;

// parse_config's error for `text` (as "test.yaml") with `overrides`; a failure of the test, and
// an empty error, when the text is accepted.
inline ConfigError expect_error(const std::string& text, std::vector<std::string> overrides = {}) {
  const auto r = parse_config(text, "test.yaml", overrides);
  EXPECT_FALSE(r.has_value()) << "accepted:\n" << text;
  if (r.has_value()) return {};
  return r.error();
}

}  // namespace snake3::config::testing
