#include "apps/run.h"

#include <csignal>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/rt_bench.h"
#include "config/scenario.h"
#include "io/log_writer.h"
#include "runtime/realtime_node.h"

namespace diffctl {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

void PrintTiming(const char* name, const TaskStats& s) {
  auto us = [](std::int64_t ns) { return ns * 1e-3; };
  fmt::print("  {:<10} {:>8} {:>9} {:>7}  {:>9.1f} {:>9.1f} {:>9.1f}  {:>9.1f} {:>9.1f}  {:>8.1f} {:>8.1f}\n",
             name, s.activations, s.overruns, s.skipped, us(s.wake_latency.min_ns()),
             s.wake_latency.mean_ns() * 1e-3, us(s.wake_latency.Percentile(0.99)),
             us(s.wake_latency.Percentile(0.999)), us(s.wake_latency.max_ns()),
             us(s.execution.Percentile(0.99)), us(s.execution.max_ns()));
}

}  // namespace

int RunRealtime(const RunOptions& o) {
  Scenario scenario;
  if (!o.script_path.empty()) {
    if (!o.config_path.empty()) {
      throw std::runtime_error("give --config or --script, not both (a script names its config)");
    }
    scenario = LoadScenarioFile(o.script_path, o.overrides);
  } else {
    // The robot alone: a scenario text with only its config.
    std::string text;
    if (!o.config_path.empty()) text = "config: " + o.config_path + "\n";
    scenario = LoadScenarioText(text, "diffctl run", ".", o.overrides);
  }
  for (const std::string& w : scenario.warnings) fmt::print(stderr, "diffctl: note: {}\n", w);

  std::unique_ptr<CsvLogWriter> log;
  if (!o.log_path.empty()) log = std::make_unique<CsvLogWriter>(o.log_path);
  g_stop.store(false);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  if (!o.quiet) {
    fmt::print(stderr, "diffctl: running {} in real time{} (Ctrl-C stops)\n",
               o.script_path.empty() ? "the simulated robot" : o.script_path,
               o.duration_s > 0.0 ? fmt::format(" for {} s", o.duration_s) : "");
  }
  auto status = [&](const NodeStatus& s) {
    if (o.quiet) return;
    fmt::print(stderr,
               "t {:7.1f} s  {:<8} estimate ({:+.3f}, {:+.3f}, {:+.3f})  truth ({:+.3f}, {:+.3f})  "
               "θ̂₁ {:.3g}  overruns {}\n",
               s.t_s, MotionModeName(s.mode), s.estimate.x, s.estimate.y, s.estimate.h, s.truth.x,
               s.truth.y, s.theta[0], s.overruns);
  };
  const NodeSummary sum = RunRealtimeNode(scenario, o.duration_s, log.get(), g_stop, status);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (log) log->Close();
  for (const std::string& m : sum.messages) fmt::print(stderr, "diffctl: warning: {}\n", m);

  fmt::print("diffctl run: {:.2f} s, {} control cycles, {} log rows ({} dropped), {} of {} commands "
             "accepted, {} events played, final mode {}\n",
             sum.wall_s, sum.cycles, sum.log_rows, sum.log_dropped, sum.commands_accepted,
             sum.commands_sent, sum.events_applied, sum.final_mode);
  fmt::print("control task: {}{}; kernel {}{}\n", sum.realtime ? "SCHED_FIFO" : "SCHED_OTHER",
             sum.halted_by_overruns ? ", halted by the overrun policy" : "", sum.capability.kernel,
             sum.capability.preempt_rt ? " (PREEMPT_RT)" : " (not PREEMPT_RT)");
  fmt::print("  {:<10} {:>8} {:>9} {:>7}  {:>9} {:>9} {:>9}  {:>9} {:>9}  {:>8} {:>8}\n", "task",
             "runs", "overruns", "skipped", "wake min", "mean", "p99", "p99.9", "max", "exec p99",
             "max");
  fmt::print("  {:<10} {:>8} {:>9} {:>7}  {:>9} {:>9} {:>9}  {:>9} {:>9}  {:>8} {:>8}\n", "", "", "",
             "", "[µs]", "", "", "", "", "[µs]", "");
  PrintTiming("control", sum.control);
  PrintTiming("supervisor", sum.supervisor);
  PrintTiming("physics", sum.physics);
  PrintTiming("vision", sum.vision);
  PrintTiming("command", sum.script);
  PrintTiming("telemetry", sum.log);

  // The summary goes to --summary, or beside the log as its companion (X.csv → X.json).
  std::string summary_path = o.summary_path;
  if (summary_path.empty() && !o.log_path.empty()) {
    const std::size_t dot = o.log_path.rfind('.');
    summary_path = (dot == std::string::npos || o.log_path.find('/', dot) != std::string::npos
                        ? o.log_path
                        : o.log_path.substr(0, dot)) +
                   ".json";
  }
  if (!summary_path.empty()) {
    nlohmann::ordered_json j;
    j["wall_s"] = sum.wall_s;
    j["cycles"] = sum.cycles;
    j["log_rows"] = sum.log_rows;
    j["log_dropped"] = sum.log_dropped;
    j["commands_sent"] = sum.commands_sent;
    j["commands_accepted"] = sum.commands_accepted;
    j["commands_rejected"] = sum.commands_rejected;
    j["frames_lost"] = sum.frames_lost;
    j["events_applied"] = sum.events_applied;
    j["halted_by_overruns"] = sum.halted_by_overruns;
    j["realtime"] = sum.realtime;
    j["preempt_rt"] = sum.capability.preempt_rt;
    j["kernel"] = sum.capability.kernel;
    j["messages"] = sum.messages;
    j["final_mode"] = sum.final_mode;
    j["final_estimate"] = {sum.final_estimate.x, sum.final_estimate.y, sum.final_estimate.h};
    j["final_truth"] = {sum.final_truth.x, sum.final_truth.y, sum.final_truth.h};
    j["timing"] = {{"control", TaskStatsToJson(sum.control)},
                   {"supervisor", TaskStatsToJson(sum.supervisor)},
                   {"physics", TaskStatsToJson(sum.physics)},
                   {"vision", TaskStatsToJson(sum.vision)},
                   {"command", TaskStatsToJson(sum.script)},
                   {"telemetry", TaskStatsToJson(sum.log)}};
    std::ofstream out(summary_path);
    out << j.dump(2) << '\n';
    if (!out) throw std::runtime_error(fmt::format("cannot write the summary '{}'", summary_path));
  }
  return 0;
}

}  // namespace diffctl
