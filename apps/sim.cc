#include "apps/sim.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/output_path.h"
#include "apps/progress.h"
#include "config/scenario.h"
#include "io/log_writer.h"
#include "io/report.h"
#include "io/summary_json.h"
#include "runtime/background_sink.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

// Mean, min, max, sample standard deviation and median of one metric over
// the runs, in this key order (scripts read the first three by position).
// A run without the metric (null) makes mean, std and median null; std is
// null for a single run too.
nlohmann::ordered_json Spread(std::vector<double> v) {
  const auto n = static_cast<double>(v.size());
  double sum = 0.0, lo = INFINITY, hi = -INFINITY;
  bool missing = false;
  for (const double x : v) {
    sum += x;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    missing = missing || std::isnan(x);
  }
  const double mean = sum / n;
  double ss = 0.0;
  for (const double x : v) ss += (x - mean) * (x - mean);
  const double sd = v.size() > 1 ? std::sqrt(ss / (n - 1.0)) : NAN;  // undefined for one run
  double median = NAN;
  if (!missing) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    median = v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  }
  return {{"mean", mean}, {"min", lo}, {"max", hi}, {"std", sd}, {"median", median}};
}

// The summaries of `seeds` consecutive seeds (from the scenario's), run on
// `jobs` threads (0: all cores), indexed by seed so that they do not depend
// on the threads; throws the lowest failing seed's error.
std::vector<nlohmann::ordered_json> RunEverySeed(const Scenario& scenario, int seeds, int jobs,
                                                 ProgressBar* bar) {
  const auto count = static_cast<std::size_t>(seeds);
  std::vector<nlohmann::ordered_json> results(count);
  std::vector<std::exception_ptr> errors(count);
  std::atomic<int> next{0}, done{0};
  auto work = [&] {
    for (int i = next++; i < seeds; i = next++) {
      try {
        Scenario s = scenario;
        s.seed = scenario.seed + static_cast<std::uint64_t>(i);
        results[static_cast<std::size_t>(i)] = SummaryToJson(RunLockstep(s, nullptr));
      } catch (...) {
        errors[static_cast<std::size_t>(i)] = std::current_exception();
      }
      bar->Update(++done, seeds);
    }
  };
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const unsigned workers = std::min<unsigned>(jobs > 0 ? static_cast<unsigned>(jobs) : cores,
                                              static_cast<unsigned>(seeds));
  std::vector<std::thread> threads;
  for (unsigned w = 0; w < workers; ++w) threads.emplace_back(work);
  for (std::thread& t : threads) t.join();
  bar->Finish();
  for (std::size_t i = 0; i < count; ++i) {
    if (!errors[i]) continue;
    try {
      std::rethrow_exception(errors[i]);
    } catch (const std::exception& e) {
      throw std::runtime_error(fmt::format("seed {}: {}", scenario.seed + i, e.what()));
    }
  }
  return results;
}

// For every top-level numeric field of the summaries, its spread over the
// runs (nested objects and arrays are left out), after the runs and seeds.
nlohmann::ordered_json SpreadOfRuns(const std::vector<nlohmann::ordered_json>& results,
                                    std::uint64_t first_seed) {
  nlohmann::ordered_json out;
  out["runs"] = results.size();
  out["seeds"] = {first_seed, first_seed + results.size() - 1};
  for (const auto& [key, value] : results.front().items()) {
    if (!value.is_number()) continue;
    std::vector<double> v;
    v.reserve(results.size());
    for (const auto& r : results) v.push_back(r[key].is_number() ? r[key].get<double>() : NAN);
    out[key] = Spread(std::move(v));
  }
  return out;
}

ProgressMode ProgressModeOf(const SimOptions& o) {
  if (o.progress) return ProgressMode::kOn;
  if (o.no_progress || o.quiet) return ProgressMode::kOff;
  return ProgressMode::kAuto;  // a terminal, a run over 0.3 s
}

// The summary to --summary and, unless quiet, to stdout.
void Publish(const SimOptions& o, const std::string& summary_path,
             const nlohmann::ordered_json& json) {
  if (!summary_path.empty()) WriteSummaryFile(summary_path, json);
  if (!o.quiet) std::cout << json.dump(2) << '\n';
}

// --seeds N: N runs and the spread of their metrics.
int RunSeedBatch(const SimOptions& o, const Scenario& scenario) {
  if (!o.log_path.empty()) throw std::runtime_error("--log writes one run: not with --seeds");
  if (!o.summary_path.empty()) MakeParentFolders(o.summary_path, "summary");
  ProgressBar bar(ProgressModeOf(o), ProgressUnit::kRuns);
  const std::vector<nlohmann::ordered_json> results = RunEverySeed(scenario, o.seeds, o.jobs, &bar);
  Publish(o, o.summary_path, SpreadOfRuns(results, scenario.seed));
  return 0;
}

// The gains chosen, once, on stderr (the whole reasoning is in the summary).
void PrintGains(const RunSummary& summary) {
  for (const std::string& line : summary.gain_design) {
    if (line.starts_with("ω_n =") || line.starts_with("gains:")) {
      fmt::print(stderr, "diffctl: gains: {}\n", line);
    } else if (line.starts_with("note: ")) {
      fmt::print(stderr, "diffctl: {}\n", line);
    }
  }
}

// Where one run's summary goes: --summary, or beside the log as its
// companion (X.csv -> X.json), as `diffctl run` does, for `diffctl report`.
std::string SummaryPathOf(const SimOptions& o) {
  if (!o.summary_path.empty() || o.log_path.empty()) return o.summary_path;
  const std::string companion = CompanionSummaryPath(o.log_path);
  return companion == o.log_path ? std::string() : companion;
}

// One run, with its log formatted and written on a second thread beside it.
int RunOnce(const SimOptions& o, const Scenario& scenario) {
  // Both folders before the run: a missing one is not found after it.
  if (!o.log_path.empty()) MakeParentFolders(o.log_path, "log");
  const std::string summary_path = SummaryPathOf(o);
  if (!summary_path.empty()) MakeParentFolders(summary_path, "summary");
  std::unique_ptr<CsvLogWriter> log;
  std::unique_ptr<BackgroundSink> background;
  if (!o.log_path.empty()) {
    log = std::make_unique<CsvLogWriter>(o.log_path);
    background = std::make_unique<BackgroundSink>(log.get());
  }
  ProgressBar bar(ProgressModeOf(o), ProgressUnit::kSimSeconds);
  LockstepOptions hooks;
  if (bar.enabled()) {  // no hook at all otherwise
    hooks.progress = [&bar](double sim_s, double total_s) { bar.Update(sim_s, total_s); };
  }
  const RunSummary summary = RunLockstep(scenario, background.get(), hooks);
  bar.Finish();
  if (!o.quiet) PrintGains(summary);
  if (log) log->Close();
  Publish(o, summary_path, SummaryToJson(summary));
  for (const std::string& r : summary.rejections) fmt::print(stderr, "diffctl: rejected: {}\n", r);
  return 0;
}

}  // namespace

int RunSim(const SimOptions& o) {
  const Scenario scenario = LoadScenarioFile(o.scenario_path, o.overrides);
  for (const std::string& w : scenario.warnings) fmt::print(stderr, "diffctl: note: {}\n", w);
  return o.seeds >= 1 ? RunSeedBatch(o, scenario) : RunOnce(o, scenario);
}

}  // namespace diffctl
