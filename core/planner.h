// The planner: turns the active command into the reference the tracking law
// follows — a continuously moving "ghost" (planner.mode: ghost) or the
// chapter's discrete virtual points (planner.mode: chapter) — and exposes the
// virtual points for display. docs/math.md §3, §9, §10 P1–P2.
//
// Memory for the longest path and trajectory is allocated in the
// constructor; Accept() and Step() never allocate.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "core/commands.h"
#include "core/params.h"
#include "core/path_plan.h"
#include "core/path_profile.h"
#include "core/profile.h"
#include "core/spline.h"
#include "core/types.h"

namespace diffctl {

/// What the robot is doing, as shown in `status` and the log's `mode` column.
enum class MotionMode : std::uint8_t {
  kIdle,             // no command yet
  kHalted,           // halt (or an abort): v_c = ω_c = 0
  kVelocity,         // set_velocity
  kAngularVelocity,  // set_angular_velocity
  kPoint,            // set_point, on the way
  kTrajectory,       // set_trajectory, on the way
  kPath,             // follow_path, on the way
  kHold,             // after the last target: regulating to it
};
const char* MotionModeName(MotionMode mode);

/// Why the robot is halted (MotionMode::kHalted), as `status` shows it.
enum class HaltReason : std::uint8_t {
  kNone,      // not halted
  kCommand,   // a halt command
  kAborted,   // the supervisor aborted a target (not arrived in time, stalled)
  kWatchdog,  // a watched velocity command was not renewed within supervisor.command_timeout
  kOverruns,  // the control task's overrun policy (runtime.overrun_policy: halt)
  kFault,     // a non-finite value in the cycle
  kLinkLost,  // the motor board's link is silent (runtime/drive.h Drive::Lost)
};
const char* HaltReasonName(HaltReason reason);

/// What kind of motion the reference is (for metrics and display).
enum class ReferenceKind : std::uint8_t { kNone, kHold, kTurn, kLine, kArc, kPath, kPoints };

/// The reference of one control cycle.
struct Reference {
  ReferenceKind kind = ReferenceKind::kNone;
  Pose2 pose;         // q_d: the ghost or the current virtual point
  Twist2 twist;       // (v_r, ω_r)
  Twist2 accel;       // (v̇_r, ω̇_r), one-tick-ahead difference (docs/math.md §10 P3)
  bool track = true;  // false: halted, the law is bypassed and (v_c, ω_c) = 0
};

/// The target the supervisor watches.
struct TargetStatus {
  bool active = false;         // a set_point / set_trajectory / follow_path target exists
  int index = 0;               // which target of the command
  int count = 0;               // how many targets the command has
  Waypoint target;             // its position (and heading, tolerance)
  double direction_rad = 0;    // ψ of the leg that ends there
  bool ghost_arrived = false;  // the ghost has finished the leg (ghost mode)
  double ghost_arrived_t_s = 0.0;
  bool final = false;            // last target of the command
  std::uint64_t command_id = 0;  // changes with every accepted command
};

/// Counters of the chapter's "achieved" events (docs/math.md §3).
struct VirtualPointCounters {
  std::int64_t achieved = 0;
  std::int64_t missed = 0;
};

/// A virtual point (docs/math.md §3, eq. 7–8 corrected): the offset (X, Y) rotated
/// by θ_v into the anchor's frame, then by h₀ into the world, plus (x₀, y₀):
///   x_p = X cos θ_v − Y sin θ_v,  y_p = X sin θ_v + Y cos θ_v,
///   x_w = x₀ + x_p cos h₀ − y_p sin h₀,  y_w = y₀ + x_p sin h₀ + y_p cos h₀,  h_w = h₀ + θ_v.
Pose2 VirtualPoint(const Pose2& anchor, double theta_v, double along_m, double left_m);

class Planner {
 public:
  static constexpr int kVirtualPointWindow = 16;  // points exposed for display

  explicit Planner(const Params& params);

