// Periodic real-time tasks (docs/architecture.md §3): absolute-time sleeps on a fixed
// grid t_k = t_0 + k·T of CLOCK_MONOTONIC (clock_nanosleep, TIMER_ABSTIME),
// SCHED_FIFO priority through explicit pthread attributes, optional CPU
// affinity, mlockall and a prefaulted stack; without the privilege, SCHED_OTHER
// and one clear message with the fix. Each activation records its wake-up
// latency, period error and execution time (runtime/timing_stats.h); an
// activation that ends after the next one was due is an overrun, and the
// activations it missed are skipped without losing the grid's phase.
//
// The schedule (PeriodicSchedule) is separate from the clock and the thread so
// that the overrun and skip logic is tested with a fake clock, in one thread,
// deterministically.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <pthread.h>

#include "core/params.h"
#include "runtime/timing_stats.h"

namespace diffctl {

/// Time source of the tasks [ns].
class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t NowNs() = 0;
  /// Sleeps until the absolute time t (returns at once when t is past).
  virtual void SleepUntilNs(std::int64_t t_ns) = 0;
};

/// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME), restarted on EINTR.
class MonotonicClock : public Clock {
 public:
  std::int64_t NowNs() override;
  void SleepUntilNs(std::int64_t t_ns) override;
};

/// The activation grid and what happened to it. Not thread-safe: one task's.
class PeriodicSchedule {
 public:
  /// `halt_after` consecutive overruns call the overrun policy's halt (0: never).
  PeriodicSchedule(std::int64_t period_ns, std::int64_t start_ns, int halt_after = 0);

  /// When the next activation is due.
  std::int64_t next_ns() const { return next_; }
  /// Call on waking for the activation due at next_ns(): records latency and
  /// period error.
  void OnWake(std::int64_t now_ns);
  /// Call when the activation's work is done: records the execution time;
  /// detects an overrun (done after the following activation was due), then
  /// moves the grid to the first activation still ahead, counting the
  /// skipped ones. Returns true when the policy says halt (halt_after
  /// consecutive overruns, once).
  bool OnDone(std::int64_t now_ns);

  const TaskStats& stats() const { return stats_; }
  TaskStats& stats() { return stats_; }
  std::int64_t period_ns() const { return period_; }
  int consecutive_overruns() const { return consecutive_; }

 private:
  std::int64_t period_, start_, next_;
  std::int64_t k_ = 0;  // index of the activation due at next_
  std::int64_t wake_ = 0, last_wake_ = -1, last_k_ = -1;
  int halt_after_, consecutive_ = 0;
  bool halted_ = false;
  TaskStats stats_;
};

/// What the process may do (probed once).
struct RealtimeCapability {
  bool fifo = false;        // SCHED_FIFO can be set (CAP_SYS_NICE or RLIMIT_RTPRIO)
  int max_priority = 0;     // the highest allowed (99 as root, RLIMIT_RTPRIO otherwise)
  bool lock_memory = false; // mlockall can be done (CAP_IPC_LOCK or RLIMIT_MEMLOCK)
  bool preempt_rt = false;  // the kernel is PREEMPT_RT
  std::string kernel;       // uname -r -v
};
RealtimeCapability ProbeRealtime();

/// What a task asks for and what it gets.
struct TaskRequest {
  std::string name = "task";
  double period_s = 0.052;
  int priority = 80;                 // SCHED_FIFO priority when policy is fifo
  SchedulingPolicy policy = SchedulingPolicy::kFifo;
  int cpu = -1;                      // -1: no pinning
  int halt_after_overruns = 0;       // 0: warn only
};
struct TaskPlan {
  SchedulingPolicy policy = SchedulingPolicy::kOther;
  int priority = 0;
  std::string message;  // empty when granted as asked; else what and how to fix
};
/// Pure: the policy a request gets with a capability (tested with fakes).
TaskPlan PlanTask(const TaskRequest& request, const RealtimeCapability& capability);
/// The fix, for messages: the capabilities or limits.conf lines to grant.
std::string RealtimeFixHint();

/// mlockall(MCL_CURRENT | MCL_FUTURE); an empty string when done, else why not
/// and how to fix.
std::string LockMemory();

/// A periodic task on its own thread. `body` runs once per activation on the
/// task's thread; it must not block. Stop() ends the loop after the current
/// activation and joins.
class PeriodicTask {
 public:
  /// `on_halt` (may be empty) runs on the task's thread when the overrun
  /// policy says halt. `clock` must outlive the task.
  PeriodicTask(const TaskRequest& request, const TaskPlan& plan, Clock* clock,
               std::function<void()> body, std::function<void()> on_halt = {});
  ~PeriodicTask();
  PeriodicTask(const PeriodicTask&) = delete;
  PeriodicTask& operator=(const PeriodicTask&) = delete;

  /// Starts the thread at the next whole period of the clock (or at `start_ns`).
  void Start(std::int64_t start_ns = -1);
  void Stop();
  /// True when the thread got the policy of its plan (false: SCHED_OTHER
  /// after pthread_create refused the attributes).
  bool realtime() const { return realtime_; }
  const std::string& name() const { return request_.name; }
  /// The statistics; read them after Stop() (or accept a torn view).
  const TaskStats& stats() const { return schedule_->stats(); }

 private:
  void Loop();

  TaskRequest request_;
  TaskPlan plan_;
  Clock* clock_;
  std::function<void()> body_, on_halt_;
  std::unique_ptr<PeriodicSchedule> schedule_;
  std::atomic<bool> stop_{false};
  bool realtime_ = false;
  bool started_ = false;
  pthread_t thread_{};
};

}  // namespace diffctl
