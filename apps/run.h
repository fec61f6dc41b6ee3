// `diffctl run` (DESIGN.md §4): the controller in real time on the simulated
// robot, optionally playing a scenario's commands; Ctrl-C / SIGTERM stop it
// with the log flushed and the timing summary printed.
#pragma once

#include <string>
#include <vector>

namespace diffctl {

struct RunOptions {
  std::string config_path;  // robot config; empty: the built-in defaults (the chapter's rac robot)
  std::string script_path;  // a scenario whose robot, camera and commands to play; empty: none
  std::vector<std::string> overrides;  // --set
  std::string log_path;
  std::string summary_path;
  double duration_s = 0.0;  // 0: until Ctrl-C
  bool quiet = false;
};

int RunRealtime(const RunOptions& options);

}  // namespace diffctl
