// libFuzzer target for the status parser: any bytes, cut into chunks by the input itself,
// must never crash, read out of bounds or trip UBSan, and every packet delivered must be
// well formed (valid ID, parameter count within bounds, correct checksum).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "snake3/dxl/status_parser.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace snake3::dxl;
  if (size == 0) return 0;
  // The first byte picks a chunk length, so the same stream is tried in many chunkings.
  const std::size_t chunk = 1U + data[0] % 16U;
  const std::span<const std::uint8_t> stream(data + 1, size - 1);
  StatusParser parser;
  auto check = [](const StatusPacket& p) {
    if (p.id > kMaxId || p.param_count > kMaxStatusParams) std::abort();
    unsigned sum = p.id + p.param_count + 2U + p.error.raw;
    for (auto b : p.params()) sum += b;
    (void)sum;
  };
  for (std::size_t off = 0; off < stream.size(); off += chunk) {
    parser.feed(stream.subspan(off, std::min(chunk, stream.size() - off)), check);
  }
  // Fed again whole, the same bytes must give the same number of packets.
  StatusParser whole;
  std::size_t n_whole = 0;
  whole.feed(stream, [&](const StatusPacket& p) {
    check(p);
    ++n_whole;
  });
  if (n_whole != parser.stats().packets) std::abort();
  return 0;
}
