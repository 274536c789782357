#pragma once
// A master written from the reference for the sim_bus tests: builds instruction bytes by hand
// and collects whole status packets from a hal::SerialPort, so the tests do not lean on the
// servo model's own encoder or on the driver.
#include <chrono>
#include <cstdint>
#include <vector>

#include "snake3/hal/clock.hpp"
#include "snake3/hal/serial_port.hpp"

namespace snake3::sim::test {

using Bytes = std::vector<std::uint8_t>;

inline Bytes packet(std::uint8_t id, std::uint8_t inst, const Bytes& params = {}) {
  Bytes b;
  b.reserve(params.size() + 6);
  b.push_back(0xFF);
  b.push_back(0xFF);
  b.push_back(id);
  b.push_back(static_cast<std::uint8_t>(params.size() + 2));
  b.push_back(inst);
  for (auto x : params) b.push_back(x);
  unsigned s = 0;
  for (std::size_t i = 2; i < b.size(); ++i) s += b[i];
  b.push_back(static_cast<std::uint8_t>(~s & 0xFFU));
  return b;
}

// Writes `out`, then reads until one status packet is complete (LEN + 4 bytes after FF FF) or
// `timeout` passes. Returns what arrived (possibly empty or partial).
inline Bytes transact(hal::SerialPort& port, hal::Clock& clock, const Bytes& out,
                      std::chrono::microseconds timeout = std::chrono::milliseconds(5)) {
  Bytes in;
  if (!out.empty() && !port.write(out)) return in;
  const hal::Nanos deadline = clock.now() + timeout;
  std::uint8_t buf[64];
  for (;;) {
    auto r = port.read(buf, deadline);
    if (!r || *r == 0) return in;
    in.insert(in.end(), buf, buf + *r);
    // Find a complete packet (skip anything before FF FF).
    for (std::size_t i = 0; i + 3 < in.size(); ++i) {
      if (in[i] == 0xFF && in[i + 1] == 0xFF && in[i + 2] != 0xFF) {
        if (in.size() >= i + 4U + in[i + 3]) {
          return Bytes(in.begin() + static_cast<std::ptrdiff_t>(i),
                       in.begin() + static_cast<std::ptrdiff_t>(i + 4U + in[i + 3]));
        }
        break;
      }
    }
  }
}

inline Bytes hex(const char* s) {
  Bytes b;
  unsigned v = 0;
  int digits = 0;
  for (const char* p = s; *p != 0; ++p) {
    const char c = *p;
    int d = -1;
    if (c >= '0' && c <= '9') d = c - '0';
    if (c >= 'A' && c <= 'F') d = c - 'A' + 10;
    if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
    if (d < 0) continue;
    v = v * 16U + static_cast<unsigned>(d);
    if (++digits == 2) {
      b.push_back(static_cast<std::uint8_t>(v));
      v = 0;
      digits = 0;
    }
  }
  return b;
}

}  // namespace snake3::sim::test
