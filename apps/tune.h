// `diffctl tune`: the derived gains with their reasoning, the predicted step,
// and with a scenario the measured one or a bounded search (docs/tuning.md).
#pragma once

#include <string>
#include <vector>

namespace diffctl {

struct TuneOptions {
  std::string config_path;    // a robot config; empty: built-in defaults (or the scenario's)
  std::string scenario_path;  // run this scenario; empty: none
  std::vector<std::string> overrides;  // --set, applied to the scenario
  bool search = false;
  int seeds = 1;
};

/// Prints to stdout (the progress bar of --search to stderr when it is a
/// terminal). Returns the exit code; throws ConfigError / runtime_error.
int RunTune(const TuneOptions& options);

}  // namespace diffctl
