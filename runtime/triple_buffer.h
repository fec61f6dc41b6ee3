// Lock-free triple buffer: one writer publishes the latest snapshot (the
// control task's state), one reader takes the newest one whenever it looks
// (the supervisor, telemetry). Neither waits; the writer never blocks on a
// slow reader and the reader never sees a half-written snapshot. Snapshots in
// between are overwritten, which is the point.
//
// Three slots: the writer owns one (back), the reader one (front), and the
// third (middle) is exchanged atomically together with a "fresh" bit. Write:
// fill back, swap back ↔ middle, mark fresh. Read: if fresh, swap front ↔
// middle; read front.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

namespace diffctl {

template <typename T>
class TripleBuffer {
  static_assert(std::is_trivially_copyable_v<T>, "TripleBuffer: T must be trivially copyable");

 public:
  TripleBuffer() = default;
  explicit TripleBuffer(const T& initial) { slots_.fill(initial); }
  /// Before the threads start: every slot = value.
  void Reset(const T& value) { slots_.fill(value); }

  /// Writer: the slot to fill; then Publish().
  T& back() { return slots_[back_]; }
  /// Writer: makes back() the newest snapshot.
  void Publish() {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh),
                                              std::memory_order_acq_rel);
    back_ = old & kIndex;
  }
  /// Writer: copy and publish in one.
  void Write(const T& value) {
    back() = value;
    Publish();
  }

  /// Reader: takes the newest published snapshot if there is one since the
  /// last call (returns true), and returns the reader's slot either way.
  bool Update() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    return true;
  }
  /// Reader: the snapshot taken by the last Update().
  const T& front() const { return slots_[front_]; }
  /// Reader: Update() then front().
  const T& Read() {
    Update();
    return front();
  }

 private:
  static constexpr std::uint8_t kFresh = 0x4, kIndex = 0x3;
  std::array<T, 3> slots_{};
  std::uint8_t back_ = 0;                  // writer's slot
  std::uint8_t front_ = 1;                 // reader's slot
  std::atomic<std::uint8_t> middle_{2};    // exchanged slot | fresh bit
};

}  // namespace diffctl
