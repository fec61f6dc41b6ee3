// `diffctl rt-bench`: the periodic-task mechanism alone (docs/realtime.md): one
// task with an empty body at the given rate and priority, its wake-up
// latency, period error and overruns as JSON, comparable with cyclictest.
#pragma once

#include "core/params.h"

namespace diffctl {

struct RtBenchOptions {
  double rate_hz = 1000.0;
  double seconds = 10.0;
  SchedulingPolicy policy = SchedulingPolicy::kFifo;
  int priority = 80;  // SCHED_FIFO priority; 0: SCHED_OTHER
  int cpu = -1;       // pin to this CPU; -1: no pinning
  bool lock_memory = true;
};

int RunRtBench(const RtBenchOptions& options);

}  // namespace diffctl
