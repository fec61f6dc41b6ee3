// A task's timing statistics as JSON (µs), for `diffctl run`'s summary,
// `diffctl rt-bench` and the `status` reply.
#pragma once

#include <nlohmann/json.hpp>

#include "runtime/timing_stats.h"

namespace diffctl {

/// {"activations", "overruns", "skipped", "max_consecutive_overruns",
///  "wake_latency", "period_error", "execution": {"min_us", "mean_us",
///  "p99_us", "p999_us", "max_us", "count"}}
nlohmann::ordered_json TaskStatsToJson(const TaskStats& stats);

/// {"min", "mean", "p99", "p999", "max"} in µs (rt-bench's short form).
nlohmann::ordered_json HistogramBriefJson(const Histogram& h);

}  // namespace diffctl
