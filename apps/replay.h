// `diffctl replay LOG.csv` (docs/telemetry.md): the page driven by a recorded log, with
// a timeline (seek, pause, speed), on --http (default 127.0.0.1:8080).
#pragma once

#include <string>

namespace diffctl {

struct ReplayOptions {
  std::string log_path;
  std::string config_path;  // the robot's config (field, sizes); empty: the built-in defaults
  std::string http = "127.0.0.1:8080";
  std::string web_root;  // empty: the repository's web/dist
  std::string token, token_file;
  double speed = 1.0;
  bool loop = false;
  double duration_s = 0.0;  // 0: until Ctrl-C (tests stop it with this)
  double telemetry_rate_hz = 30.0;
};

int RunReplay(const ReplayOptions& options);

}  // namespace diffctl
