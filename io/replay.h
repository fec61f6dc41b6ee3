// `diffctl replay LOG.csv`: a recorded log played back to the page as if it
// were live (docs/telemetry.md): a NodePort whose status is the log's row at
// the playback time, with seek and speed; commands are refused.
#pragma once

#include <chrono>
#include <string>

#include "core/params.h"
#include "io/log_reader.h"
#include "runtime/node_port.h"

namespace diffctl {

class ReplayPort final : public NodePort {
 public:
  /// `log` must outlive the port. Playback starts at the log's first row,
  /// at `speed` (0: paused), and stops at the last (or loops).
  ReplayPort(const LogTable& log, const Params& params, double speed = 1.0, bool loop = false);

  bool Submit(const Command&, std::span<const Waypoint>, std::int64_t, SubmitNote* = nullptr) override {
    return false;
  }
  void Halt(std::int64_t) override {}
  const LiveStatus& ReadStatus() override;
  const TaskStats& Stats(NodeTask) const override { return stats_; }
  const Histogram& CommandLatency() const override { return latency_; }
  std::span<const TimedCommand> ScriptCommands() const override { return {}; }
  const Params& params() const override { return params_; }
  bool ReplaySeek(double t_s) override;
  bool ReplaySpeed(double speed) override;

  double t_start() const { return t_start_; }
  double t_end() const { return t_end_; }
  /// The playback time now.
  double Now() const;
  /// Whether the log has the true pose (a simulation's).
  bool has_truth() const;

 private:
  using Clock = std::chrono::steady_clock;
  void Anchor(double t_s);

  const LogTable& log_;
  Params params_;
  double speed_;
  bool loop_;
  double t_start_ = 0.0, t_end_ = 0.0;
  double anchor_t_ = 0.0;
  Clock::time_point anchor_wall_;
  LiveStatus status_;
  TaskStats stats_;  // a log has no live timing
  Histogram latency_{0, 10'000, 1};
  // Columns.
  int t_, x_, y_, h_, xe_, ye_, he_, cov_[6], xr_, yr_, hr_, ex_, ey_, eh_, vr_, wr_, vd_, wd_, v_,
      w_, dl_, dr_, th_[4], vision_, mode_;
};

}  // namespace diffctl
