// Lock-free single-producer single-consumer ring: the mailboxes between the
// real-time tasks (commands and camera fixes into the control task, log rows
// out of it). One thread pushes, one thread pops; neither ever waits, locks,
// allocates or makes a system call. Memory for `Capacity` items is part of
// the object (allocate the ring once, before the tasks start).
//
// The classic two-index ring: the producer owns `tail_`, the consumer owns
// `head_`; each publishes its index with release and reads the other's with
// acquire, so an item is fully written before the consumer can see it and
// fully read before the producer can overwrite it. Each side caches the
// other's index to touch the shared cache line only when it must.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace diffctl {

template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                "SpscRing: Capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "SpscRing: T must be trivially copyable");

 public:
  /// Producer: appends `item`; false (nothing written) when the ring is full.
  bool TryPush(const T& item) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ == Capacity) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ == Capacity) return false;
    }
    items_[tail & (Capacity - 1)] = item;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Consumer: takes the oldest item into `*out`; false when the ring is empty.
  bool TryPop(T* out) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return false;
    }
    *out = items_[head & (Capacity - 1)];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Items in the ring as seen from either side (exact only when the other
  /// side is idle).
  std::size_t SizeApprox() const {
    return tail_.load(std::memory_order_acquire) - head_.load(std::memory_order_acquire);
  }
  static constexpr std::size_t capacity() { return Capacity; }

 private:
  static constexpr std::size_t kLine = 64;
  alignas(kLine) std::atomic<std::size_t> head_{0};  // next to pop (consumer)
  std::size_t tail_cache_ = 0;                       // consumer's copy of tail_
  alignas(kLine) std::atomic<std::size_t> tail_{0};  // next to push (producer)
  std::size_t head_cache_ = 0;                       // producer's copy of head_
  alignas(kLine) std::array<T, Capacity> items_{};
};

}  // namespace diffctl
