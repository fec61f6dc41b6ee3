// The real-time mechanisms (docs/realtime.md): the periodic schedule's overrun and skip
// logic with a fake clock (deterministic), histogram percentiles on known
// inputs, the lock-free mailboxes with two threads and counted items (run
// under ThreadSanitizer too: the `tsan` preset), the privilege fallback.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdint>
#include <thread>
#include <vector>

#include "runtime/periodic_task.h"
#include "runtime/spsc_ring.h"
#include "runtime/timing_stats.h"
#include "runtime/triple_buffer.h"

namespace diffctl {
namespace {

constexpr std::int64_t kMs = 1'000'000, kUs = 1'000;

TEST(HistogramTest, PercentilesOfKnownInputs) {
  Histogram h(0, kUs, 20000);
  for (int i = 1; i <= 1000; ++i) h.Add(i * kUs);  // 1 µs .. 1000 µs
  EXPECT_EQ(h.count(), 1000);
  EXPECT_EQ(h.min_ns(), 1 * kUs);
  EXPECT_EQ(h.max_ns(), 1000 * kUs);
  EXPECT_DOUBLE_EQ(h.mean_ns(), 500.5 * kUs);
  // Rank ⌈0.99·1000⌉ = 990: the value 990 µs sits in bin [990, 991) µs, whose
  // upper edge is 991 µs (at most one bin width above the true value).
  EXPECT_EQ(h.Percentile(0.99), 991 * kUs);
  EXPECT_EQ(h.Percentile(0.999), 1000 * kUs);  // 1000 µs → edge 1001 µs, clamped to max
  EXPECT_EQ(h.Percentile(0.5), 501 * kUs);
  EXPECT_EQ(h.Percentile(1.0), 1000 * kUs);
  // Out of range: under- and overflow keep min and max exact.
  Histogram g(0, kUs, 10);  // 0 .. 10 µs
  g.Add(-5 * kUs);
  g.Add(3 * kUs);
  g.Add(50 * kUs);
  EXPECT_EQ(g.min_ns(), -5 * kUs);
  EXPECT_EQ(g.max_ns(), 50 * kUs);
  EXPECT_EQ(g.Percentile(0.3), -5 * kUs);
  EXPECT_EQ(g.Percentile(1.0), 50 * kUs);
  g.Clear();
  EXPECT_EQ(g.count(), 0);
  EXPECT_EQ(g.Percentile(0.99), 0);
}

TEST(PeriodicScheduleTest, OnTimeActivationsRecordLatencyAndNoOverrun) {
  const std::int64_t T = 10 * kMs;
  PeriodicSchedule s(T, 1000 * kMs);
  for (int k = 0; k < 10; ++k) {
    const std::int64_t due = s.next_ns();
    EXPECT_EQ(due, 1000 * kMs + k * T);
    s.OnWake(due + 5 * kUs);               // woke 5 µs late
    EXPECT_FALSE(s.OnDone(due + 3 * kMs));  // worked 3 ms
  }
  const TaskStats& st = s.stats();
  EXPECT_EQ(st.activations, 10);
  EXPECT_EQ(st.overruns, 0);
  EXPECT_EQ(st.skipped, 0);
  EXPECT_EQ(st.wake_latency.min_ns(), 5 * kUs);
  EXPECT_EQ(st.wake_latency.max_ns(), 5 * kUs);
  EXPECT_EQ(st.period_error.count(), 9);
  EXPECT_EQ(st.period_error.max_ns(), 0);
  EXPECT_EQ(st.execution.max_ns(), 3 * kMs - 5 * kUs);
}

TEST(PeriodicScheduleTest, OverrunSkipsTheMissedActivationsAndKeepsThePhase) {
  const std::int64_t T = 10 * kMs, t0 = 0;
  PeriodicSchedule s(T, t0);
  // Activation 0 on time; activation 1 works 25 ms: activations 2 and 3 (due
  // at 20 and 30 ms) are missed, the next is 4 at 40 ms.
  s.OnWake(0);
  s.OnDone(1 * kMs);
  s.OnWake(10 * kMs);
  s.OnDone(35 * kMs);
  EXPECT_EQ(s.stats().overruns, 1);
  EXPECT_EQ(s.stats().skipped, 2);
  EXPECT_EQ(s.next_ns(), 40 * kMs);  // on the grid
  // The period error of the next wake-up is against the grid: 40 − 10 = 30 ms
  // for 3 periods: 0.
  s.OnWake(40 * kMs);
  EXPECT_EQ(s.stats().period_error.max_ns(), 0);
  s.OnDone(41 * kMs);
  EXPECT_EQ(s.consecutive_overruns(), 0);
  // Ending exactly when the next is due is not an overrun.
  s.OnWake(50 * kMs);
  s.OnDone(60 * kMs);
  EXPECT_EQ(s.stats().overruns, 1);
  EXPECT_EQ(s.next_ns(), 60 * kMs);
  // A wake-up 15 ms late (the VM stalled): activation 6 is done at 75 ms,
  // after 7 was due (70 ms): an overrun; 7 is skipped, next is 8 at 80 ms.
  s.OnWake(75 * kMs);
  s.OnDone(75 * kMs + 100 * kUs);
  EXPECT_EQ(s.stats().overruns, 2);
  EXPECT_EQ(s.stats().skipped, 3);
  EXPECT_EQ(s.next_ns(), 80 * kMs);
  EXPECT_EQ(s.stats().wake_latency.max_ns(), 15 * kMs);
}

TEST(PeriodicScheduleTest, HaltAfterConsecutiveOverrunsOnce) {
  const std::int64_t T = 10 * kMs;
  PeriodicSchedule s(T, 0, /*halt_after=*/3);
  std::vector<bool> halts;
  for (int k = 0; k < 6; ++k) {
    const std::int64_t due = s.next_ns();
    s.OnWake(due);
    halts.push_back(s.OnDone(due + 15 * kMs));  // every activation overruns
  }
  EXPECT_EQ(halts, (std::vector<bool>{false, false, true, false, false, false}));
  EXPECT_EQ(s.stats().max_consecutive_overruns, 6);
  // An activation on time resets the run of overruns.
  s.OnWake(s.next_ns());
  s.OnDone(s.next_ns() + kMs - T);
  EXPECT_EQ(s.consecutive_overruns(), 0);
}

// A clock that jumps to each deadline plus a scripted wake-up latency, and
// advances by a fixed execution time on each NowNs() after a wake-up. Used by
// one thread (the task's) at a time.
class FakeClock : public Clock {
 public:
  std::int64_t NowNs() override { return now_; }
  void SleepUntilNs(std::int64_t t) override { now_ = std::max(now_, t) + latency_; }
  void Advance(std::int64_t d) { now_ += d; }
  std::int64_t now_ = 0;
  std::int64_t latency_ = 7 * kUs;
};

TEST(PeriodicTaskTest, RunsItsBodyOnItsThreadOnTheGrid) {
  FakeClock clock;
  std::atomic<int> calls{0};
  std::atomic<bool> halted{false};
  TaskRequest req;
  req.name = "test";
  req.period_s = 0.01;
  req.policy = SchedulingPolicy::kOther;
  req.halt_after_overruns = 2;
  int k = 0;
  PeriodicTask task(req, PlanTask(req, {}), &clock, [&] {
    ++calls;
    // Activation 5 works 25 ms (an overrun, two skipped); 12 and 13 work
    // 15 ms each (two overruns in a row: halt).
    if (k == 5) clock.Advance(25 * kMs);
    if (k == 12 || k == 13) clock.Advance(15 * kMs);
    ++k;
  }, [&] { halted = true; });
  task.Start(0);
  while (calls.load() < 200) std::this_thread::yield();
  task.Stop();
  const TaskStats& s = task.stats();
  EXPECT_EQ(s.activations, calls.load());
  EXPECT_EQ(s.overruns, 3);
  EXPECT_EQ(s.skipped, 2 + 1 + 1);
  EXPECT_TRUE(halted.load());
  EXPECT_EQ(s.wake_latency.min_ns(), 7 * kUs);
  EXPECT_FALSE(task.realtime());
}

TEST(PrivilegeTest, FallsBackToSchedOtherWithTheFix) {
  TaskRequest req;
  req.name = "control";
  req.priority = 80;
  // No privilege at all.
  RealtimeCapability none;
  TaskPlan plan = PlanTask(req, none);
  EXPECT_EQ(plan.policy, SchedulingPolicy::kOther);
  EXPECT_NE(plan.message.find("SCHED_FIFO is not permitted: the control task runs with SCHED_OTHER"),
            std::string::npos);
  EXPECT_NE(plan.message.find("limits.conf"), std::string::npos);
  EXPECT_NE(plan.message.find("setcap cap_sys_nice"), std::string::npos);
  // RLIMIT_RTPRIO of 50: the priority is lowered and said.
  RealtimeCapability limited;
  limited.fifo = true;
  limited.max_priority = 50;
  plan = PlanTask(req, limited);
  EXPECT_EQ(plan.policy, SchedulingPolicy::kFifo);
  EXPECT_EQ(plan.priority, 50);
  EXPECT_NE(plan.message.find("priority 80 is above the allowed 50"), std::string::npos);
  // Granted: as asked, quietly; SCHED_OTHER asked: SCHED_OTHER.
  RealtimeCapability root;
  root.fifo = true;
  root.max_priority = 99;
  plan = PlanTask(req, root);
  EXPECT_EQ(plan.policy, SchedulingPolicy::kFifo);
  EXPECT_EQ(plan.priority, 80);
  EXPECT_TRUE(plan.message.empty());
  req.policy = SchedulingPolicy::kOther;
  EXPECT_EQ(PlanTask(req, root).policy, SchedulingPolicy::kOther);
  // The probe answers on this machine without throwing; what it says is the machine's.
  const RealtimeCapability here = ProbeRealtime();
  EXPECT_FALSE(here.kernel.empty());
  if (here.fifo) {
    EXPECT_GE(here.max_priority, 1);
  }
}

TEST(SpscRingTest, FullAndEmptyInOneThread) {
  SpscRing<int, 4> ring;
  int v = 0;
  EXPECT_FALSE(ring.TryPop(&v));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.TryPush(i));
  EXPECT_FALSE(ring.TryPush(99));  // full: nothing written
  EXPECT_EQ(ring.SizeApprox(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.TryPop(&v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.TryPop(&v));
  // Wrap-around many times.
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(ring.TryPush(i));
    ASSERT_TRUE(ring.TryPop(&v));
    ASSERT_EQ(v, i);
  }
}

TEST(SpscRingTest, TwoThreadsNoneLostNoneDuplicated) {
  struct Item {
    std::uint64_t seq;
    std::uint64_t check;  // seq · 3 + 1: a torn item would not match
  };
  SpscRing<Item, 256> ring;
  constexpr std::uint64_t kItems = 100'000;
  std::uint64_t full_retries = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems; ++i) {
      while (!ring.TryPush({i, i * 3 + 1})) {
        if (++full_retries % 64 == 0) std::this_thread::yield();
      }
    }
  });
  std::uint64_t expected = 0, bad = 0, empty = 0;
  Item item{};
  while (expected < kItems) {
    if (ring.TryPop(&item)) {
      if (item.seq != expected || item.check != item.seq * 3 + 1) ++bad;
      ++expected;
    } else if (++empty % 64 == 0) {
      std::this_thread::yield();
    }
  }
  producer.join();
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(expected, kItems);
  EXPECT_FALSE(ring.TryPop(&item));  // nothing left over
}

