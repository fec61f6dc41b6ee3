// The real-time node (docs/architecture.md §3, docs/realtime.md): the control cycle on a hard
// periodic task of the highest priority, the supervisor every
// supervisor.period, the simulated robot's physics and vision tasks, a task
// that plays a script's commands at their times, and the log task at the
// lowest priority. Between them only lock-free mailboxes; the control task
// never waits, locks, allocates or makes a blocking call: when the log is
// slow its rows are dropped and counted.
//
// The same ControlCycle and Supervisor as the lockstep host
// (runtime/lockstep.h).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/scenario.h"
#include "core/control_cycle.h"
#include "runtime/lockstep.h"
#include "runtime/node_port.h"
#include "runtime/drive.h"
#include "runtime/periodic_task.h"
#include "runtime/pose_source.h"
#include "runtime/sim_robot.h"
#include "runtime/timing_stats.h"

namespace diffctl {

/// What the status callback sees, about once a second.
struct NodeStatus {
  double t_s = 0.0;
  Pose2 estimate, truth;
  MotionMode mode = MotionMode::kIdle;
  MracTheta theta{};
  HaltReason halt_reason = HaltReason::kNone;
  std::int64_t cycles = 0, overruns = 0;
  bool has_link = false;  // a motor board's link health
  LinkHealth link;
  bool has_poses = false;  // a network pose source's health
  PoseSourceHealth poses;
};

struct NodeSummary {
  double wall_s = 0.0;
  std::int64_t cycles = 0;
  std::int64_t log_rows = 0, log_dropped = 0;
  std::int64_t commands_sent = 0, commands_accepted = 0, commands_rejected = 0;
  std::int64_t frames_lost = 0;
  std::int64_t events_applied = 0;
  std::int64_t commands_from_port = 0;      // queued by a command server
  std::int64_t commands_discarded = 0;      // queued before a halt, dropped
  std::int64_t watchdog_stops = 0;
  Histogram command_latency{0, 10'000, 20'000};  // arrival → duty written, 0..200 ms at 10 µs
  bool halted_by_overruns = false;
  TaskStats control, supervisor, physics, vision, script, log;
  std::vector<std::string> messages;  // privilege and memory-lock notes, once each
  RealtimeCapability capability;
  bool realtime = false;  // the control task got SCHED_FIFO
  std::string final_mode;
  Pose2 final_estimate, final_truth;
  bool has_poses = false;  // a network pose source: its health at the end
  PoseSourceHealth poses;
  std::int64_t t0_ns = 0;  // CLOCK_MONOTONIC of t = 0 (the log's times are since then)
  Histogram fix_delay{0, 100'000, 5'000};  // a network fix's arrival → the cycle that fused it
};

/// Code the caller runs with the node.
struct NodeHooks {
  /// On the calling thread once every task runs: the port a command server
  /// uses (valid until on_stopping returns).
  std::function<void(NodePort& port)> on_started;
  /// On the calling thread before the tasks stop: stop using the port.
  std::function<void()> on_stopping;
  /// For tests: runs on the control task after cycle n (1, 2, ...), inside
  /// its measured execution time (a test makes the task overrun with it).
  std::function<void(std::int64_t n)> after_cycle;
};

/// The robot a node drives, in the manner of a hardware interface: the wheels
/// (encoder counts in, duties out) and the absolute pose source, both used
/// from the control task only; and, when the robot is the simulated one, its
/// world (runtime/sim_robot.h: physics and camera tasks, the true pose, the
/// events), which the node starts and stops with its own tasks.
struct NodeParts {
  Drive& drive;
  PoseSource& poses;
  SimRobot* sim = nullptr;
};

/// Runs the controller of `scenario` (params, commands played at their
/// times) in real time on `parts`. `log` (may be null) receives the rows on
/// the log task (true pose NaN without a simulation). Returns when `stop` is
/// set or after `duration_s` (≤ 0: only `stop`). `status` (may be empty) is
/// called on the calling thread about once a second. Drive::Activate runs
/// before the tasks start and Drive::Deactivate once the control task has
/// stopped, on every way out.
NodeSummary RunRealtimeNode(const Scenario& scenario, const NodeParts& parts, double duration_s,
                            CycleSink* log, const std::atomic<bool>& stop,
                            const std::function<void(const NodeStatus&)>& status = {},
                            const NodeHooks* hooks = nullptr);

/// The same on the simulated robot of `scenario` (its plant, camera and
/// events; `plant.model: kinematic` has no duties to apply: a message says so).
NodeSummary RunRealtimeNode(const Scenario& scenario, double duration_s, CycleSink* log,
                            const std::atomic<bool>& stop,
                            const std::function<void(const NodeStatus&)>& status = {},
                            const NodeHooks* hooks = nullptr);

}  // namespace diffctl
