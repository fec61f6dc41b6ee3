#include "apps/rt_bench.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/timing_json.h"
#include "runtime/periodic_task.h"

namespace diffctl {
int RunRtBench(const RtBenchOptions& o) {
  if (!(o.rate_hz > 0.0 && o.rate_hz <= 100000.0) || !(o.seconds > 0.0)) {
    throw std::runtime_error("rt-bench: --rate must be in (0, 100000] Hz and --seconds > 0");
  }
  const RealtimeCapability cap = ProbeRealtime();
  TaskRequest req;
  req.name = "rt-bench";
  req.period_s = 1.0 / o.rate_hz;
  req.priority = o.priority;
  req.policy = o.policy == SchedulingPolicy::kFifo && o.priority > 0 ? SchedulingPolicy::kFifo
                                                                     : SchedulingPolicy::kOther;
  req.cpu = o.cpu;
  const TaskPlan plan = PlanTask(req, cap);
  if (!plan.message.empty()) fmt::print(stderr, "diffctl: warning: {}\n", plan.message);
  std::string lock_message;
  if (o.lock_memory) {
    lock_message = LockMemory();
    if (!lock_message.empty()) fmt::print(stderr, "diffctl: warning: {}\n", lock_message);
  }
  MonotonicClock clock;
  PeriodicTask task(req, plan, &clock, [] {});
  task.Start();
  clock.SleepUntilNs(clock.NowNs() + static_cast<std::int64_t>(std::llround(o.seconds * 1e9)));
  task.Stop();

  nlohmann::ordered_json out;
  const TaskStats& st = task.stats();
  out["rate_hz"] = o.rate_hz;
  out["seconds"] = o.seconds;
  out["samples"] = st.activations.value();
  out["overruns"] = st.overruns.value();
  out["policy"] = task.realtime() ? "fifo" : "other";
  out["priority"] = task.realtime() ? plan.priority : 0;
  out["cpu"] = o.cpu;
  out["memory_locked"] = o.lock_memory && lock_message.empty();
  out["kernel"] = cap.kernel;
  out["preempt_rt"] = cap.preempt_rt;
  out["latency_us"] = HistogramBriefJson(st.wake_latency);
  out["period_error_us"] = HistogramBriefJson(st.period_error);
  out["exec_us"] = HistogramBriefJson(st.execution);
  out["task"] = TaskStatsToJson(st);  // the same with counts, as in diffctl run's summary
  std::cout << out.dump(2) << '\n';
  return 0;
}

}  // namespace diffctl
