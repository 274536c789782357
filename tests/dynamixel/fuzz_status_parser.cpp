// libFuzzer target for the status parser: any bytes, cut into pieces by the input itself, must
// never crash, read out of bounds or trip UBSan, and must give exactly the packets a plain
// reference scan of the rules finds (same IDs, error bytes, parameters, checksum errors and
// pending state), in every chunking, as a whole feed does.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "snake3/dxl/status_parser.hpp"

namespace {

using namespace snake3::dxl;

// A packet as seen: ID, error byte, parameters.
using Seen = std::vector<std::uint8_t>;

Seen seen_of(const StatusPacket& p) {
  if (p.id > kMaxId || p.param_count > kMaxStatusParams) std::abort();
  Seen s{p.id, p.error.raw};
  s.insert(s.end(), p.params().begin(), p.params().end());
  return s;
}

// The rules as the parser's header comment states them: a candidate at FF FF is taken when it
// is whole and valid; a rejected one moves the search on by one byte; a valid start still
// incomplete at the end stays pending.
struct Reference {
  std::vector<Seen> packets;
  std::uint64_t checksum_errors = 0;
  bool pending = false;
};

Reference scan(std::span<const std::uint8_t> s) {
  Reference r;
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t left = s.size() - i;
    const std::uint8_t* c = s.data() + i;
    if (c[0] != kHeaderByte) {
      ++i;
      continue;
    }
    if (left < 2 || (c[1] == kHeaderByte && left < 3) ||
        (c[1] == kHeaderByte && c[2] <= kMaxId && left < 4)) {
      r.pending = true;
      break;
    }
    if (c[1] != kHeaderByte || c[2] > kMaxId || c[3] < 2 || c[3] > kMaxStatusParams + 2) {
      ++i;
      continue;
    }
    const std::size_t total = std::size_t{c[3]} + 4;
    if (left < total) {
      r.pending = true;
      break;
    }
    unsigned sum = 0;
    for (std::size_t k = 2; k + 1 < total; ++k) sum += c[k];
    if (static_cast<std::uint8_t>(~sum) != c[total - 1]) {
      ++r.checksum_errors;
      ++i;
      continue;
    }
    Seen p{c[2], c[4]};
    p.insert(p.end(), c + 5, c + total - 1);
    r.packets.push_back(p);
    i += total;
  }
  return r;
}

void expect_reference(const StatusParser& parser, const std::vector<Seen>& got,
                      const Reference& want) {
  if (got != want.packets) std::abort();
  if (parser.stats().packets != want.packets.size()) std::abort();
  if (parser.stats().checksum_errors != want.checksum_errors) std::abort();
  if (parser.in_packet() != want.pending) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  // The first byte picks the piece sizes: a fixed size (1..16), or (high bit set) sizes 1..16
  // drawn from the second byte's seed, so the same stream is tried in many chunkings.
  const std::uint8_t how = data[0];
  std::uint32_t seed = data[1];
  const std::span<const std::uint8_t> stream(data + 2, size - 2);
  const Reference want = scan(stream);

  StatusParser parser;
  std::vector<Seen> got;
  for (std::size_t off = 0; off < stream.size();) {
    std::size_t piece = 1U + how % 16U;
    if ((how & 0x80U) != 0) {
      seed = seed * 1664525U + 1013904223U;
      piece = 1U + (seed >> 24U) % 16U;
    }
    piece = std::min(piece, stream.size() - off);
    // Each piece in its own buffer of exactly its size, so a read past it is caught.
    const std::vector<std::uint8_t> chunk(
        stream.begin() + static_cast<std::ptrdiff_t>(off),
        stream.begin() + static_cast<std::ptrdiff_t>(off + piece));
    parser.feed(chunk, [&](const StatusPacket& p) { got.push_back(seen_of(p)); });
    off += piece;
  }
  expect_reference(parser, got, want);

  // Fed again whole, the same bytes give the same packets.
  StatusParser whole;
  std::vector<Seen> got_whole;
  whole.feed(stream, [&](const StatusPacket& p) { got_whole.push_back(seen_of(p)); });
  expect_reference(whole, got_whole, want);
  return 0;
}
