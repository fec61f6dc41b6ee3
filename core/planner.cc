#include "core/planner.h"

#include <algorithm>
#include <cmath>

#include "core/kinematics.h"
#include "core/pose_error.h"

namespace diffctl {
namespace {

constexpr double kStill = 1e-9;  // [m/s] or [rad/s]: below this the ghost is at rest

// The chapter's turn phase (docs/math.md §3): ω_r → sgn(err)·min(2, √(6|err|)) at ≤ 3 rad/s².
constexpr double kChapterTurnRate = 2.0;   // [rad/s]
constexpr double kChapterTurnGain = 6.0;   // [rad/s²]
constexpr double kChapterTurnAccel = 3.0;  // [rad/s²]
// The leash rate changes from 1 to 0 in no less than this (ghost mode).
constexpr double kLeashSlew_s = 0.5;
// A velocity command within these of the running one renews it (IsRenewal).
constexpr double kRenewSpeedFraction = 0.01;  // of limits.v_max, limits.w_max
constexpr double kRenewAngle_rad = 0.01;

}  // namespace

const char* HaltReasonName(HaltReason reason) {
  switch (reason) {
    case HaltReason::kNone:
      return "none";
    case HaltReason::kCommand:
      return "halt command";
    case HaltReason::kAborted:
      return "aborted by the supervisor";
    case HaltReason::kWatchdog:
      return "command watchdog: no velocity command within supervisor.command_timeout";
    case HaltReason::kOverruns:
      return "control-task overruns (runtime.overrun_policy: halt)";
    case HaltReason::kFault:
      return "fault: a non-finite value in the control cycle";
    case HaltReason::kLinkLost:
      return "motor board link lost: no STATE for 3 board.stream_period + 1 controller.period";
  }
  return "?";
}

const char* MotionModeName(MotionMode mode) {
  switch (mode) {
    case MotionMode::kIdle:
      return "idle";
    case MotionMode::kHalted:
      return "halted";
    case MotionMode::kVelocity:
      return "velocity";
    case MotionMode::kAngularVelocity:
      return "angular_velocity";
    case MotionMode::kPoint:
      return "point";
    case MotionMode::kTrajectory:
      return "trajectory";
    case MotionMode::kPath:
      return "path";
    case MotionMode::kHold:
      return "hold";
  }
  return "unknown";
}

Pose2 VirtualPoint(const Pose2& anchor, double theta_v, double along_m, double left_m) {
  // docs/math.md §3, eq. 7–8 corrected: rotate (X, Y) by θ_v into the anchor's
  // frame, then by h₀ into the world, and translate by (x₀, y₀).
  const double x_p = along_m * std::cos(theta_v) - left_m * std::sin(theta_v);
  const double y_p = along_m * std::sin(theta_v) + left_m * std::cos(theta_v);
  const double c = std::cos(anchor.h), s = std::sin(anchor.h);
  return {anchor.x + x_p * c - y_p * s, anchor.y + x_p * s + y_p * c,
          WrapAngle(anchor.h + theta_v)};
}

Planner::Planner(const Params& p)
    : planner_(p.planner),
      supervisor_(p.supervisor),
      limits_(p.limits),
      geometry_(p.robot.geometry()),
      ramps_(ResolvePlannerRamps(p)),
      period_s_(p.controller.period_s),
      targets_(new Waypoint[std::max(1, p.planner.max_trajectory_points)]),
      target_list_(targets_.get()),
      own_plan_(p) {
  reference_.track = false;
}

void Planner::ReleasePlan() {
  if (held_ == nullptr) return;
  if (plan_ == held_) plan_ = nullptr;
  if (command_.plan == held_ || command_.trajectory == held_) {
    command_.plan = nullptr;
    command_.trajectory = nullptr;
    command_.points = {};
  }
  if (target_list_ != targets_.get()) {  // a prepared trajectory's points
    target_list_ = targets_.get();
    num_targets_ = 0;
  }
  held_->Release();
  held_ = nullptr;
}

void Planner::Clear() {
  ReleasePlan();
  last_x_e_ = 0.0;
  queue_head_ = queue_size_ = 0;
  target_ = {};
  target_.command_id = ++command_id_;
  num_points_ = 0;
  knot_ = 1;
  knots_total_ = 0;
  ++points_version_;
  leash_rate_ = 1.0;
  halt_reason_ = HaltReason::kNone;
}

void Planner::PushSegment(const Segment& s) {
  if (queue_size_ == kMaxSegments) return;  // cannot happen: at most 4 per leg
  queue_[(queue_head_ + queue_size_) % kMaxSegments] = s;
  ++queue_size_;
}

Planner::Segment Planner::MakeTurn(const Pose2& at, double goal_h, double w0) const {
  Segment s;
  s.anchor = at;
  const double delta = WrapAngle(goal_h - at.h);
  s.kind = planner_.mode == PlannerMode::kChapter ? SegmentKind::kChapterTurn : SegmentKind::kTurn;
  s.direction = WrapAngle(goal_h);
  s.turn_sign = delta >= 0.0 ? 1.0 : -1.0;
  s.v0 = std::max(0.0, w0);
  s.trapezoid =
      TrapezoidProfile(std::abs(delta), s.v0, ramps_.turn_rate_radps, ramps_.turn_accel_radps2);
  return s;
}

bool Planner::IsRenewal(const Command& cmd) const {
  // A live client renews a velocity command to keep the watchdog's lease;
  // one that changes (almost) nothing must not re-plan the motion from rest.
  const MotionMode m =
      cmd.type == CommandType::kSetVelocity ? MotionMode::kVelocity : MotionMode::kAngularVelocity;
  if (mode_ != m || command_.type != cmd.type || command_.robot_frame != cmd.robot_frame ||
      command_.has_w != cmd.has_w) {
    return false;
  }
  const bool set_velocity = cmd.type == CommandType::kSetVelocity;
  const bool uses_w = !set_velocity || cmd.has_w;
  return std::abs(cmd.v_mps - command_.v_mps) <= kRenewSpeedFraction * limits_.v_max_mps &&
         (!uses_w ||
          std::abs(cmd.w_radps - command_.w_radps) <= kRenewSpeedFraction * limits_.w_max_radps) &&
         (!set_velocity || std::abs(WrapAngle(cmd.angle_rad - command_.angle_rad)) <= kRenewAngle_rad);
}

Planner::Segment Planner::MakeLine(const Pose2& from, double direction, double distance,
                                   double v0) const {
  Segment s;
  s.kind = SegmentKind::kLine;
  s.anchor = {from.x, from.y, direction};
  s.direction = direction;
  s.cos_dir = std::cos(direction);
  s.sin_dir = std::sin(direction);
  s.trapezoid = TrapezoidProfile(distance, v0, planner_.speed_mps, ramps_.accel_mps2);
  s.v0 = v0;
  return s;
}

bool Planner::GhostMoving() const {
  return reference_.track &&
         (std::abs(reference_.twist.v) > kStill || std::abs(reference_.twist.w) > kStill);
}

Planner::Segment Planner::MakeStop() const {
  // Ramps v and ω to rest along the present motion; anchored where it starts.
  Segment s;
  s.kind = SegmentKind::kVelocity;
  s.v_ramp = RampProfile(reference_.twist.v, 0.0, ramps_.accel_mps2);
  s.w_ramp = RampProfile(reference_.twist.w, 0.0, ramps_.turn_accel_radps2);
  s.to_rest = true;
  return s;
}

Planner::Segment Planner::MakeChapterPoints(double direction, double speed) const {
  Segment s;
  s.kind = SegmentKind::kChapterPoints;
  s.direction = direction;
  s.cos_dir = std::cos(direction);
  s.sin_dir = std::sin(direction);
  s.speed = speed;
  return s;
}

Planner::Segment Planner::Aimed(Segment s, double x_m, double y_m) {
  s.aim = true;
  s.goal_x = x_m;
  s.goal_y = y_m;
  return s;
}

double Planner::SegmentDuration(const Segment& s) const {
  switch (s.kind) {
    case SegmentKind::kTurn:
    case SegmentKind::kLine:
      return s.trapezoid.duration_s();
    case SegmentKind::kVelocity:
      return s.to_rest ? std::max(s.v_ramp.ramp_duration_s(), s.w_ramp.ramp_duration_s())
                       : INFINITY;
    default:
      return INFINITY;  // hold, chapter modes and paths end by their own rules
  }
}

bool Planner::Accept(const Command& cmd, const Pose2& estimate, double t_s, Message* why) {
  switch (cmd.type) {
    case CommandType::kHalt:
      Halt(estimate);
      return true;
    case CommandType::kSetVelocity:
    case CommandType::kSetAngularVelocity:
      if (IsRenewal(cmd)) {
        command_.watchdog = cmd.watchdog;  // the reference runs on as it was
        return true;
      }
      Clear();
      command_ = cmd;
      command_.points = {};
      mode_ = cmd.type == CommandType::kSetVelocity ? MotionMode::kVelocity
                                                    : MotionMode::kAngularVelocity;
      StartVelocity(estimate, t_s);
      return true;
    case CommandType::kSetPoint:
    case CommandType::kSetTrajectory: {
      // A set_trajectory prepared where it arrived is driven from its slot;
      // one that was not is copied here.
      TrajectoryPlan* prepared = cmd.type == CommandType::kSetTrajectory ? cmd.trajectory : nullptr;
      if (prepared != nullptr && !prepared->valid()) {
        if (why != nullptr) *why = prepared->error();
        prepared->Release();
        return false;
      }
      const Command& source = prepared != nullptr ? prepared->command() : cmd;
      const int n = cmd.type == CommandType::kSetPoint ? 1 : static_cast<int>(source.points.size());
      if (n < 1 || n > std::max(1, planner_.max_trajectory_points)) {
        if (prepared != nullptr) prepared->Release();
        return false;
      }
      Clear();
      command_ = source;
      if (cmd.type == CommandType::kSetPoint) {
        targets_[0] = cmd.target;
      } else if (prepared != nullptr) {
        held_ = prepared;
        target_list_ = prepared->points().data();
      } else {
        std::copy(cmd.points.begin(), cmd.points.end(), targets_.get());
      }
      num_targets_ = n;
      command_.points = {target_list_, static_cast<size_t>(n)};
      command_.trajectory = prepared;
      mode_ = cmd.type == CommandType::kSetPoint ? MotionMode::kPoint : MotionMode::kTrajectory;
      StartLeg(0, estimate, t_s);
      return true;
    }
    case CommandType::kFollowPath: {
      // A plan prepared where the command arrived is swapped in; one that
      // was not is prepared here, into the planner's own plan.
      PathPlan* plan = cmd.plan;
      if (plan == nullptr) {
        Message local;
        const bool own_active = plan_ == &own_plan_ && mode_ == MotionMode::kPath;
        if (!own_plan_.Prepare(cmd, why != nullptr ? why : &local)) {
          if (own_active) HoldAt(ghost_);  // the path it drove is gone
          return false;
        }
        plan = &own_plan_;
      } else if (!plan->valid()) {
        if (why != nullptr) *why = plan->error();
        plan->Release();
        return false;
      }
      Clear();
      plan_ = plan;
      if (plan != &own_plan_) held_ = plan;
      command_ = plan->command();
      mode_ = MotionMode::kPath;
      StartPath(estimate, t_s);
      return true;
    }
  }
  return false;
}

void Planner::Halt(const Pose2& estimate, HaltReason reason) {
  Clear();
  halt_reason_ = reason == HaltReason::kNone ? HaltReason::kCommand : reason;
  mode_ = MotionMode::kHalted;
  segment_ = Segment{};
  segment_.anchor = estimate;
  reference_ = {ReferenceKind::kNone, estimate, {}, {}, false};
}

void Planner::StartVelocity(const Pose2& estimate, double t_s) {
  const bool set_velocity = command_.type == CommandType::kSetVelocity;
  const double v_f = set_velocity ? command_.v_mps : 0.0;
  const double w_f = set_velocity ? (command_.has_w ? command_.w_radps : 0.0) : command_.w_radps;
  const double psi = set_velocity ? WrapAngle(command_.robot_frame ? estimate.h + command_.angle_rad
                                                                   : command_.angle_rad)
                                  : estimate.h;
  const double theta_v = WrapAngle(psi - estimate.h);
  const bool moving = GhostMoving();
  const double v0 = reference_.track ? reference_.twist.v : 0.0;
  const double w0 = reference_.track ? reference_.twist.w : 0.0;
  const bool turn_first = set_velocity && std::abs(theta_v) > planner_.turn_in_place_threshold_rad;

  // The first segment is anchored at the estimate (docs/math.md §3).
  ghost_ = estimate;
  if (planner_.mode == PlannerMode::kChapter && set_velocity && w_f == 0.0) {
    // The chapter's virtual points along ψ at the commanded speed (docs/math.md §9).
    if (turn_first) PushSegment(MakeTurn(estimate, psi));
    PushSegment(MakeChapterPoints(psi, v_f));
  } else {
    // Already turning in place towards ψ (a new direction while the turn of
    // the last one runs): the turn goes on from the ghost at its present rate.
    const double w_now = reference_.track ? reference_.twist.w : 0.0;
    const bool turning_on = turn_first && moving && segment_.kind == SegmentKind::kTurn &&
                            std::abs(v0) <= kStill &&
                            WrapAngle(psi - reference_.pose.h) * w_now > 0.0;
    if (turning_on) {
      ghost_ = reference_.pose;
      PushSegment(MakeTurn(reference_.pose, psi, std::abs(w_now)));
    } else {
      if (turn_first && moving) {  // come to rest along the present motion, then turn
        PushSegment(MakeStop());
      }
      if (turn_first) PushSegment(MakeTurn(estimate, psi));
    }
    Segment go;
    go.kind = SegmentKind::kVelocity;
    go.anchor = {estimate.x, estimate.y, set_velocity ? psi : estimate.h};
    go.direction = go.anchor.h;
    go.cos_dir = std::cos(go.direction);
    go.sin_dir = std::sin(go.direction);
    go.v_ramp = RampProfile(turn_first ? 0.0 : v0, v_f, ramps_.accel_mps2);
    go.w_ramp = RampProfile(turn_first ? 0.0 : w0, w_f, ramps_.turn_accel_radps2);
    PushSegment(go);
  }
  reference_.track = true;
  segment_done_ = false;
  tau_ = 0.0;
  NextSegment(t_s);
}

void Planner::StartLeg(int index, const Pose2& from, double t_s) {
  const Waypoint& goal = target_list_[index];
  const double dx = goal.x_m - from.x, dy = goal.y_m - from.y;
  const double distance = std::hypot(dx, dy);
  const double psi = distance > 1e-9 ? std::atan2(dy, dx) : from.h;
  const double theta_v = WrapAngle(psi - from.h);
  const bool moving = GhostMoving();

  target_.active = true;
  target_.index = index;
  target_.count = num_targets_;
  target_.target = goal;
  target_.direction_rad = psi;
  target_.ghost_arrived = false;
  target_.final = index == num_targets_ - 1;
  queue_head_ = queue_size_ = 0;
  ghost_ = from;

  if (planner_.mode == PlannerMode::kChapter) {
    // Chapter mode: turn if |θ_v| > threshold, then virtual points with S = ∞;
    // the supervisor decides arrival (docs/math.md §3).
    if (std::abs(theta_v) > planner_.turn_in_place_threshold_rad) {
      PushSegment(Aimed(MakeTurn(from, psi), goal.x_m, goal.y_m));
    }
    PushSegment(MakeChapterPoints(psi, planner_.speed_mps));
  } else {
    // Ghost mode (docs/math.md §10 P2): an in-place heading trapezoid, a line
    // trapezoid that reaches the target with v_r = 0 exactly, and the final
    // heading if one was asked for.
    double v0 = 0.0;
    if (moving && std::abs(theta_v) <= planner_.turn_in_place_threshold_rad &&
        std::abs(reference_.twist.w) <= kStill) {
      v0 = std::max(0.0, reference_.twist.v);  // keep v_r continuous
    } else if (moving) {
      PushSegment(MakeStop());
    }
    if (v0 == 0.0 && distance > 1e-9 && std::abs(theta_v) > supervisor_.heading_tolerance_rad) {
      PushSegment(Aimed(MakeTurn(from, psi), goal.x_m, goal.y_m));
    }
    if (distance > 1e-9) PushSegment(Aimed(MakeLine(from, psi, distance, v0), goal.x_m, goal.y_m));
    if (goal.has_heading) PushSegment(MakeTurn({goal.x_m, goal.y_m, psi}, goal.h_rad));
  }
  reference_.track = true;
  segment_done_ = false;
  tau_ = 0.0;
  NextSegment(t_s);
}

void Planner::StartPath(const Pose2& estimate, double t_s) {
  int hint = 0;
  const PathSpline::Sample start = plan_->spline().Evaluate(0.0, &hint);
  const PathSpline::Sample end = plan_->spline().Evaluate(plan_->spline().length_m(), &hint);
  target_.active = true;
  target_.index = 0;
  target_.count = 1;
  target_.target = {end.pose.x, end.pose.y, end.pose.h, false, 0.0};
  target_.direction_rad = end.pose.h;
  target_.final = true;
  queue_head_ = queue_size_ = 0;
  ghost_ = estimate;
  // Reach the start of the path first when the robot is farther from it than
  // the leash; closer than that, the law absorbs the offset.
  const double dx = start.pose.x - estimate.x, dy = start.pose.y - estimate.y;
  const double distance = std::hypot(dx, dy);
  Pose2 at = estimate;
  if (distance > planner_.leash_m) {
    const double psi = std::atan2(dy, dx);
    if (std::abs(WrapAngle(psi - at.h)) > supervisor_.heading_tolerance_rad) {
      PushSegment(Aimed(MakeTurn(at, psi), start.pose.x, start.pose.y));
    }
    PushSegment(Aimed(MakeLine(at, psi, distance, 0.0), start.pose.x, start.pose.y));
    at = {start.pose.x, start.pose.y, psi};
  }
  if (std::abs(WrapAngle(start.pose.h - at.h)) > planner_.turn_in_place_threshold_rad) {
    PushSegment(MakeTurn(at, start.pose.h));
  }
  Segment follow;
  follow.kind = SegmentKind::kPath;
  PushSegment(follow);
  reference_.track = true;
  segment_done_ = false;
  tau_ = 0.0;
  NextSegment(t_s);
}

void Planner::HoldAt(const Pose2& pose) {
  segment_ = Segment{};
  segment_.kind = SegmentKind::kHold;
  segment_.anchor = pose;
  ghost_ = pose;
  num_points_ = 0;
  ++points_version_;
  if (target_.active) mode_ = MotionMode::kHold;
}

void Planner::NextSegment(double t_s) {
  if (queue_size_ > 0) {
    Segment next = queue_[queue_head_];
    queue_head_ = (queue_head_ + 1) % kMaxSegments;
    --queue_size_;
    // Anchor at where the ghost is now (the end of the previous segment, or
    // the command's anchor for the first one); a line keeps its direction.
    // Turns and aimed lines are rebuilt from where the ghost really is, so a
    // stop before them (which moves the ghost on) cannot spoil the geometry.
    const double aim_dx = next.goal_x - ghost_.x, aim_dy = next.goal_y - ghost_.y;
    const bool can_aim = next.aim && std::hypot(aim_dx, aim_dy) > 1e-9;
    switch (next.kind) {
      case SegmentKind::kLine:
        if (next.aim) {
          next = MakeLine(ghost_, can_aim ? std::atan2(aim_dy, aim_dx) : ghost_.h,
                          std::hypot(aim_dx, aim_dy), next.v0);
        }
        next.anchor = {ghost_.x, ghost_.y, next.direction};
        break;
      case SegmentKind::kChapterPoints:
        next.anchor = {ghost_.x, ghost_.y, next.direction};
        break;
      case SegmentKind::kTurn:
      case SegmentKind::kChapterTurn:
        next = MakeTurn(
            ghost_, next.aim ? (can_aim ? std::atan2(aim_dy, aim_dx) : ghost_.h) : next.direction,
            next.v0);
        break;
      case SegmentKind::kVelocity:
        next.anchor = {ghost_.x, ghost_.y, next.to_rest ? ghost_.h : next.direction};
        break;
      default:
        break;
    }
    segment_ = next;
    tau_ = 0.0;
    if (segment_.kind == SegmentKind::kPath) {
      path_hint_ = profile_hint_ = 0;
      path_braking_ = false;
      path_ring_[0] = {0.0, 0.0, plan_->spline().Evaluate(0.0, &path_hint_).pose, period_s_};
      path_ring_[1] = AdvancePath(path_ring_[0], period_s_, period_s_);
      path_ring_[2] = AdvancePath(path_ring_[1], period_s_, period_s_);
      segment_.anchor = path_ring_[0].pose;
    }
    ghost_ = segment_.anchor;
    chapter_turn_rate_ = 0.0;
    knot_ = 1;
    knots_total_ = segment_.kind == SegmentKind::kLine
                       ? static_cast<std::int64_t>(
                             std::ceil(segment_.trapezoid.distance() / planner_.spacing_m - 1e-9))
                       : 0;
    RefreshVirtualPoints(false);
    return;
  }
  // The queue is empty: the leg (or path) is done.
  switch (mode_) {
    case MotionMode::kPoint:
    case MotionMode::kTrajectory:
    case MotionMode::kPath:
      target_.ghost_arrived = true;
      target_.ghost_arrived_t_s = t_s;
      if (mode_ != MotionMode::kPath && planner_.mode == PlannerMode::kGhost &&
          target_.index + 1 < num_targets_) {
        // Legs are sequenced on the ghost's own completion (P2); the next
        // leg is anchored at this target with the heading the ghost has.
        StartLeg(target_.index + 1, ghost_, t_s);
        return;
      }
      HoldAt(ghost_);
      return;
    default:
      HoldAt(ghost_);
      return;
  }
}

bool Planner::KnotPoint(std::int64_t k, Pose2* out) const {
  double along = static_cast<double>(k) * planner_.spacing_m;
  switch (segment_.kind) {
    case SegmentKind::kLine:
      if (k > knots_total_) return false;
      along = std::min(along, segment_.trapezoid.distance());  // the last knot is the target
      break;
    case SegmentKind::kPath: {
      if (along > plan_->spline().length_m() + 1e-12) return false;
      int hint = path_hint_;
      *out = plan_->spline().Evaluate(along, &hint).pose;
      return true;
    }
    case SegmentKind::kChapterPoints:
      break;
    case SegmentKind::kVelocity:
      if (IsStraightVelocity(segment_) && !segment_.to_rest) break;
      return false;
    default:
      return false;
  }
  *out = {segment_.anchor.x + along * segment_.cos_dir,
          segment_.anchor.y + along * segment_.sin_dir, segment_.direction};
  return true;
}

void Planner::RefreshVirtualPoints(bool shift_by_one) {
  if (shift_by_one && num_points_ > 0) {
    // The first point was passed: drop it and add one at the far end.
    std::copy(points_.begin() + 1, points_.begin() + num_points_, points_.begin());
    --num_points_;
    if (num_points_ == kVirtualPointWindow - 1 &&
        KnotPoint(knot_ + kVirtualPointWindow - 1, &points_[num_points_])) {
      ++num_points_;
    }
    ++points_version_;
    return;
  }
  int n = 0;
  while (n < kVirtualPointWindow && KnotPoint(knot_ + n, &points_[n])) ++n;
  num_points_ = n;
  ++points_version_;
}

bool Planner::IsStraightVelocity(const Segment& s) {
  return s.kind == SegmentKind::kVelocity && s.w_ramp.ramp_duration_s() == 0.0 &&
         s.w_ramp.At(1.0).v == 0.0;
}

ReferenceKind Planner::KindOf(const Segment& s) {
  switch (s.kind) {
    case SegmentKind::kHold:
      return ReferenceKind::kHold;
    case SegmentKind::kTurn:
    case SegmentKind::kChapterTurn:
      return ReferenceKind::kTurn;
    case SegmentKind::kLine:
      return ReferenceKind::kLine;
    case SegmentKind::kVelocity:
      return IsStraightVelocity(s) ? ReferenceKind::kLine : ReferenceKind::kArc;
    case SegmentKind::kPath:
      return ReferenceKind::kPath;
    case SegmentKind::kChapterPoints:
      return ReferenceKind::kPoints;
  }
  return ReferenceKind::kNone;
}

Pose2 Planner::PoseAt(double tau) const {
  const Segment& s = segment_;
  switch (s.kind) {
    case SegmentKind::kTurn: {
      const double turned = s.trapezoid.At(tau).s;
      return {s.anchor.x, s.anchor.y, WrapAngle(s.anchor.h + s.turn_sign * turned)};
    }
    case SegmentKind::kLine: {
      const double along = s.trapezoid.At(tau).s;
      return {s.anchor.x + along * s.cos_dir, s.anchor.y + along * s.sin_dir, s.direction};
    }
    case SegmentKind::kVelocity: {
      if (!IsStraightVelocity(s)) return ghost_;  // integrated in Step
      const double along = s.v_ramp.At(tau).s;
      return {s.anchor.x + along * s.cos_dir, s.anchor.y + along * s.sin_dir, s.anchor.h};
    }
    case SegmentKind::kChapterPoints: {
      const double along = static_cast<double>(knot_) * planner_.spacing_m;
      return {s.anchor.x + along * s.cos_dir, s.anchor.y + along * s.sin_dir, s.direction};
    }
    case SegmentKind::kPath:
      return path_ring_[0].pose;
    case SegmentKind::kChapterTurn:
      return ghost_;
    case SegmentKind::kHold:
      return s.anchor;
  }
  return s.anchor;
}

Twist2 Planner::TravelBetween(double tau0, double tau1) const {
  const Segment& s = segment_;
  switch (s.kind) {
    case SegmentKind::kTurn:
      return {0.0, s.turn_sign * (s.trapezoid.At(tau1).s - s.trapezoid.At(tau0).s)};
    case SegmentKind::kLine:
      return {s.trapezoid.At(tau1).s - s.trapezoid.At(tau0).s, 0.0};
    case SegmentKind::kVelocity:
      return {s.v_ramp.At(tau1).s - s.v_ramp.At(tau0).s, s.w_ramp.At(tau1).s - s.w_ramp.At(tau0).s};
    default:
      return {};
  }
}

Planner::PathEntry Planner::AdvancePath(const PathEntry& from, double dtau, double dt_s) {
  // The ghost's progress along the path in one tick: accelerate at A_r under
  // the speed limit v_lim(s) (docs/math.md §9); on the final ramp switch to a
  // closed-form stop so that it ends at the path's end with v = 0 exactly.
  const double length = plan_->spline().length_m();
  PathEntry to = from;
  to.dt_s = dt_s;
  if (!path_braking_ && from.s >= plan_->profile().final_brake_start_m()) {
    path_braking_ = true;
    path_brake_ =
        TrapezoidProfile(length - from.s, from.v, std::max(from.v, 1e-6), ramps_.accel_mps2);
    path_brake_t_ = 0.0;
    path_brake_s0_ = from.s;
  }
  if (path_braking_) {
    path_brake_t_ += dtau;
    const ProfileState p = path_brake_.At(path_brake_t_);
    to.s = path_brake_t_ >= path_brake_.duration_s() ? length : path_brake_s0_ + p.s;
    to.v = p.v;
  } else {
    const double a = ramps_.accel_mps2;
    const double s_pred = from.s + from.v * dtau + 0.5 * a * dtau * dtau;
    to.v = std::min(from.v + a * dtau,
                    plan_->profile().SpeedAt(std::min(s_pred, length), &profile_hint_));
    to.s = std::min(length, from.s + 0.5 * (from.v + to.v) * dtau);
  }
  const PathSpline::Sample sample = plan_->spline().Evaluate(to.s, &path_hint_);
  to.pose = sample.pose;
  return to;
}

const Reference& Planner::Step(double t_s, const Pose2& estimate) {
  double dt = t_s - last_t_;
  // The longest controller.period allowed (docs/config.md): a longer gap since
  // the last cycle is the first cycle or a stall, and the reference advances
  // one period instead.
  constexpr double kMaxCycleGap_s = 1.0;
  if (!(dt > 0.0 && dt < kMaxCycleGap_s)) dt = period_s_;
  last_t_ = t_s;
  if (mode_ == MotionMode::kIdle || mode_ == MotionMode::kHalted) {
    reference_ = {ReferenceKind::kNone, estimate, {}, {}, false};
    return reference_;
  }
  // A finished segment hands over at a tick: the ghost is at its exact end.
  for (int guard = 0; guard < 2 * kMaxSegments; ++guard) {
    if (!segment_done_ && tau_ < SegmentDuration(segment_)) break;
    if (!segment_done_) ghost_ = PoseAt(SegmentDuration(segment_));
    if (segment_.kind == SegmentKind::kPath) ghost_ = path_ring_[0].pose;
    reference_.twist = {};  // every segment that ends, ends at rest
    segment_done_ = false;
    NextSegment(t_s);
  }

  // Leash (ghost mode): the ghost waits when the robot falls behind by more
  // than x_l (docs/math.md §3), by slowing its own clock.
  double rate_target = 1.0;
  const bool moving_segment = segment_.kind == SegmentKind::kLine ||
                              segment_.kind == SegmentKind::kVelocity ||
                              segment_.kind == SegmentKind::kPath;
  Reference& ref = reference_;
  ref.pose = PoseAt(tau_);
  if (planner_.mode == PlannerMode::kGhost && moving_segment && planner_.leash_m > 0.0) {
    // x_e of the previous cycle (Observe): how far the ghost is ahead.
    rate_target = std::clamp(1.0 - (last_x_e_ - planner_.leash_m) / planner_.leash_m, 0.0, 1.0);
  }
  const double slew = dt / kLeashSlew_s;
  leash_rate_ = std::clamp(rate_target, leash_rate_ - slew, leash_rate_ + slew);
  const double d = leash_rate_ * dt;  // profile time of this tick

  // The reference twist is the ghost's average over the coming tick, so the
  // ghost obeys unicycle kinematics with exactly the (v_r, ω_r) fed to the
  // law (docs/math.md §3); its one-tick-ahead difference is the acceleration
  // feed-forward (docs/math.md §10 P3).
  ref.kind = KindOf(segment_);
  ref.track = true;
  Twist2 next{};
  double accel_dt = dt;  // between the centres of this tick's travel and the next's
  switch (segment_.kind) {
    case SegmentKind::kHold:
      ref.twist = {};
      break;
    case SegmentKind::kTurn:
    case SegmentKind::kLine:
    case SegmentKind::kVelocity: {
      const Twist2 now_travel = TravelBetween(tau_, tau_ + d);
      const Twist2 next_travel = TravelBetween(tau_ + d, tau_ + 2.0 * d);
      ref.twist = {now_travel.v / dt, now_travel.w / dt};
      next = {next_travel.v / dt, next_travel.w / dt};
      if (segment_.kind == SegmentKind::kVelocity && !IsStraightVelocity(segment_)) {
        ghost_ = IntegrateUnicycle(ghost_, ref.twist, dt);
      }
      tau_ += d;
      break;
    }
    case SegmentKind::kChapterPoints:
      ref.twist = {segment_.speed, 0.0};
      next = ref.twist;
      break;
    case SegmentKind::kChapterTurn: {
      const double err = WrapAngle(segment_.direction - ghost_.h);
      const double w_goal = std::copysign(
          std::min(kChapterTurnRate, std::sqrt(kChapterTurnGain * std::abs(err))), err);
      chapter_turn_rate_ = std::clamp(w_goal, chapter_turn_rate_ - kChapterTurnAccel * dt,
                                      chapter_turn_rate_ + kChapterTurnAccel * dt);
      ref.twist = {0.0, chapter_turn_rate_};
      next = ref.twist;
      if (std::abs(err) <= std::abs(chapter_turn_rate_) * dt) {
        ghost_.h = segment_.direction;  // snap; the next segment starts next tick
        chapter_turn_rate_ = 0.0;
        segment_done_ = true;
      } else {
        ghost_.h = WrapAngle(ghost_.h + chapter_turn_rate_ * dt);
      }
      break;
    }
    case SegmentKind::kPath: {
      const PathEntry& e0 = path_ring_[0];
      const PathEntry& e1 = path_ring_[1];
      const PathEntry& e2 = path_ring_[2];
      // The ring runs two ticks ahead: each step is divided by the cycle
      // time it was made over, not by this one's, so that a late or early
      // cycle does not make the speed jump (the feed-forward would read
      // that as a kick of acceleration).
      ref.twist = {(e1.s - e0.s) / e1.dt_s, WrapAngle(e1.pose.h - e0.pose.h) / e1.dt_s};
      next = {(e2.s - e1.s) / e2.dt_s, WrapAngle(e2.pose.h - e1.pose.h) / e2.dt_s};
      accel_dt = 0.5 * (e1.dt_s + e2.dt_s);
      path_ring_[0] = e1;
      path_ring_[1] = e2;
      path_ring_[2] = AdvancePath(e2, d, dt);
      if (e0.s >= plan_->spline().length_m() && e1.s >= plan_->spline().length_m()) segment_done_ = true;
      break;
    }
  }
  ref.accel = {(next.v - ref.twist.v) / accel_dt, (next.w - ref.twist.w) / accel_dt};
  return ref;
}

void Planner::Observe(const PoseError& e, const Pose2& estimate) {
  last_x_e_ = e.x;
  if (segment_.kind == SegmentKind::kChapterPoints) {
    // docs/math.md §3: achieved when inside the window in one tick; missed when
    // the robot went past it first; k advances in either case.
    if (std::abs(e.x) <= supervisor_.tolerance_x_m && std::abs(e.y) <= supervisor_.tolerance_y_m &&
        std::abs(e.h) <= supervisor_.tolerance_h_rad) {
      ++counters_.achieved;
      ++knot_;
      RefreshVirtualPoints(true);
    } else if (e.x < -supervisor_.tolerance_x_m) {
      ++counters_.missed;
      ++knot_;
      RefreshVirtualPoints(true);
    }
    return;
  }
  if (num_points_ == 0) return;
  // Ghost mode: the same test against the next knot once the ghost passed it.
  const Pose2& knot = points_[0];
  const double ghost_ahead = (reference_.pose.x - knot.x) * std::cos(knot.h) +
                             (reference_.pose.y - knot.y) * std::sin(knot.h);
  if (ghost_ahead < -1e-12) return;
  const PoseError ek = ComputePoseError(estimate, knot);
  bool advance = false;
  if (std::abs(ek.x) <= supervisor_.tolerance_x_m && std::abs(ek.y) <= supervisor_.tolerance_y_m &&
      std::abs(ek.h) <= supervisor_.tolerance_h_rad) {
    ++counters_.achieved;
    advance = true;
  } else if (ek.x < -supervisor_.tolerance_x_m) {
    ++counters_.missed;
    advance = true;
  }
  if (advance) {
    ++knot_;
    RefreshVirtualPoints(true);
  }
}

void Planner::OnArrival(int index, const Pose2& estimate, double t_s) {
  if (planner_.mode != PlannerMode::kChapter || !target_.active || index != target_.index) return;
  if (mode_ != MotionMode::kPoint && mode_ != MotionMode::kTrajectory) return;
  if (index + 1 < num_targets_) {
    StartLeg(index + 1, estimate, t_s);  // re-anchored at the estimate (chapter)
    return;
  }
  // Last target: hold at (x_T, y_T, ψ), then turn to h_T if asked (docs/math.md §3).
  const Waypoint& goal = target_list_[index];
  target_.ghost_arrived = true;
  target_.ghost_arrived_t_s = t_s;
  queue_head_ = queue_size_ = 0;
  ghost_ = {goal.x_m, goal.y_m, target_.direction_rad};
  if (goal.has_heading) {
    PushSegment(MakeTurn(ghost_, goal.h_rad));
    NextSegment(t_s);
    tau_ = 0.0;
  } else {
    HoldAt(ghost_);
  }
  mode_ = MotionMode::kHold;
}

void Planner::Retry(int index, const Pose2& estimate, double t_s) {
  if (!target_.active || index != target_.index) return;
  const bool legs =
      command_.type == CommandType::kSetPoint || command_.type == CommandType::kSetTrajectory;
  if (!legs || mode_ == MotionMode::kHalted || mode_ == MotionMode::kIdle) return;
  mode_ = command_.type == CommandType::kSetPoint ? MotionMode::kPoint : MotionMode::kTrajectory;
  StartLeg(index, estimate, t_s);
}

}  // namespace diffctl
