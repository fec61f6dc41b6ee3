// Point-list commands made ready where they arrive, so that the control
// cycle never does work that grows with a command's size.
//
// A follow_path (core/path_plan.h) and a set_trajectory carry up to
// planner.max_path_points and planner.max_trajectory_points points. Checking
// them (ValidateCommand), copying them and, for a path, fitting and profiling
// them are O(n) or worse, and up to kMaxCommandsPerCycle commands arrive in a
// cycle. So the command's producer — the command server's thread, the script
// task, the lockstep runner's loop — prepares it into a preallocated slot of a
// SlotPool, and the command carries a pointer to that slot. The control cycle
// skips its own validation for a prepared command, and the planner swaps the
// slot's points (or plan) in, in O(1), and releases the slot when the command
// is replaced, halted or refused.
//
// A slot's life: free → filling (the producer) → queued (in a command on its
// way) → in use (a planner drives it) → free. One producer thread fills a
// pool and one consumer thread (the control task) releases its slots; the
// hand-over is one atomic flag per slot.
#pragma once

#include <atomic>
#include <memory>
#include <span>
#include <vector>

#include "core/commands.h"
#include "core/message.h"
#include "core/params.h"

namespace diffctl {

/// What every prepared slot has: the command as prepared (its points
/// pointing into the slot), whether it is valid, why not, and a warning.
class PreparedSlot {
 public:
  PreparedSlot() = default;
  PreparedSlot(const PreparedSlot&) = delete;
  PreparedSlot& operator=(const PreparedSlot&) = delete;

  bool valid() const { return valid_; }
  /// The command with its points in this slot (and its slot pointer set).
  const Command& command() const { return command_; }
  /// Why the last Prepare failed (empty when valid()).
  const Message& error() const { return error_; }
  /// Non-empty when the command is valid but not what the sender meant.
  const Message& warning() const { return warning_; }

  /// The consumer is done with the slot (or never took it): the producer may
  /// fill it again. Lock-free; any thread.
  void Release() { in_use_.store(false, std::memory_order_release); }

 protected:
  ~PreparedSlot() = default;

  bool valid_ = false;
  Command command_;
  Message error_;
  Message warning_;

 private:
  template <class Slot>
  friend class SlotPool;
  std::atomic<bool> in_use_{false};
};

/// A fixed set of slots that one producer thread fills and hands to one
/// consumer (the control task). Lock-free and allocation-free after
/// construction. `Slot` derives from PreparedSlot and is built from Params.
template <class Slot>
class SlotPool {
 public:
  /// `slots` slots (≥ 1), each built as Slot(params).
  SlotPool(const Params& params, int slots) {
    slots_.reserve(static_cast<std::size_t>(std::max(1, slots)));
    for (int k = 0; k < std::max(1, slots); ++k) slots_.push_back(std::make_unique<Slot>(params));
  }

  /// A free slot, marked in use, for the producer to Prepare; nullptr when
  /// every slot is queued or driven (the caller reports "busy").
  Slot* Acquire() {
    const int n = size();
    for (int k = 0; k < n; ++k) {
      Slot* s = slots_[static_cast<std::size_t>((next_ + k) % n)].get();
      if (!s->in_use_.load(std::memory_order_acquire)) {
        s->in_use_.store(true, std::memory_order_relaxed);  // only this thread sets it
        next_ = (next_ + k + 1) % n;
        return s;
      }
    }
    return nullptr;
  }

  int size() const { return static_cast<int>(slots_.size()); }
  /// Slots not free right now (a snapshot, for status and tests).
  int in_use() const {
    int count = 0;
    for (const auto& s : slots_) count += s->in_use_.load(std::memory_order_relaxed) ? 1 : 0;
    return count;
  }

 private:
  std::vector<std::unique_ptr<Slot>> slots_;
  int next_ = 0;  // where the producer looks first
};

/// A set_trajectory made ready: validated against the limits and the field
/// and its points copied into the slot. Memory for
/// planner.max_trajectory_points points is allocated in the constructor;
/// Prepare() never allocates.
class TrajectoryPlan final : public PreparedSlot {
 public:
  explicit TrajectoryPlan(const Params& params);

  /// ValidateCommand (O(n), here and not on the control task), then the
  /// points copied in. Returns false with `why` naming what was wrong; the
  /// slot is then not valid. Must not be called while a planner uses it.
  bool Prepare(const Command& command, Message* why);

  /// The command's points, as given (a view into this slot).
  std::span<const Waypoint> points() const {
    return {points_.get(), static_cast<size_t>(num_points_)};
  }

 private:
  Params params_;  // what ValidateCommand checks against
  int capacity_ = 0;
  std::unique_ptr<Waypoint[]> points_;
  int num_points_ = 0;
};

using TrajectoryPool = SlotPool<TrajectoryPlan>;

/// True when `command` was prepared by its producer (validated there).
inline bool IsPrepared(const Command& command) {
  return command.plan != nullptr || command.trajectory != nullptr;
}

inline void AttachSlot(Command* command, PathPlan* plan) { command->plan = plan; }
inline void AttachSlot(Command* command, TrajectoryPlan* trajectory) {
  command->trajectory = trajectory;
}

/// Prepares `*command` into a slot of `pool`, for a producer whose refusals
/// the control cycle reports (a script, the lockstep runner): when it is
/// valid, *command becomes the prepared command; when it is not, it carries
/// the invalid slot, and the planner reports the slot's error and releases
/// it. false: no slot is free, and *command is unchanged.
template <class Slot>
bool PrepareInSlot(SlotPool<Slot>* pool, Command* command) {
  Slot* slot = pool->Acquire();
  if (slot == nullptr) return false;
  Message why;
  if (slot->Prepare(*command, &why)) {
    *command = slot->command();
  } else {
    AttachSlot(command, slot);
  }
  return true;
}

/// Gives the slot of a prepared command that will not reach a planner (a
/// full mailbox, a halt that discards it) back to its pool.
void ReleasePrepared(const Command& command);

}  // namespace diffctl
