#include "snake3/dxl/status_parser.hpp"

#include <algorithm>

namespace snake3::dxl {

StatusParser::Step StatusParser::step(std::uint8_t b) {
  buf_[len_++] = b;
  switch (len_) {
    case 1:  // first header byte
      if (b != kHeaderByte) {
        len_ = 0;
        ++stats_.garbage_bytes;
      }
      return Step::kMore;
    case 2:  // second header byte
      if (b != kHeaderByte) {
        ++stats_.garbage_bytes;
        return Step::kReject;
      }
      return Step::kMore;
    case 3:  // ID: 0..253; 0xFE (broadcast) never replies, 0xFF is a longer header run
      if (b > kMaxId) {
        ++stats_.bad_headers;
        return Step::kReject;
      }
      return Step::kMore;
    case 4:  // LEN = params + 2
      if (b < 2 || b > kMaxStatusParams + 2) {
        ++stats_.bad_headers;
        return Step::kReject;
      }
      return Step::kMore;
    default:
      break;
  }
  const std::size_t total = std::size_t{buf_[3]} + 4;
  if (len_ < total) return Step::kMore;
  const std::uint8_t ck = checksum(std::span<const std::uint8_t>(buf_).subspan(2, total - 3));
  if (ck != buf_[total - 1]) {
    ++stats_.checksum_errors;
    return Step::kReject;
  }
  take(buf_.data());
  len_ = 0;
  return Step::kPacket;
}

}  // namespace snake3::dxl
