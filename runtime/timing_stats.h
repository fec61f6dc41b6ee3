// Timing statistics of a periodic task, as cyclictest measures a kernel:
// fixed-size histograms (allocated once, no allocation while recording) of
// the wake-up latency (now − intended activation time), the period error
// (time between two wake-ups − the period) and the execution time, with
// min / mean / p99 / p99.9 / max, and the overrun counters.
#pragma once

#include <cstdint>
#include <vector>

namespace diffctl {

/// Values in nanoseconds over [lo, lo + bins·width); values outside are
/// counted in an under- or overflow bin. min, max and mean are exact;
/// percentiles are the upper edge of the bin that reaches the rank, clamped
/// to [min, max] (so at most one bin width above the true value).
class Histogram {
 public:
  Histogram(std::int64_t lo_ns, std::int64_t width_ns, int bins);

  void Add(std::int64_t value_ns);  // no allocation, no system call
  void Clear();

  std::int64_t count() const { return count_; }
  std::int64_t min_ns() const { return count_ > 0 ? min_ : 0; }
  std::int64_t max_ns() const { return count_ > 0 ? max_ : 0; }
  double mean_ns() const { return count_ > 0 ? static_cast<double>(sum_) / count_ : 0.0; }
  /// The p-quantile (0 < p ≤ 1), e.g. 0.99; 0 when empty.
  std::int64_t Percentile(double p) const;
  std::int64_t width_ns() const { return width_; }

 private:
  std::int64_t lo_, width_;
  std::vector<std::uint32_t> bins_;  // [0] underflow, [1..n] bins, [n+1] overflow
  std::int64_t count_ = 0, sum_ = 0, min_ = 0, max_ = 0;
};

/// One task's statistics.
struct TaskStats {
  TaskStats();
  Histogram wake_latency;  // 0 .. 20 ms at 1 µs
  Histogram period_error;  // −10 .. +10 ms at 1 µs
  Histogram execution;     // 0 .. 20 ms at 1 µs
  std::int64_t activations = 0;
  std::int64_t overruns = 0;   // an activation that ended after the next one was due
  std::int64_t skipped = 0;    // activations not run to keep the phase after an overrun
  std::int64_t max_consecutive_overruns = 0;
};

}  // namespace diffctl
