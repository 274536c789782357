#include "snake3/dxl/status_parser.hpp"

#include <bit>
#include <cstring>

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
      total_ = std::size_t{b} + 4;
      acc_ = Acc{buf_[2]} + b;
      return Step::kMore;
    default:
      break;
  }
  if (len_ < total_) {
    acc_ += b;
    return Step::kMore;
  }
  if (static_cast<std::uint8_t>(~fold(acc_)) != b) {
    ++stats_.checksum_errors;
    return Step::kReject;
  }
  take(buf_.data());
  len_ = 0;
  return Step::kPacket;
}

StatusParser::Acc StatusParser::copy_adding_long(std::uint8_t* dst, const std::uint8_t* src,
                                                 std::size_t n) {
  if (std::endian::native != std::endian::little || n < 4) {
    // A few bytes (a UART's byte or two at a time), or a big-endian host: byte by byte.
    Acc sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      dst[i] = src[i];
      sum += src[i];
    }
    return sum;
  }
  Acc acc = 0;
  for (; n > kWord; n -= kWord, src += kWord, dst += kWord) {
    Word w = 0;
    std::memcpy(&w, src, kWord);
    std::memcpy(dst, &w, kWord);
    acc += word_sum(w);
  }
  const Word w = load_part(src, n);
  std::memcpy(dst, &w, kWord);
  return acc + word_sum(w);
}

}  // namespace snake3::dxl
