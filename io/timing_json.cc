#include "io/timing_json.h"

namespace diffctl {
namespace {

nlohmann::ordered_json Json(const Histogram& h) {
  return {{"min_us", h.min_ns() * 1e-3},         {"mean_us", h.mean_ns() * 1e-3},
          {"p99_us", h.Percentile(0.99) * 1e-3}, {"p999_us", h.Percentile(0.999) * 1e-3},
          {"max_us", h.max_ns() * 1e-3},         {"count", h.count()}};
}

}  // namespace

nlohmann::ordered_json HistogramBriefJson(const Histogram& h) {
  return {{"min", h.min_ns() * 1e-3},
          {"mean", h.mean_ns() * 1e-3},
          {"p99", h.Percentile(0.99) * 1e-3},
          {"p999", h.Percentile(0.999) * 1e-3},
          {"max", h.max_ns() * 1e-3}};
}

nlohmann::ordered_json TaskStatsToJson(const TaskStats& s) {
  return {{"activations", s.activations.value()},
          {"overruns", s.overruns.value()},
          {"skipped", s.skipped.value()},
          {"max_consecutive_overruns", s.max_consecutive_overruns.value()},
          {"wake_latency", Json(s.wake_latency)},
          {"period_error", Json(s.period_error)},
          {"execution", Json(s.execution)}};
}

}  // namespace diffctl
