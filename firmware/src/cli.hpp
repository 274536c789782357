#pragma once
// A small, strict flag parser shared by the subcommands: `--name value`, `--name=value`,
// boolean `--name`, repeatable flags (`--set k=v --set k2=v2`). Unknown flags and missing
// values are usage errors (exit 2) with a message naming the flag.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "command.hpp"

namespace snake3::app {

struct FlagSpec {
  std::string_view name;  // without the leading "--", e.g. "port"
  bool takes_value = true;
  bool repeatable = false;
  std::string_view help;  // e.g. "PATH  serial device"
};

class ParsedFlags {
 public:
  [[nodiscard]] bool has(std::string_view name) const;
  [[nodiscard]] std::optional<std::string> get(std::string_view name) const;  // last value
  [[nodiscard]] std::vector<std::string> all(std::string_view name) const;
  [[nodiscard]] const std::vector<std::string>& positional() const { return positional_; }

  void add(std::string_view name, std::string value) {
    values_[std::string(name)].push_back(std::move(value));
  }
  void add_positional(std::string v) { positional_.push_back(std::move(v)); }

 private:
  std::map<std::string, std::vector<std::string>, std::less<>> values_;
  std::vector<std::string> positional_;
};

struct ParseOutcome {
  ParsedFlags flags;
  bool help = false;  // --help / -h was given
  std::string error;  // non-empty: a usage error, already phrased for the user
};

// Parses `args` against `specs`. `--help`/`-h` is always accepted.
[[nodiscard]] ParseOutcome parse_flags(Args args, const std::vector<FlagSpec>& specs,
                                       bool allow_positional = false);

// Formats "usage: snake3 <cmd> <synopsis>\n\n<flag help lines>".
[[nodiscard]] std::string usage_text(std::string_view cmd, std::string_view synopsis,
                                     const std::vector<FlagSpec>& specs);

// Number parsing with a message naming the flag on failure.
[[nodiscard]] std::optional<double> parse_double(std::string_view s);
[[nodiscard]] std::optional<std::int64_t> parse_int(std::string_view s);

// "1-8", "1,3,5-7" -> sorted, unique IDs; empty optional on a malformed list or an ID outside
// [lo, hi].
[[nodiscard]] std::optional<std::vector<int>> parse_id_list(std::string_view s, int lo, int hi);

}  // namespace snake3::app
