#include "apps/replay.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <thread>

#include <fmt/format.h>

#include "apps/run.h"
#include "config/scenario.h"
#include "io/command_server.h"
#include "io/log_reader.h"
#include "io/replay.h"

namespace diffctl {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnReplaySignal(int) { g_stop.store(true); }
}  // namespace

int RunReplay(const ReplayOptions& o) {
  const LogTable log = ReadLog(o.log_path);
  for (const std::string& w : log.warnings) fmt::print(stderr, "diffctl: warning: {}\n", w);
  if (log.rows() == 0) throw std::runtime_error(fmt::format("{}: the log has no rows", o.log_path));
  std::string text;
  if (!o.config_path.empty()) text = "config: " + o.config_path + "\n";
  const Scenario scenario = LoadScenarioText(text, "diffctl replay", ".");
  ReplayPort port(log, scenario.params, o.speed, o.loop);

  ServerOptions so;
  so.tcp = false;
  so.http = true;
  so.http_listen = ParseListenAddress(o.http);
  SetCommonServerOptions(o.web_root, o.telemetry_rate_hz, o.token, o.token_file, scenario.params, &so);
  so.source = "replay";
  so.simulated = port.has_truth();
  so.replay_t_start = port.t_start();
  so.replay_t_end = port.t_end();
  so.replay_file = o.log_path;
  so.replay_speed = o.speed;
  CommandServer server(so, scenario.params, &port);
  server.Start();
  fmt::print(stderr, "diffctl: replaying {} ({} rows, {:.1f} s .. {:.1f} s) at http://{}:{}/ (Ctrl-C stops)\n",
             o.log_path, log.rows(), port.t_start(), port.t_end(), so.http_listen.host, server.http_port());
  g_stop.store(false);
  std::signal(SIGINT, OnReplaySignal);
  std::signal(SIGTERM, OnReplaySignal);
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (o.duration_s > 0.0 &&
        std::chrono::steady_clock::now() - start > std::chrono::duration<double>(o.duration_s)) {
      break;
    }
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  server.Stop();
  const ServerCounters& c = server.counters();
  fmt::print("diffctl replay: {} frames sent ({} dropped), {} requests\n", c.frames_sent.load(),
             c.frames_dropped.load(), c.requests.load());
  return 0;
}

}  // namespace diffctl
