// diffctl: the command-line interface. Subcommands only wire parts together.
#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "config/scenario.h"
#include "apps/progress.h"
#include "apps/report.h"
#include "apps/rt_bench.h"
#include "apps/replay.h"
#include "apps/send.h"
#include "apps/run.h"
#include "apps/tune.h"
#include "io/log_writer.h"
#include "io/summary_json.h"
#include "runtime/background_sink.h"
#include "runtime/lockstep.h"

namespace {

struct SimOptions {
  std::string scenario_path;
  std::vector<std::string> overrides;
  std::string log_path, summary_path;
  bool quiet = false;
  int seeds = 0;  // 0: one ordinary run; N >= 1 (--seeds N): N runs and their spread
  int jobs = 0;   // 0: all cores
  bool progress = false, no_progress = false;
};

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

// Runs the scenario with `seeds` consecutive seeds (from its own) on `jobs`
// threads (0: all cores) and returns, for every top-level numeric field of
// the summary, its spread over the runs (Spread), and the runs' seeds.
// Results are indexed by seed, so they do not depend on the threads.
nlohmann::ordered_json RunSeeds(const diffctl::Scenario& scenario, int seeds, int jobs,
                                diffctl::ProgressBar* bar) {
  const auto count = static_cast<size_t>(seeds);
  std::vector<nlohmann::ordered_json> results(count);
  std::vector<std::exception_ptr> errors(count);
  std::atomic<int> next{0}, done{0};
  auto work = [&] {
    for (int i = next++; i < seeds; i = next++) {
      try {
        diffctl::Scenario s = scenario;
        s.seed = scenario.seed + static_cast<std::uint64_t>(i);
        results[static_cast<size_t>(i)] = diffctl::SummaryToJson(diffctl::RunLockstep(s, nullptr));
      } catch (...) {
        errors[static_cast<size_t>(i)] = std::current_exception();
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
  for (size_t i = 0; i < count; ++i) {  // the lowest failing seed's error, whatever the threads did
    if (!errors[i]) continue;
    try {
      std::rethrow_exception(errors[i]);
    } catch (const std::exception& e) {
      throw std::runtime_error(fmt::format("seed {}: {}", scenario.seed + i, e.what()));
    }
  }
  nlohmann::ordered_json out;
  out["runs"] = seeds;
  out["seeds"] = {scenario.seed, scenario.seed + static_cast<std::uint64_t>(seeds) - 1};
  for (const auto& [key, value] : results.front().items()) {
    if (!value.is_number()) continue;  // nested objects and arrays are left out
    std::vector<double> v;
    v.reserve(count);
    for (const auto& r : results) v.push_back(r[key].is_number() ? r[key].get<double>() : NAN);
    out[key] = Spread(std::move(v));
  }
  return out;
}

int RunSim(const SimOptions& o) {
  const diffctl::Scenario scenario = diffctl::LoadScenarioFile(o.scenario_path, o.overrides);
  for (const std::string& w : scenario.warnings) fmt::print(stderr, "diffctl: note: {}\n", w);
  diffctl::ProgressMode progress_mode = diffctl::ProgressMode::kAuto;  // a terminal, over 0.3 s
  if (o.progress) {
    progress_mode = diffctl::ProgressMode::kOn;
  } else if (o.no_progress || o.quiet) {
    progress_mode = diffctl::ProgressMode::kOff;
  }
  if (o.seeds >= 1) {
    if (!o.log_path.empty()) throw std::runtime_error("--log writes one run: not with --seeds");
    diffctl::ProgressBar bar(progress_mode, diffctl::ProgressUnit::kRuns);
    const nlohmann::ordered_json json = RunSeeds(scenario, o.seeds, o.jobs, &bar);
    if (!o.summary_path.empty()) diffctl::WriteSummaryFile(o.summary_path, json);
    if (!o.quiet) std::cout << json.dump(2) << '\n';
    return 0;
  }
  // The log is formatted and written on a second thread beside the run.
  std::unique_ptr<diffctl::CsvLogWriter> log;
  std::unique_ptr<diffctl::BackgroundSink> background;
  if (!o.log_path.empty()) {
    log = std::make_unique<diffctl::CsvLogWriter>(o.log_path);
    background = std::make_unique<diffctl::BackgroundSink>(log.get());
  }
  diffctl::ProgressBar bar(progress_mode, diffctl::ProgressUnit::kSimSeconds);
  diffctl::LockstepOptions hooks;
  if (bar.enabled()) {  // no hook at all otherwise
    hooks.progress = [&bar](double sim_s, double total_s) { bar.Update(sim_s, total_s); };
  }
  const diffctl::RunSummary summary = diffctl::RunLockstep(scenario, background.get(), hooks);
  bar.Finish();
  if (!o.quiet) {  // the gains chosen, once (the whole reasoning is in the summary)
    for (const std::string& line : summary.gain_design) {
      if (line.starts_with("ω_n =") || line.starts_with("gains:")) {
        fmt::print(stderr, "diffctl: gains: {}\n", line);
      } else if (line.starts_with("note: ")) {
        fmt::print(stderr, "diffctl: {}\n", line);
      }
    }
  }
  if (log) log->Close();
  const nlohmann::ordered_json json = diffctl::SummaryToJson(summary);
  if (!o.summary_path.empty()) diffctl::WriteSummaryFile(o.summary_path, json);
  if (!o.quiet) std::cout << json.dump(2) << '\n';
  for (const std::string& r : summary.rejections) fmt::print(stderr, "diffctl: rejected: {}\n", r);
  return 0;
}

// An option's count, 1..max, with an error that says what it counts.
CLI::Validator CountOf(const std::string& what, int max) {
  return CLI::Validator(
      [what, max](std::string& value) -> std::string {
        int n = 0;
        const char* end = value.data() + value.size();
        const auto [p, ec] = std::from_chars(value.data(), end, n);
        if (ec == std::errc() && p == end && n >= 1 && n <= max) return {};
        return fmt::format("{} must be a whole number from 1 to {}, got '{}'", what, max, value);
      },
      fmt::format("INT in [1 - {}]", max));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "diffctl: real-time motion controller for differential-drive mobile robots.\n"
      "Plans virtual points, tracks them with a Lyapunov (Kanayama) law, and runs on a\n"
      "built-in simulated robot. Math: docs/math.md; config keys: docs/config.md."};
  app.set_version_flag("--version", std::string("diffctl ") + DIFFCTL_VERSION);
  app.require_subcommand(1);

  SimOptions sim_options;
  CLI::App* sim = app.add_subcommand("sim",
                                     "Run a scenario in lockstep (simulated time, deterministic) "
                                     "and print its summary as JSON.");
  sim->add_option("scenario", sim_options.scenario_path, "Scenario file (YAML, see docs/config.md)")
      ->required()
      ->check(CLI::ExistingFile);
  sim->add_option("--log", sim_options.log_path,
                  "Write the per-cycle log (CSV, docs/log.md) to FILE.csv");
  sim->add_option("--summary", sim_options.summary_path,
                  "Write the summary (JSON, docs/log.md) to FILE.json");
  sim->add_option(
      "--set", sim_options.overrides,
      "Override a key of the scenario or its config, SECTION.KEY=VALUE (VALUE in YAML), "
      "e.g. --set controller.adaptive=false --set plant.mass_scale=1.5; also the top-level "
      "duration, seed, commands and events, which replace the file's (--set 'events=[]': "
      "without its disturbances); repeatable, applied after the file, checked like the file");
  sim->add_flag("-q,--quiet", sim_options.quiet,
                "Do not print the summary on stdout (nor the gains on stderr); no progress bar "
                "unless --progress");
  sim->add_option("--seeds", sim_options.seeds,
                  "Run N consecutive seeds (from the scenario's) in parallel and summarise each "
                  "top-level numeric metric by its mean, min, max, std (sample standard deviation) "
                  "and median over the runs; nested fields (ekf_final_bias.*, "
                  "ekf_final_bias_sigma.*, theta_final, final_pose) are left out; std is null "
                  "for N = 1. Not with --log")
      ->check(CountOf("the number of runs", 100000));
  sim->add_option("--jobs", sim_options.jobs,
                  "With --seeds: run at most J seeds at a time (default: all cores); the results "
                  "do not depend on it")
      ->check(CountOf("the number of threads", 4096));
  CLI::Option* progress_flag =
      sim->add_flag("--progress", sim_options.progress,
                    "Always show progress on stderr: simulated time done/total, percent, "
                    "realtime factor and ETA (with --seeds: runs done/N). On a terminal one line "
                    "redrawn at most 10 times a second, otherwise plain lines, at most one a "
                    "second, and the final one (100 %). Default: only when stderr is a terminal, "
                    "the run takes over 0.3 s and not -q");
  sim->add_flag("--no-progress", sim_options.no_progress, "Never show progress")
      ->excludes(progress_flag);

  diffctl::TuneOptions tune_options;
  CLI::App* tune = app.add_subcommand(
      "tune",
      "Print the derived gains with their reasoning and a predicted step response; with "
      "--scenario also the measured one, with --search a bounded search (docs/tuning.md).");
  tune->add_option("--config", tune_options.config_path, "Robot config (profiles/*.yaml)")
      ->check(CLI::ExistingFile);
  tune->add_option("--scenario", tune_options.scenario_path,
                   "Scenario to run in lockstep: measured vs predicted")
      ->check(CLI::ExistingFile);
  tune->add_option("--set", tune_options.overrides,
                   "Override a key of the scenario, SECTION.KEY=VALUE (as for sim)");
  tune->add_flag("--search", tune_options.search,
                 "Search bandwidth and damping on the scenario (seeds in parallel) and print a "
                 "config snippet");
  tune->add_option("--seeds", tune_options.seeds, "Seeds per candidate of --search")
      ->check(CLI::Range(1, 1000));

  diffctl::RunOptions run_options;
  CLI::App* run = app.add_subcommand(
      "run",
      "Run the controller in real time on the simulated robot (periodic SCHED_FIFO tasks; "
      "Ctrl-C stops it with the log flushed and the timing summary printed).");
  run->add_option("--config", run_options.config_path,
                  "Robot config (default: the built-in defaults, the chapter's robot)")
      ->check(CLI::ExistingFile);
  run->add_option("--script", run_options.script_path,
                  "Play this scenario's robot, camera, commands and events in real time")
      ->check(CLI::ExistingFile);
  run->add_option("--set", run_options.overrides, "Override a key, SECTION.KEY=VALUE (as for sim)");
  run->add_option("--log", run_options.log_path, "Write the per-cycle log (CSV, docs/log.md)");
  run->add_option("--summary", run_options.summary_path,
                  "Write the run's summary and per-task timing statistics (JSON; default with "
                  "--log: beside the log, X.csv -> X.json)");
  run->add_option("--duration", run_options.duration_s, "Stop after S seconds (default: Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  run->add_flag("-q,--quiet", run_options.quiet, "No status lines (the addresses are still printed)");
  run->add_option("--listen", run_options.listen,
                  "Command server address HOST:PORT (default 127.0.0.1:7070; port 0: any free "
                  "port). Off loopback it needs --token or --token-file");
  run->add_flag("--no-listen", run_options.no_listen, "No TCP command server");
  run->add_option("--http", run_options.http,
                  "The web page and its WebSocket /ws, HOST:PORT (default 127.0.0.1:8080; port 0: "
                  "any free port)");
  run->add_flag("--no-http", run_options.no_http, "No web page");
  run->add_option("--web-root", run_options.web_root,
                  "Directory of the page's files (default: the repository's web/dist)");
  run->add_option("--telemetry-rate", run_options.telemetry_rate_hz,
                  "Telemetry frames a second on /ws (default 30)")
      ->check(CLI::Range(0.1, 1000.0));
  run->add_option("--token", run_options.token,
                  "Token every client must send first ({\"cmd\": \"auth\", \"token\": ...}); "
                  "visible to other users in ps: prefer --token-file");
  run->add_option("--token-file", run_options.token_file, "File whose first line is the token")
      ->check(CLI::ExistingFile);

  diffctl::RtBenchOptions rt_options;
  CLI::App* rt_bench = app.add_subcommand(
      "rt-bench",
      "Run the periodic-task mechanism alone and print its wake-up latency, period error and "
      "overruns as JSON (compare with cyclictest).");
  rt_bench->add_option("--rate", rt_options.rate_hz, "Activation rate [Hz]")
      ->check(CLI::Range(0.1, 100000.0));
  rt_bench->add_option("--seconds", rt_options.seconds, "How long [s]")
      ->check(CLI::Range(0.01, 86400.0));
  rt_bench
      ->add_option("--policy", rt_options.policy, "Scheduling policy: fifo (SCHED_FIFO) or other")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, diffctl::SchedulingPolicy>{
              {"fifo", diffctl::SchedulingPolicy::kFifo}, {"other", diffctl::SchedulingPolicy::kOther}},
          CLI::ignore_case));
  rt_bench->add_option("--priority", rt_options.priority, "SCHED_FIFO priority 1-99 (0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99));
  rt_bench->add_option("--cpu", rt_options.cpu, "Pin to this CPU (-1: none)")
      ->check(CLI::Range(-1, 1023));
  bool no_mlock = false;
  rt_bench->add_flag("--no-mlock", no_mlock, "Do not lock memory (mlockall)");

  diffctl::SendOptions send_options;
  CLI::App* send = app.add_subcommand(
      "send",
      "Send one command to a running `diffctl run` and print the reply (exit 1 on an error reply, "
      "2 when the server cannot be reached). Commands:\n" + diffctl::SendUsage());
  send->add_option("--to", send_options.to, "Server address HOST:PORT (default 127.0.0.1:7070)");
  send->add_option("--token", send_options.token, "Token, when the server requires one");
  send->add_option("--token-file", send_options.token_file, "File whose first line is the token")
      ->check(CLI::ExistingFile);
  send->add_option("--json", send_options.json, "Send this raw request line instead of COMMAND ARGS");
  send->add_option("--timeout", send_options.timeout_s, "Seconds to wait for the connection and the reply")
      ->check(CLI::Range(0.01, 3600.0));
  send->add_flag("--raw", send_options.raw, "Print the reply line as it came (JSON)");
  send->add_option("command", send_options.words, "COMMAND ARGS... (see above)");
  send->allow_extras(false);
  send->positionals_at_end(false);

  diffctl::ReportCliOptions report_options;
  CLI::App* report = app.add_subcommand(
      "report", "Write one self-contained HTML page of plots of a log (and of its summary: "
                "--summary, or X.json beside X.csv); docs/report.md.");
  report->add_option("log", report_options.log_path, "Log (CSV, docs/log.md)")->required();
  report->add_option("-o,--output", report_options.output_path, "The page to write (HTML)")
      ->required();
  report->add_option("--title", report_options.title, "Title (default: from the log's name)");
  report->add_option("--summary", report_options.summary_path,
                     "Summary JSON of `diffctl sim --summary` or `diffctl run` (default: the "
                     "log's companion X.json when it exists)");
  report->add_flag("--no-summary", report_options.no_summary, "Ignore the companion summary");
  report->add_flag("-q,--quiet", report_options.quiet, "No line about the page on stderr");

  diffctl::ReplayOptions replay_options;
  CLI::App* replay = app.add_subcommand(
      "replay", "Serve the web page driven by a recorded log (docs/telemetry.md): a timeline to seek, "
                "pause and change the speed; Ctrl-C stops.");
  replay->add_option("log", replay_options.log_path, "The log (CSV, from sim --log or run --log)")
      ->required()
      ->check(CLI::ExistingFile);
  replay->add_option("--config", replay_options.config_path,
                     "The robot's config, for the field and the robot's size (default: built-in)")
      ->check(CLI::ExistingFile);
  replay->add_option("--http", replay_options.http, "Address HOST:PORT (default 127.0.0.1:8080; 0: any free port)");
  replay->add_option("--web-root", replay_options.web_root, "Directory of the page's files (default: web/dist)");
  replay->add_option("--token", replay_options.token, "Token the page must send first");
  replay->add_option("--token-file", replay_options.token_file, "File whose first line is the token")
      ->check(CLI::ExistingFile);
  replay->add_option("--speed", replay_options.speed, "Playback speed at the start (0 paused; default 1)")
      ->check(CLI::Range(0.0, 100.0));
  replay->add_flag("--loop", replay_options.loop, "Start again at the end");
  replay->add_option("--duration", replay_options.duration_s, "Stop after S seconds (default: Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));

  std::string check_path;
  CLI::App* check =
      app.add_subcommand("check", "Validate a config or scenario file and report the first error.");
  check->add_option("file", check_path, "Config (profiles/*.yaml) or scenario file")
      ->required()
      ->check(CLI::ExistingFile);
  bool check_config = false;
  check->add_flag("--config", check_config, "Treat the file as a robot config, not a scenario");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (tune->parsed()) return diffctl::RunTune(tune_options);
    if (send->parsed()) return diffctl::RunSend(send_options);
    if (replay->parsed()) return diffctl::RunReplay(replay_options);
    if (report->parsed()) return diffctl::RunReport(report_options);
    if (run->parsed()) return diffctl::RunRealtime(run_options);
    if (rt_bench->parsed()) {
      rt_options.lock_memory = !no_mlock;
      return diffctl::RunRtBench(rt_options);
    }
    if (sim->parsed()) return RunSim(sim_options);
    if (check->parsed()) {
      if (check_config) {
        diffctl::LoadConfigFile(check_path);
      } else {
        const diffctl::Scenario s = diffctl::LoadScenarioFile(check_path);
        for (const std::string& w : s.warnings) fmt::print(stderr, "diffctl: note: {}\n", w);
      }
      fmt::print("{}: ok\n", check_path);
      return 0;
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "diffctl: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
