#include "snake3/conformance/report.hpp"

#include <cmath>
#include <cstdio>

namespace snake3::conformance {

std::string_view to_string(Outcome o) {
  switch (o) {
    case Outcome::kPass:
      return "PASS";
    case Outcome::kFail:
      return "FAIL";
    case Outcome::kSkip:
      return "SKIP";
  }
  return "?";
}

std::size_t Report::count(Outcome o) const {
  std::size_t n = 0;
  for (const auto& c : checks) n += c.outcome == o ? 1U : 0U;
  return n;
}

std::string hex(std::span<const std::uint8_t> bytes) {
  std::string s;
  s.reserve(bytes.size() * 3);
  for (auto b : bytes) {
    char buf[4];
    std::snprintf(buf, sizeof buf, "%02X ", b);
    s += buf;
  }
  if (!s.empty()) s.pop_back();
  return s;
}

namespace {

std::string number(double v) {
  char buf[32];
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else if (std::isfinite(v)) {
    std::snprintf(buf, sizeof buf, "%.3f", v);
  } else {
    return "null";  // JSON has no NaN or infinity
  }
  return buf;
}

std::string figures_text(const CheckResult& r) {
  std::string s;
  for (const auto& f : r.figures) {
    if (!s.empty()) s += ", ";
    s += f.name + " " + number(f.value) + (f.unit.empty() ? "" : " " + f.unit);
  }
  return s;
}

}  // namespace

std::string format_line(const CheckResult& r) {
  std::string s(to_string(r.outcome));
  s += "  " + r.name;
  if (!r.detail.empty()) s += ": " + r.detail;
  if (r.outcome == Outcome::kFail) {
    s += "  sent [" + hex(r.sent) + "] received [" + hex(r.received) + "]";
  }
  // A PASS line's detail carries its figure; the rest are in the JSON report.
  if (const auto f = figures_text(r); !f.empty() && r.outcome != Outcome::kPass) {
    s += "  (" + f + ")";
  }
  return s;
}

std::string json_string(std::string_view in) {
  std::string s = "\"";
  for (char ch : in) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        s += "\\\"";
        break;
      case '\\':
        s += "\\\\";
        break;
      case '\n':
        s += "\\n";
        break;
      case '\r':
        s += "\\r";
        break;
      case '\t':
        s += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04X", c);
          s += buf;
        } else {
          s += ch;  // UTF-8 (the names' "µs") passes through as it is
        }
    }
  }
  return s + "\"";
}

std::string to_json(const Report& report, std::string_view port) {
  std::string s = "{\"port\":" + json_string(port) + ",\"baud\":" + std::to_string(report.baud);
  s += ",\"found\":[";
  for (std::size_t i = 0; i < report.found.size(); ++i) {
    s += (i ? "," : "") + std::to_string(report.found[i]);
  }
  s += "],\"host_wake_us\":" + number(static_cast<double>(report.host_wake.count()) / 1000.0);
  s += ",\"summary\":{\"pass\":" + std::to_string(report.count(Outcome::kPass)) +
       ",\"fail\":" + std::to_string(report.count(Outcome::kFail)) +
       ",\"skip\":" + std::to_string(report.count(Outcome::kSkip)) + "}";
  if (!report.port_error.empty()) s += ",\"port_error\":" + json_string(report.port_error);
  s += ",\"checks\":[";
  for (std::size_t i = 0; i < report.checks.size(); ++i) {
    const auto& c = report.checks[i];
    s += i ? ",\n" : "\n";
    s += "{\"check\":" + json_string(c.name) + ",\"outcome\":" + json_string(to_string(c.outcome)) +
         ",\"kind\":" + json_string(c.timing ? "timing" : "bytes") +
         ",\"detail\":" + json_string(c.detail) + ",\"sent\":" + json_string(hex(c.sent)) +
         ",\"received\":" + json_string(hex(c.received)) + ",\"figures\":[";
    for (std::size_t k = 0; k < c.figures.size(); ++k) {
      const auto& f = c.figures[k];
      s += (k ? "," : "") + std::string("{\"name\":") + json_string(f.name) +
           ",\"value\":" + number(f.value) + ",\"unit\":" + json_string(f.unit) + "}";
    }
    s += "]}";
  }
  return s + "\n]}\n";
}

}  // namespace snake3::conformance
