// The real-time node's door for a command server (io/command_server.h):
// validated commands in, the halt flag, and a live status out. Everything
// through lock-free mailboxes: the control task never waits for the network.
//
// One thread uses a port (the server's); the node serves it between
// NodeHooks::on_started and on_stopping (runtime/realtime_node.h).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "core/commands.h"
#include "core/control_cycle.h"
#include "core/message.h"
#include "config/scenario.h"
#include "core/planner.h"
#include "runtime/drive.h"
#include "runtime/pose_source.h"
#include "runtime/timing_stats.h"

namespace diffctl {

/// What `status` shows, published by the control task every cycle.
struct LiveStatus {
  double t_s = 0.0;  // since the node started
  std::int64_t published_ns = 0;  // CLOCK_MONOTONIC when the control task published it
  Pose2 estimate;
  std::array<double, 6> covariance{};
  Pose2 truth;  // the simulated robot's
  bool has_truth = false;
  MotionMode mode = MotionMode::kIdle;
  HaltReason halt_reason = HaltReason::kNone;
  TargetStatus target;
  Pose2 ref;         // the reference pose: the ghost or the current virtual point
  PoseError error;   // in the robot frame
  bool vision = false;  // a camera pose was fused in this cycle
  Twist2 reference, desired, measured;
  WheelPair<double> duty_pct;
  MracTheta theta{};
  std::int64_t cycles = 0;
  std::int64_t commands_accepted = 0;  // by the control cycle
  std::int64_t commands_rejected = 0;  // by the control cycle (validation, planner capacity)
  std::int64_t commands_discarded = 0; // queued before a halt
  std::int64_t watchdog_stops = 0;
  Message last_rejection;
  // For the page's scene: the planner's upcoming virtual points, and which
  // command was applied last (a script's by index, or a server's by seq).
  std::array<Pose2, Planner::kVirtualPointWindow> virtual_points{};
  int num_virtual_points = 0;
  std::uint64_t virtual_points_version = 0;
  std::uint64_t command_id = 0;  // changes with every accepted command
  std::int64_t last_script_command = -1;  // index into the script's commands
  std::int64_t last_port_command = -1;    // seq of the server's command
  bool last_from_port = false;            // which of the two was applied last
  bool has_link = false;                  // the drive is a motor board: its link's health
  LinkHealth link;
  bool has_poses = false;                 // a network pose source: its health
  PoseSourceHealth poses;
};

/// The node's tasks, for their timing statistics.
/// kScript plays a script's commands at their times; kLog writes the log.
enum class NodeTask { kControl, kSupervisor, kPhysics, kVision, kScript, kLog };
inline constexpr std::array<NodeTask, 6> kNodeTasks{NodeTask::kControl, NodeTask::kSupervisor,
                                                    NodeTask::kPhysics, NodeTask::kVision,
                                                    NodeTask::kScript, NodeTask::kLog};
const char* NodeTaskName(NodeTask task);

/// Why Submit refused a command, or what the sender should know of one it queued.
struct SubmitNote {
  Message error;    // Submit returned false
  Message warning;  // queued, but e.g. the path's curvature caps its speed far below v
};

class NodePort {
 public:
  virtual ~NodePort() = default;
  /// Queues a motion command (not halt: see Halt) with its points, which are
  /// copied. A follow_path is validated, fitted and profiled, a set_trajectory
  /// validated, here on the caller's thread (core/prepared.h), so that the
  /// control task only swaps it in. `arrival_ns` (CLOCK_MONOTONIC) is when
  /// its bytes arrived, for the command latency. false: the mailbox or the
  /// slots (planner.path_slots) are full, or the command is refused; nothing
  /// was queued, and `note` (may be null) says why.
  virtual bool Submit(const Command& command, std::span<const Waypoint> points,
                      std::int64_t arrival_ns, SubmitNote* note = nullptr) = 0;
  /// halt: honoured at the start of the next cycle; every command queued
  /// before it is discarded, those after it are applied after it.
  virtual void Halt(std::int64_t arrival_ns) = 0;
  /// The newest status the control task published.
  virtual const LiveStatus& ReadStatus() = 0;
  /// A task's statistics, live (relaxed reads; runtime/timing_stats.h).
  virtual const TaskStats& Stats(NodeTask task) const = 0;
  /// From a command's arrival to the duty written by the cycle that applied it.
  virtual const Histogram& CommandLatency() const = 0;
  /// The script's commands (LiveStatus::last_script_command indexes them).
  virtual std::span<const TimedCommand> ScriptCommands() const = 0;
  /// The robot and controller's parameters, the field.
  virtual const Params& params() const = 0;
  /// A replay's playback (io/replay.h); a live node refuses (false).
  virtual bool ReplaySeek(double /*t_s*/) { return false; }
  virtual bool ReplaySpeed(double /*speed*/) { return false; }
};

}  // namespace diffctl
