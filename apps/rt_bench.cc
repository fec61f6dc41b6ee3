#include "apps/rt_bench.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "runtime/periodic_task.h"

namespace diffctl {
namespace {

// The issue-6 interface: {"min", "mean", "p99", "p999", "max"} in µs.
nlohmann::ordered_json Brief(const Histogram& h) {
  return {{"min", h.min_ns() * 1e-3},
          {"mean", h.mean_ns() * 1e-3},
          {"p99", h.Percentile(0.99) * 1e-3},
          {"p999", h.Percentile(0.999) * 1e-3},
          {"max", h.max_ns() * 1e-3}};
}

nlohmann::ordered_json Json(const Histogram& h) {
  return {{"min_us", h.min_ns() * 1e-3},       {"mean_us", h.mean_ns() * 1e-3},
          {"p99_us", h.Percentile(0.99) * 1e-3}, {"p999_us", h.Percentile(0.999) * 1e-3},
          {"max_us", h.max_ns() * 1e-3},       {"count", h.count()}};
}

}  // namespace

nlohmann::ordered_json TaskStatsToJson(const TaskStats& s) {
  return {{"activations", s.activations},
          {"overruns", s.overruns},
          {"skipped", s.skipped},
          {"max_consecutive_overruns", s.max_consecutive_overruns},
          {"wake_latency", Json(s.wake_latency)},
          {"period_error", Json(s.period_error)},
          {"execution", Json(s.execution)}};
}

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
  out["samples"] = st.activations;
  out["overruns"] = st.overruns;
  out["policy"] = task.realtime() ? "fifo" : "other";
  out["priority"] = task.realtime() ? plan.priority : 0;
  out["cpu"] = o.cpu;
  out["memory_locked"] = o.lock_memory && lock_message.empty();
  out["kernel"] = cap.kernel;
  out["preempt_rt"] = cap.preempt_rt;
  out["latency_us"] = Brief(st.wake_latency);
  out["period_error_us"] = Brief(st.period_error);
  out["exec_us"] = Brief(st.execution);
  out["task"] = TaskStatsToJson(st);  // the same with counts, as in diffctl run's summary
  std::cout << out.dump(2) << '\n';
  return 0;
}

}  // namespace diffctl
