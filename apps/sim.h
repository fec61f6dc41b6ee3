// `diffctl sim SCENARIO`: a scenario in lockstep (one thread, simulated time,
// deterministic), its summary as JSON on stdout; `--log` writes the per-cycle
// log, `--seeds N` runs N seeds and summarises each metric's spread.
#pragma once

#include <string>
#include <vector>

namespace diffctl {

struct SimOptions {
  std::string scenario_path;
  std::vector<std::string> overrides;  // --set SECTION.KEY=VALUE
  std::string log_path;                // empty: no log
  std::string summary_path;            // empty: none (with --log: the log's companion X.json)
  bool quiet = false;
  int seeds = 0;  // 0: one ordinary run; N >= 1 (--seeds N): N runs and their spread
  int jobs = 0;   // 0: all cores
  bool progress = false, no_progress = false;
};

/// Runs the scenario as the options say. Returns the exit code; throws
/// ConfigError / std::runtime_error naming the file on a bad scenario or an
/// output that cannot be written.
int RunSim(const SimOptions& options);

}  // namespace diffctl
