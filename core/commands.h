// Motion commands as value types, and their validation (docs/protocol.md).
// A command is checked (finite, within the configured limits, sane sizes)
// before anything moves; a rejected command carries a message that says what
// was wrong and what is allowed.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string_view>

#include "core/message.h"
#include "core/params.h"

namespace diffctl {

class PathPlan;
class TrajectoryPlan;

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

// ---- The commands' fields -------------------------------------------------------
//
// The one table of which fields each command takes, their types, units and
// whether they are required: the scenario loader (config/loader.cc) and the
// protocol codec (io/protocol.cc) both read their commands through it, so a
// file and a client accept the same fields (docs/protocol.md, docs/config.md).

enum class FieldType {
  kNumber,      // a finite number, in `unit`
  kFrame,       // "world" | "robot"
  kBool,        // true | false
  kPoints,      // [[x, y], ...] [m]
  kPointsH,     // [[x, y] or [x, y, h], ...] [m, m, rad]
  kTolerances,  // [tol, ...] [m], one per point
  kString,      // a string (the protocol's auth token)
};

struct CommandField {
  std::string_view name;
  FieldType type = FieldType::kNumber;
  std::string_view unit;      // for messages: "m/s"; "" when none
  bool required = false;
  bool scenario_only = false;  // a file may set it, a live client may not
};

struct CommandFields {
  CommandType type;
  std::string_view name;  // as CommandName(type)
  std::array<CommandField, 5> storage;
  std::size_t count;
  constexpr std::span<const CommandField> fields() const { return {storage.data(), count}; }
};

// Shorthands for the table: a required field, an optional one, a scenario-only one.
constexpr CommandField Required(std::string_view name, FieldType type, std::string_view unit) {
  return {name, type, unit, true, false};
}
constexpr CommandField Optional(std::string_view name, FieldType type, std::string_view unit) {
  return {name, type, unit, false, false};
}
constexpr CommandField ScenarioOnly(std::string_view name, FieldType type) {
  return {name, type, "", false, true};
}

inline constexpr std::array<CommandFields, 6> kCommandFields = {{
    {CommandType::kSetVelocity,
     "set_velocity",
     {{Required("v", FieldType::kNumber, "m/s"), Required("angle", FieldType::kNumber, "rad"),
       Optional("w", FieldType::kNumber, "rad/s"), Optional("frame", FieldType::kFrame, ""),
       // Only a script may turn the velocity watchdog off: a client's velocity is always watched.
       ScenarioOnly("watchdog", FieldType::kBool)}},
     5},
    {CommandType::kSetAngularVelocity,
     "set_angular_velocity",
     {{Required("w", FieldType::kNumber, "rad/s"), ScenarioOnly("watchdog", FieldType::kBool)}},
     2},
    {CommandType::kSetPoint,
     "set_point",
     {{Required("x", FieldType::kNumber, "m"), Required("y", FieldType::kNumber, "m"),
       Optional("h", FieldType::kNumber, "rad"), Optional("tolerance", FieldType::kNumber, "m")}},
     4},
    {CommandType::kSetTrajectory,
     "set_trajectory",
     {{Required("points", FieldType::kPointsH, "m, m, rad"),
       Optional("tolerances", FieldType::kTolerances, "m")}},
     2},
    {CommandType::kFollowPath,
     "follow_path",
     {{Required("points", FieldType::kPoints, "m"), Required("v", FieldType::kNumber, "m/s")}},
     2},
    {CommandType::kHalt, "halt", {}, 0},
}};

/// The entry of a command by its name; null when there is none.
const CommandFields* FindCommandFields(std::string_view name);
/// The entry of a command type.
const CommandFields& FieldsOf(CommandType type);
/// A field of a command by its name; null when the command has none.
const CommandField* FindField(const CommandFields& command, std::string_view name);

/// One target point. A tolerance, when given (has_tolerance), is in (0, 1] m;
/// `tolerance_m` = 0 without it means supervisor.arrival_tolerance.
struct Waypoint {
  double x_m = 0.0;
  double y_m = 0.0;
  double h_rad = 0.0;
  bool has_heading = false;
  double tolerance_m = 0.0;
  bool has_tolerance = false;  // the sender gave tolerance_m (0 is then out of range)
};

/// A command. Trivially copyable: point lists are views into storage owned
/// by the sender, which must outlive the call that accepts the command (the
/// planner copies them into its own preallocated buffers), or into a slot the
/// sender prepared (core/prepared.h), which the planner takes over.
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
  // set_trajectory: the points validated and copied where the command arrived
  // (core/prepared.h), which the planner drives and releases; null: the
  // control cycle validates them and the planner copies them.
  TrajectoryPlan* trajectory = nullptr;
};

/// Checks a command against the limits, the field and the planner's
/// capacities. Returns true when valid; otherwise false with `why` naming the
/// command, the field, the value and what is allowed. Never allocates.
bool ValidateCommand(const Command& command, const Params& params, Message* why);

}  // namespace diffctl
