// Timing statistics of a periodic task, as cyclictest measures a kernel:
// fixed-size histograms (allocated once, no allocation while recording) of
// the wake-up latency (now − intended activation time), the period error
// (time between two wake-ups − the period) and the execution time, with
// min / mean / p99 / p99.9 / max, and the overrun counters.
//
// One thread writes (the task's); any thread may read while it does (the
// server's `status`): every field is a relaxed atomic that only the writer
// changes, with plain loads and stores (no read-modify-write, no lock), so a
// reader sees a live view that may be an activation behind in some fields.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

namespace diffctl {

/// A relaxed atomic counter of one writer; copyable (copies a snapshot).
class Counter {
 public:
  Counter(std::int64_t v = 0) : v_(v) {}  // NOLINT: implicit, as an int
  Counter(const Counter& o) : v_(o.value()) {}
  Counter& operator=(const Counter& o) {
    v_.store(o.value(), std::memory_order_relaxed);
    return *this;
  }
  Counter& operator=(std::int64_t v) {
    v_.store(v, std::memory_order_relaxed);
    return *this;
  }
  std::int64_t value() const { return v_.load(std::memory_order_relaxed); }
  operator std::int64_t() const { return value(); }  // NOLINT
  Counter& operator++() { return *this += 1; }
  Counter& operator+=(std::int64_t d) {  // the one writer only
    v_.store(value() + d, std::memory_order_relaxed);
    return *this;
  }

 private:
  std::atomic<std::int64_t> v_;
};

/// Values in nanoseconds over [lo, lo + bins·width); values outside are
/// counted in an under- or overflow bin. min, max and mean are exact;
/// percentiles are the upper edge of the bin that reaches the rank, clamped
/// to [min, max] (so at most one bin width above the true value).
class Histogram {
 public:
  Histogram(std::int64_t lo_ns, std::int64_t width_ns, int bins);
  Histogram(const Histogram& other);
  Histogram& operator=(const Histogram& other);

  void Add(std::int64_t value_ns);  // the one writer; no allocation, no system call
  void Clear();                     // the writer, or while nobody records

  std::int64_t count() const { return count_; }
  std::int64_t min_ns() const { return count() > 0 ? min_.value() : 0; }
  std::int64_t max_ns() const { return count() > 0 ? max_.value() : 0; }
  double mean_ns() const;
  /// The p-quantile (0 < p ≤ 1), e.g. 0.99; 0 when empty.
  std::int64_t Percentile(double p) const;
  std::int64_t width_ns() const { return width_; }

 private:
  std::int64_t lo_, width_;
  int n_;                                              // bins, without under- and overflow
  std::unique_ptr<std::atomic<std::uint32_t>[]> bins_;  // [0] underflow, [1..n] bins, [n+1] overflow
  Counter count_, sum_, min_, max_;
};

/// One task's statistics.
struct TaskStats {
  TaskStats();
  Histogram wake_latency;  // 0 .. 20 ms at 1 µs
  Histogram period_error;  // −10 .. +10 ms at 1 µs
  Histogram execution;     // 0 .. 20 ms at 1 µs
  Counter activations = 0;
  Counter overruns = 0;  // an activation that ended after the next one was due
  Counter skipped = 0;   // activations not run to keep the phase after an overrun
  Counter max_consecutive_overruns = 0;
};

}  // namespace diffctl
