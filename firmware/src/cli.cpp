#include "cli.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>

namespace snake3::app {

bool ParsedFlags::has(std::string_view name) const {
  return values_.find(name) != values_.end();
}

std::optional<std::string> ParsedFlags::get(std::string_view name) const {
  auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::vector<std::string> ParsedFlags::all(std::string_view name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

ParseOutcome parse_flags(Args args, const std::vector<FlagSpec>& specs, bool allow_positional) {
  ParseOutcome out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view a = args[i];
    if (a == "--help" || a == "-h") {
      out.help = true;
      continue;
    }
    if (a.size() < 3 || a.substr(0, 2) != "--") {
      if (allow_positional && !a.starts_with("-")) {
        out.flags.add_positional(std::string(a));
        continue;
      }
      out.error = "unexpected argument '" + std::string(a) + "'";
      return out;
    }
    std::string_view name = a.substr(2);
    std::optional<std::string> inline_value;
    if (auto eq = name.find('='); eq != std::string_view::npos) {
      inline_value = std::string(name.substr(eq + 1));
      name = name.substr(0, eq);
    }
    auto spec =
        std::find_if(specs.begin(), specs.end(), [&](const FlagSpec& s) { return s.name == name; });
    if (spec == specs.end()) {
      out.error = "unknown flag --" + std::string(name);
      return out;
    }
    if (!spec->repeatable && out.flags.has(name)) {
      out.error = "flag --" + std::string(name) + " given twice";
      return out;
    }
    if (!spec->takes_value) {
      if (inline_value) {
        out.error = "flag --" + std::string(name) + " takes no value";
        return out;
      }
      out.flags.add(name, "");
      continue;
    }
    if (inline_value) {
      out.flags.add(name, *inline_value);
      continue;
    }
    if (i + 1 >= args.size()) {
      out.error = "flag --" + std::string(name) + " needs a value";
      return out;
    }
    out.flags.add(name, std::string(args[++i]));
  }
  return out;
}

std::string usage_text(std::string_view cmd, std::string_view synopsis,
                       const std::vector<FlagSpec>& specs) {
  std::string s = "usage: snake3 " + std::string(cmd) + " " + std::string(synopsis) + "\n";
  if (!specs.empty()) s += "\n";
  for (const auto& f : specs) {
    std::string left = "  --" + std::string(f.name);
    s += left;
    s += std::string(left.size() < 18 ? 18 - left.size() : 1, ' ');
    s += std::string(f.help) + "\n";
  }
  s += "  --help            this text\n";
  return s;
}

std::optional<double> parse_double(std::string_view s) {
  if (s.empty()) return std::nullopt;
  std::string tmp(s);
  char* end = nullptr;
  const double v = std::strtod(tmp.c_str(), &end);
  if (end != tmp.c_str() + tmp.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<std::int64_t> parse_int(std::string_view s) {
  std::int64_t v = 0;
  const auto* first = s.data();
  const auto* last = s.data() + s.size();
  auto [p, ec] = std::from_chars(first, last, v);
  if (ec != std::errc{} || p != last || s.empty()) return std::nullopt;
  return v;
}

std::optional<std::vector<int>> parse_id_list(std::string_view s, int lo, int hi) {
  std::vector<int> ids;
  while (!s.empty()) {
    const auto comma = s.find(',');
    const std::string_view item = s.substr(0, comma);
    s = comma == std::string_view::npos ? std::string_view{} : s.substr(comma + 1);
    if (comma != std::string_view::npos && s.empty()) return std::nullopt;  // trailing comma
    const auto dash = item.find('-');
    auto a = parse_int(item.substr(0, dash));
    auto b = dash == std::string_view::npos ? a : parse_int(item.substr(dash + 1));
    if (!a || !b || *a > *b || *a < lo || *b > hi) return std::nullopt;
    for (auto v = *a; v <= *b; ++v) ids.push_back(static_cast<int>(v));
  }
  if (ids.empty()) return std::nullopt;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

}  // namespace snake3::app
