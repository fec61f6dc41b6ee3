#include "runtime/timing_stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace diffctl {

namespace {
constexpr auto kRelaxed = std::memory_order_relaxed;
}

Histogram::Histogram(std::int64_t lo_ns, std::int64_t width_ns, int bins)
    : lo_(lo_ns), width_(width_ns), n_(bins) {
  if (width_ns <= 0 || bins < 1) throw std::invalid_argument("Histogram: width > 0, bins >= 1");
  bins_ = std::make_unique<std::atomic<std::uint32_t>[]>(static_cast<std::size_t>(bins) + 2);
  Clear();
}

Histogram::Histogram(const Histogram& o) : Histogram(o.lo_, o.width_, o.n_) { *this = o; }

Histogram& Histogram::operator=(const Histogram& o) {
  if (this == &o) return *this;
  if (n_ != o.n_) {
    n_ = o.n_;
    bins_ = std::make_unique<std::atomic<std::uint32_t>[]>(static_cast<std::size_t>(n_) + 2);
  }
  lo_ = o.lo_;
  width_ = o.width_;
  for (int i = 0; i < n_ + 2; ++i) bins_[i].store(o.bins_[i].load(kRelaxed), kRelaxed);
  count_ = o.count_;
  sum_ = o.sum_;
  min_ = o.min_;
  max_ = o.max_;
  return *this;
}

void Histogram::Add(std::int64_t v) {
  std::size_t i = 0;
  if (v >= lo_) {
    const std::int64_t k = (v - lo_) / width_;
    i = k >= n_ ? static_cast<std::size_t>(n_ + 1) : static_cast<std::size_t>(k + 1);
  }
  bins_[i].store(bins_[i].load(kRelaxed) + 1, kRelaxed);
  if (count_ == 0) {
    min_ = v;
    max_ = v;
  } else {
    if (v < min_) min_ = v;
    if (v > max_) max_ = v;
  }
  sum_ += v;
  ++count_;
}

void Histogram::Clear() {
  for (int i = 0; i < n_ + 2; ++i) bins_[i].store(0, kRelaxed);
  count_ = 0;
  sum_ = 0;
  min_ = 0;
  max_ = 0;
}

double Histogram::mean_ns() const {
  const std::int64_t n = count();
  return n > 0 ? static_cast<double>(sum_.value()) / static_cast<double>(n) : 0.0;
}

std::int64_t Histogram::Percentile(double p) const {
  const std::int64_t count = count_;
  if (count == 0) return 0;
  const std::int64_t lo = min_, hi = max_;
  const auto rank = std::max<std::int64_t>(
      static_cast<std::int64_t>(std::ceil(std::clamp(p, 0.0, 1.0) * static_cast<double>(count))), 1);
  std::int64_t seen = 0;
  for (int i = 0; i < n_ + 2; ++i) {
    seen += bins_[i].load(kRelaxed);
    if (seen >= rank) {
      if (i == 0) return lo;       // underflow: the smallest value is the best bound
      if (i == n_ + 1) return hi;  // overflow
      const std::int64_t upper = lo_ + static_cast<std::int64_t>(i) * width_;
      return std::clamp(upper, lo, std::max(lo, hi));
    }
  }
  return hi;  // a live view: the bins were behind the count
}

TaskStats::TaskStats()
    : wake_latency(0, 1000, 20000), period_error(-10'000'000, 1000, 20000), execution(0, 1000, 20000) {}

}  // namespace diffctl
