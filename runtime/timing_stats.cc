#include "runtime/timing_stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace diffctl {

Histogram::Histogram(std::int64_t lo_ns, std::int64_t width_ns, int bins)
    : lo_(lo_ns), width_(width_ns) {
  if (width_ns <= 0 || bins < 1) throw std::invalid_argument("Histogram: width > 0, bins >= 1");
  bins_.assign(static_cast<std::size_t>(bins) + 2, 0);
}

void Histogram::Add(std::int64_t v) {
  const std::int64_t n = static_cast<std::int64_t>(bins_.size()) - 2;
  std::size_t i = 0;
  if (v < lo_) {
    i = 0;
  } else {
    const std::int64_t k = (v - lo_) / width_;
    i = k >= n ? static_cast<std::size_t>(n + 1) : static_cast<std::size_t>(k + 1);
  }
  ++bins_[i];
  if (count_ == 0) {
    min_ = max_ = v;
  } else {
    min_ = std::min(min_, v);
    max_ = std::max(max_, v);
  }
  ++count_;
  sum_ += v;
}

void Histogram::Clear() {
  std::fill(bins_.begin(), bins_.end(), 0u);
  count_ = sum_ = min_ = max_ = 0;
}

std::int64_t Histogram::Percentile(double p) const {
  if (count_ == 0) return 0;
  const auto rank = static_cast<std::int64_t>(std::ceil(std::clamp(p, 0.0, 1.0) * count_));
  std::int64_t seen = 0;
  const std::size_t n = bins_.size() - 2;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= std::max<std::int64_t>(rank, 1)) {
      if (i == 0) return min_;       // underflow: the smallest value is the best bound
      if (i == n + 1) return max_;   // overflow
      const std::int64_t upper = lo_ + static_cast<std::int64_t>(i) * width_;
      return std::clamp(upper, min_, max_);
    }
  }
  return max_;
}

TaskStats::TaskStats()
    : wake_latency(0, 1000, 20000), period_error(-10'000'000, 1000, 20000), execution(0, 1000, 20000) {}

}  // namespace diffctl