TEST(TripleBufferTest, ReaderSeesWholeSnapshotsInOrder) {
  struct Snapshot {
    std::uint64_t seq;
    double a[8];  // each a[i] = seq + i: a torn snapshot would mix two
  };
  TripleBuffer<Snapshot> buffer;
  // The writer goes on until it has written kWrites and the reader has taken
  // 1000 fresh snapshots (so both really ran at the same time).
  constexpr std::uint64_t kWrites = 100'000;
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> fresh{0};
  std::uint64_t written = 0;
  std::thread writer([&] {
    for (std::uint64_t s = 1; s <= kWrites || fresh.load() < 1000; ++s) {
      Snapshot& b = buffer.back();
      b.seq = s;
      for (int i = 0; i < 8; ++i) b.a[i] = static_cast<double>(s + i);
      buffer.Publish();
      written = s;
    }
    done = true;
  });
  std::uint64_t last = 0, torn = 0, backwards = 0;
  while (!done.load()) {
    if (buffer.Update()) ++fresh;
    const Snapshot& f = buffer.front();
    for (int i = 0; i < 8; ++i) {
      if (f.a[i] != static_cast<double>(f.seq + i) && f.seq != 0) ++torn;
    }
    if (f.seq < last) ++backwards;
    last = f.seq;
  }
  writer.join();
  buffer.Update();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  std::printf("triple buffer: %llu written, %llu fresh reads\n", static_cast<unsigned long long>(written), static_cast<unsigned long long>(fresh.load()));
  EXPECT_GE(fresh.load(), 1000u);
  EXPECT_EQ(buffer.front().seq, written);  // the newest, once the writer is done
  EXPECT_FALSE(buffer.Update());           // nothing newer
}

}  // namespace
}  // namespace diffctl
