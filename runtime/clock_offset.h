// The offset between a remote clock (a motor board's µs counter, a camera
// computer) and ours, from samples (remote time of an event, our time when
// its message arrived).
//
// arrival − remote = offset + delay, and the delay (the transport, the
// reader thread's wake-up, the scheduler) is never negative. So the smallest
// arrival − remote of a window is the offset plus the smallest delay seen:
// late messages, however late, cannot bend it; only an early one lowers it.
// The window slides (kBlocks blocks of `block_ns` each), so a slow drift of
// the remote clock is followed within one window: the estimate lags a clock
// that runs slow by at most drift × window (100 ppm × 2 s = 200 µs).
//
// Allocation-free; not thread-safe (one thread adds and reads).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>

namespace diffctl {

class ClockOffset {
 public:
  static constexpr int kBlocks = 8;

  /// Windows of kBlocks × block_ns (default 8 × 0.25 s).
  explicit ClockOffset(std::int64_t block_ns = 250'000'000) : block_ns_(block_ns) { Reset(); }

  /// Forget every sample (the remote clock restarted).
  void Reset() {
    mins_.fill(kNone);
    block_start_ns_ = 0;
    head_ = 0;
    samples_ = 0;
  }

  /// One message: the remote clock's time of the event and our arrival time.
  void Add(std::int64_t remote_ns, std::int64_t arrival_ns) {
    const std::int64_t d = arrival_ns - remote_ns;
    if (samples_ == 0) {
      block_start_ns_ = arrival_ns;
    } else if (arrival_ns - block_start_ns_ >= block_ns_) {
      // A new block; blocks with no sample in them (a gap) are skipped empty.
      const std::int64_t steps =
          std::min<std::int64_t>((arrival_ns - block_start_ns_) / block_ns_, kBlocks);
      for (std::int64_t k = 0; k < steps; ++k) {
        head_ = (head_ + 1) % kBlocks;
        mins_[static_cast<std::size_t>(head_)] = kNone;
      }
      block_start_ns_ += ((arrival_ns - block_start_ns_) / block_ns_) * block_ns_;
    }
    std::int64_t& m = mins_[static_cast<std::size_t>(head_)];
    m = std::min(m, d);
    ++samples_;
  }

  bool valid() const { return samples_ > 0; }
  /// Our time = remote time + offset_ns() (the smallest delay included).
  std::int64_t offset_ns() const {
    std::int64_t m = kNone;
    for (const std::int64_t v : mins_) m = std::min(m, v);
    return m;
  }
  std::int64_t samples() const { return samples_; }

 private:
  static constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
  std::int64_t block_ns_;
  std::array<std::int64_t, kBlocks> mins_{};
  std::int64_t block_start_ns_ = 0;
  int head_ = 0;
  std::int64_t samples_ = 0;
};

}  // namespace diffctl
