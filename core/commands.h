// Motion commands as value types, and their validation (docs/protocol.md).
// A command is checked (finite, within the configured limits, sane sizes)
// before anything moves; a rejected command carries a message that says what
// was wrong and what is allowed.
#pragma once

#include <span>
#include <string_view>

#include "core/message.h"
#include "core/params.h"

namespace diffctl {

class PathPlan;

enum class CommandType {
  kSetVelocity,         // v [m/s], angle [rad, world frame], optional w [rad/s]
  kSetAngularVelocity,  // w [rad/s], turn in place
  kSetPoint,            // target x, y [m], optional h [rad]
  kSetTrajectory,       // points: set_points in turn
  kFollowPath,          // points + v: track the spline through the points
  kHalt,                // stop now
};

/// Protocol name of a command type ("set_velocity", ...).
std::string_view CommandName(CommandType type);

/// One target point. `tolerance_m` = 0 means supervisor.arrival_tolerance.
struct Waypoint {
  double x_m = 0.0;
  double y_m = 0.0;
  double h_rad = 0.0;
  bool has_heading = false;
  double tolerance_m = 0.0;
};

/// A command. Trivially copyable: point lists are views into storage owned
/// by the sender, which must outlive the call that accepts the command (the
/// planner copies them into its own preallocated buffers).
struct Command {
  CommandType type = CommandType::kHalt;
  double v_mps = 0.0;      // set_velocity, follow_path
  double angle_rad = 0.0;  // set_velocity direction
  double w_radps = 0.0;    // set_angular_velocity; set_velocity when has_w
  bool has_w = false;
  bool robot_frame = false;          // set_velocity: angle relative to the robot's heading
  // set_velocity, set_angular_velocity from a live client: the robot stops
  // unless a velocity command renews it within supervisor.command_timeout.
  bool watchdog = false;
  Waypoint target;                   // set_point
  std::span<const Waypoint> points;  // set_trajectory, follow_path
  // follow_path: the plan prepared where the command arrived (core/path_plan.h),
  // which the planner swaps in and releases; null: the planner prepares it.
  PathPlan* plan = nullptr;
};

/// Checks a command against the limits, the field and the planner's
/// capacities. Returns true when valid; otherwise false with `why` naming the
/// command, the field, the value and what is allowed. Never allocates.
bool ValidateCommand(const Command& command, const Params& params, Message* why);

}  // namespace diffctl