  /// Starts a command. The anchor is `estimate` (docs/math.md §3). The command
  /// must have passed ValidateCommand; returns false (and keeps the current
  /// command) if it does not fit the preallocated buffers, with `why` (may be
  /// null) saying so. A follow_path swaps in its prepared plan
  /// (Command::plan, core/path_plan.h) in O(1) and holds it until the next
  /// command, then Release()s it; one without a plan is prepared here, in
  /// O(points), into the planner's own plan — for callers without a
  /// producer thread (tests, tools). If that fails while the own plan is
  /// being driven, the robot holds where the ghost is.
  bool Accept(const Command& command, const Pose2& estimate, double t_s,
              Message* why = nullptr);

  /// Halts: the law is bypassed, (v_c, ω_c) = 0, the ghost is frozen at the
  /// estimate. `reason` is what halt_reason() reports.
  void Halt(const Pose2& estimate, HaltReason reason = HaltReason::kCommand);

  /// Advances the ghost to time t_s (one control period after the previous
  /// call) and returns this cycle's reference.
  const Reference& Step(double t_s, const Pose2& estimate);

  /// After the cycle computed the pose error to the reference: the chapter's
  /// "achieved"/"missed" test of the current virtual point (docs/math.md §3).
  void Observe(const PoseError& error_to_reference, const Pose2& estimate);

  /// The supervisor confirmed arrival at target `index` (docs/math.md §3): in
  /// chapter mode the next leg starts here, anchored at the estimate; after
  /// the last one the planner holds.
  void OnArrival(int index, const Pose2& estimate, double t_s);

  /// The supervisor saw the ghost finish leg `index` but not the robot
  /// arrive, or saw the robot miss the target: the leg is planned again from
  /// the estimate (turn, line, final heading), so that a lateral error left
  /// in hold is driven out; in chapter mode (legs without an end) a robot
  /// that went by the target turns back to it instead of driving on.
  void Retry(int index, const Pose2& estimate, double t_s);

  MotionMode mode() const { return mode_; }
  /// Why the robot is halted (kNone unless mode() is kHalted).
  HaltReason halt_reason() const { return halt_reason_; }
  const TargetStatus& target() const { return target_; }
  const Reference& reference() const { return reference_; }
  const VirtualPointCounters& counters() const { return counters_; }
  /// The next virtual points of the active leg (world frame), for display.
  std::span<const Pose2> virtual_points() const {
    return {points_.data(), static_cast<size_t>(num_points_)};
  }
  /// Incremented whenever virtual_points() changes.
  std::uint64_t virtual_points_version() const { return points_version_; }
  /// Path of the active follow_path (valid while mode() == kPath).
  const PathSpline& path() const { return plan_ != nullptr ? plan_->spline() : own_plan_.spline(); }
  /// The active follow_path's plan (null before the first).
  const PathPlan* path_plan() const { return plan_; }

 private:
  enum class SegmentKind : std::uint8_t {
    kHold,
    kTurn,
    kLine,
    kVelocity,
    kPath,
    kChapterTurn,
    kChapterPoints
  };
  struct Segment {
    SegmentKind kind = SegmentKind::kHold;
    Pose2 anchor;            // start pose (the ghost pose at τ = 0)
    double direction = 0.0;  // ψ: line direction, turn goal
    double cos_dir = 1.0, sin_dir = 0.0;
    TrapezoidProfile trapezoid;  // line: s(τ); turn: |Δh|(τ)
    double turn_sign = 1.0;
    RampProfile v_ramp, w_ramp;  // velocity segments
    double speed = 0.0;          // chapter points: v_r
    bool to_rest = false;        // velocity segment: a ramp to rest, which ends
    double v0 = 0.0;             // line: speed at its start; turn: rate at its start
    bool aim = false;            // turn / line towards (goal_x, goal_y), rebuilt when it starts
    double goal_x = 0.0, goal_y = 0.0;
  };
  static Segment Aimed(Segment s, double x_m, double y_m);

