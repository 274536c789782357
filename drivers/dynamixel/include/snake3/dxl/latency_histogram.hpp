#pragma once
// A histogram of reply latencies in fixed storage: O(1) per sample, no allocation, quantiles
// by one walk over the buckets.
//
// Buckets are log-linear in microseconds (as HdrHistogram's are): exact below 32 us, then 16
// buckets per power of two, so a bucket is at most 1/16 (6.25 %) of its value wide. Values
// from 0 to 2^20 us (about a second) are kept apart; longer ones fall into the last bucket.
// A quantile is reported as the middle of its bucket (exact below 32 us).
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>

#include "snake3/hal/clock.hpp"

namespace snake3::dxl {

namespace latency_buckets {
inline constexpr unsigned kSubBits = 4;  // 16 buckets per power of two
inline constexpr std::uint64_t kLinear = std::uint64_t{2} << kSubBits;  // 0..31 us: exact
inline constexpr std::uint64_t kMaxUs = std::uint64_t{1} << 20U;

constexpr std::size_t index(std::uint64_t us) {
  if (us >= kMaxUs) us = kMaxUs;
  if (us < kLinear) return static_cast<std::size_t>(us);
  const unsigned shift = static_cast<unsigned>(std::bit_width(us)) - (kSubBits + 1U);
  return (std::size_t{shift} << kSubBits) + static_cast<std::size_t>(us >> shift);
}
inline constexpr std::size_t kBuckets = index(kMaxUs) + 1;

// The middle of bucket `i`, in microseconds.
constexpr std::int64_t middle(std::size_t i) {
  if (i < kLinear) return static_cast<std::int64_t>(i);
  const std::size_t shift = (i >> kSubBits) - 1U;
  const std::size_t mantissa = i - (shift << kSubBits);
  const std::uint64_t low = std::uint64_t{mantissa} << shift;
  return static_cast<std::int64_t>(low + ((std::uint64_t{1} << shift) >> 1U));
}
}  // namespace latency_buckets

class LatencyHistogram {
  static constexpr std::size_t kBuckets = latency_buckets::kBuckets;

 public:
  void add(hal::Nanos latency) {
    const auto us = latency.count() <= 0 ? std::uint64_t{0}
                                         : static_cast<std::uint64_t>(latency.count()) / 1000U;
    ++counts_[latency_buckets::index(us)];
    ++total_;
  }

  [[nodiscard]] std::uint64_t count() const { return total_; }

  // The `q` quantile (0..1): the middle of the first bucket by which at least a fraction q of
  // the samples have been counted; 0 without samples.
  [[nodiscard]] hal::Nanos quantile(double q) const {
    if (total_ == 0) return hal::Nanos{0};
    const double want = q * static_cast<double>(total_);
    auto need = static_cast<std::uint64_t>(want);
    if (static_cast<double>(need) < want || need == 0) ++need;  // ceil, at least one sample
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      seen += counts_[i];
      if (seen >= need) return std::chrono::microseconds{latency_buckets::middle(i)};
    }
    return std::chrono::microseconds{latency_buckets::middle(kBuckets - 1)};
  }

  void clear() {
    counts_.fill(0);
    total_ = 0;
  }

 private:
  std::array<std::uint32_t, kBuckets> counts_{};
  std::uint64_t total_ = 0;
};

}  // namespace snake3::dxl