  void Clear();
  void ReleasePlan();  // gives a prepared plan or trajectory back to its pool
  void StartLeg(int index, const Pose2& from, double t_s);  // set_point / trajectory leg
  void StartPath(const Pose2& estimate, double t_s);
  void StartVelocity(const Pose2& estimate, double t_s);
  void PushSegment(const Segment& s);
  void NextSegment(double t_s);
  struct PathEntry {
    double s = 0.0;  // [m] arc length
    double v = 0.0;  // [m/s]
    Pose2 pose;
    double dt_s = 0.0;  // [s] the cycle time over which the ghost came here
  };
  static bool IsStraightVelocity(const Segment& s);
  static ReferenceKind KindOf(const Segment& s);
  Pose2 PoseAt(double tau) const;                        // closed-form segments
  Twist2 TravelBetween(double tau0, double tau1) const;  // (Δs, Δh) of closed-form segments
  PathEntry AdvancePath(const PathEntry& from, double dtau, double dt_s);
  void HoldAt(const Pose2& pose);
  void RefreshVirtualPoints(bool shift_by_one);
  bool KnotPoint(std::int64_t k, Pose2* out) const;  // virtual point k of the segment
  double SegmentDuration(const Segment& s) const;
  Segment MakeTurn(const Pose2& at, double goal_h, double w0 = 0.0) const;  // from rate w0 ≥ 0
  bool IsRenewal(const Command& cmd) const;  // a velocity command that changes ~nothing
  Segment MakeLine(const Pose2& from, double direction, double distance, double v0) const;
  Segment MakeStop() const;  // to rest from the ghost's present (v_r, ω_r)
  Segment MakeChapterPoints(double direction, double speed) const;
  bool GhostMoving() const;

  // Parameters (constant after construction).
  PlannerParams planner_;
  SupervisorParams supervisor_;
  LimitsParams limits_;
  DriveGeometry geometry_;
  PlannerRamps ramps_;
  double period_s_;

  // The command.
  MotionMode mode_ = MotionMode::kIdle;
  std::uint64_t command_id_ = 0;
  HaltReason halt_reason_ = HaltReason::kNone;
  Command command_;
  std::unique_ptr<Waypoint[]> targets_;  // capacity max_trajectory_points
  const Waypoint* target_list_ = nullptr;  // targets_, or a prepared trajectory's points
  int num_targets_ = 0;
  TargetStatus target_;

  // The ghost.
  static constexpr int kMaxSegments = 4;
  std::array<Segment, kMaxSegments> queue_{};
  int queue_head_ = 0, queue_size_ = 0;
  Segment segment_;            // running segment
  double tau_ = 0.0;           // profile time within it [s] (slowed by the leash)
  bool segment_done_ = false;  // a segment that ends by its own rule has ended
  double leash_rate_ = 1.0;    // dτ/dt
  double last_x_e_ = 0.0;      // [m] x_e of the previous cycle, for the leash
  double last_t_ = 0.0;
  Pose2 ghost_;  // integrated pose for velocity segments
  Reference reference_;
  double chapter_turn_rate_ = 0.0;  // ω_r of the chapter's turn phase

  // follow_path.
  PathPlan own_plan_;               // for a follow_path that arrives unprepared
  const PathPlan* plan_ = nullptr;  // the plan being driven
  PreparedSlot* held_ = nullptr;    // the plan or trajectory driven, when it came from a pool
  int path_hint_ = 0, profile_hint_ = 0;
  std::array<PathEntry, 3> path_ring_{};  // the ghost at ticks k, k+1, k+2
  bool path_braking_ = false;
  TrapezoidProfile path_brake_;
  double path_brake_t_ = 0.0, path_brake_s0_ = 0.0;

  // Virtual points.
  std::array<Pose2, kVirtualPointWindow> points_{};
  int num_points_ = 0;
  std::int64_t knot_ = 1;         // index of the next virtual point of the leg
  std::int64_t knots_total_ = 0;  // 0 = unbounded
  std::uint64_t points_version_ = 0;
  VirtualPointCounters counters_;
};

}  // namespace diffctl
