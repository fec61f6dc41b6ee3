#include "core/commands.h"

#include <cmath>
#include <cstddef>
#include <cstdio>

namespace diffctl {

std::string_view CommandName(CommandType type) {
  switch (type) {
    case CommandType::kSetVelocity:
      return "set_velocity";
    case CommandType::kSetAngularVelocity:
      return "set_angular_velocity";
    case CommandType::kSetPoint:
      return "set_point";
    case CommandType::kSetTrajectory:
      return "set_trajectory";
    case CommandType::kFollowPath:
      return "follow_path";
    case CommandType::kHalt:
      return "halt";
  }
  return "unknown";
}

const CommandFields* FindCommandFields(std::string_view name) {
  for (const CommandFields& c : kCommandFields) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

const CommandFields& FieldsOf(CommandType type) {
  for (const CommandFields& c : kCommandFields) {
    if (c.type == type) return c;
  }
  return kCommandFields.back();  // unreachable: every type has its entry (commands_test)
}

const CommandField* FindField(const CommandFields& command, std::string_view name) {
  for (const CommandField& f : command.fields()) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

namespace {

// Two consecutive follow_path points closer than this coincide [m].
constexpr double kCoincideDistance_m = 1e-9;
// Largest per-point arrival tolerance [m]; a given one is in (0, this].
constexpr double kMaxPointTolerance_m = 1.0;

// Every check writes its message through this; `why` may be null. The helpers
// below return false so that a check reads `if (...) return Fail(...)`. All
// text goes through Message::Set (vsnprintf into a fixed buffer): no heap.
//
// `cmd` is the protocol name; `field` the field's name as the sender wrote it
// (with a "points[i]." prefix for point lists, held in a stack buffer).
// The quick test of a point's position (finite, in the field) that the
// detailed checks below repeat with a message when it fails.
bool InsideField(const Waypoint& p, const FieldParams& f) {
  return p.x_m >= f.x_min_m && p.x_m <= f.x_max_m && p.y_m >= f.y_min_m && p.y_m <= f.y_max_m;
}

// The quick test of a set_trajectory point (Checker::Target's rule without
// its messages): a list of 1000 valid points formats no field name.
bool TargetOk(const Waypoint& p, const FieldParams& f) {
  if (!InsideField(p, f)) return false;
  if (p.has_heading && !std::isfinite(p.h_rad)) return false;
  if (!p.has_tolerance && p.tolerance_m == 0.0) return true;
  return p.tolerance_m > 0.0 && p.tolerance_m <= kMaxPointTolerance_m;  // false for NaN
}

class Checker {
 public:
  Checker(const char* cmd, Message* why) : cmd_(cmd), why_(why) {}

  // `value` must be finite.
  bool Finite(const char* field, double value) {
    if (std::isfinite(value)) return true;
    if (why_ != nullptr) why_->Set("%s: %s is not a finite number (got %g)", cmd_, field, value);
    return false;
  }

  // |value| ≤ max, e.g. "v = 0.9 m/s is outside [-0.5, 0.5] m/s (limits.v_max)".
  bool Symmetric(const char* field, double value, double max, const char* unit, const char* key) {
    if (!Finite(field, value)) return false;
    if (std::abs(value) <= max) return true;
    if (why_ != nullptr) {
      why_->Set("%s: %s = %g %s is outside [%g, %g] %s (%s)", cmd_, field, value, unit, -max, max,
                unit, key);
    }
    return false;
  }

  // x in [x_min, x_max] and y in [y_min, y_max] of the field.
  bool InField(const char* prefix, double x, double y, const FieldParams& f) {
    return FieldAxis(prefix, "x", x, f.x_min_m, f.x_max_m, "field.x_min..field.x_max") &&
           FieldAxis(prefix, "y", y, f.y_min_m, f.y_max_m, "field.y_min..field.y_max");
  }

  // A set_point target or set_trajectory point: position in the field, heading
  // finite when given, tolerance in (0, 1] m when given (one rule, one message
  // for the files and the protocol alike).
  bool Target(const char* prefix, const Waypoint& p, const FieldParams& f) {
    if (!InField(prefix, p.x_m, p.y_m, f)) return false;
    char name[48];
    if (p.has_heading && !Finite(Name(name, prefix, "h"), p.h_rad)) return false;
    if (!p.has_tolerance && p.tolerance_m == 0.0) return true;  // supervisor.arrival_tolerance
    Name(name, prefix, "tolerance");
    if (!Finite(name, p.tolerance_m)) return false;
    if (p.tolerance_m > 0.0 && p.tolerance_m <= kMaxPointTolerance_m) return true;
    if (why_ != nullptr) {
      why_->Set("%s: %s = %g m is outside (0, %g] m (leave it out for "
                "supervisor.arrival_tolerance)",
                cmd_, name, p.tolerance_m, kMaxPointTolerance_m);
    }
    return false;
  }

  // Point-list size in [min, max].
  bool Count(std::size_t n, int min, int max, const char* key) {
    if (n < static_cast<std::size_t>(min)) {
      if (why_ == nullptr) return false;
      if (min == 1) {
        why_->Set("%s: needs at least one point", cmd_);
      } else {
        why_->Set("%s: needs at least %d points (got %zu)", cmd_, min, n);
      }
      return false;
    }
    if (max < 0 || n > static_cast<std::size_t>(max)) {
      if (why_ != nullptr) why_->Set("%s: %zu points exceed %s = %d", cmd_, n, key, max);
      return false;
    }
    return true;
  }

  // follow_path speed: 0 < v ≤ v_max.
  bool PositiveSpeed(double v, double v_max) {
    if (!Finite("v", v)) return false;
    if (v > 0.0 && v <= v_max) return true;
    if (why_ != nullptr) {
      why_->Set("%s: v = %g m/s is outside (0, %g] m/s (limits.v_max)", cmd_, v, v_max);
    }
    return false;
  }

  // Consecutive follow_path points i and i+1 must be more than 1e-9 m apart.
  bool Distinct(std::size_t i, const Waypoint& a, const Waypoint& b) {
    if (std::hypot(b.x_m - a.x_m, b.y_m - a.y_m) > kCoincideDistance_m) return true;
    if (why_ != nullptr) why_->Set("%s: points %zu and %zu coincide", cmd_, i, i + 1);
    return false;
  }

  // "points[12]." for element i of a point list.
  static const char* Index(char (&buffer)[32], std::size_t i) {
    std::snprintf(buffer, sizeof buffer, "points[%zu].", i);
    return buffer;
  }

 private:
  bool FieldAxis(const char* prefix, const char* axis, double value, double lo, double hi,
                 const char* key) {
    char name[48];
    Name(name, prefix, axis);
    if (!Finite(name, value)) return false;
    if (value >= lo && value <= hi) return true;
    if (why_ != nullptr) {
      why_->Set("%s: %s = %g m is outside the field [%g, %g] m (%s)", cmd_, name, value, lo, hi,
                key);
    }
    return false;
  }

  static const char* Name(char (&buffer)[48], const char* prefix, const char* field) {
    std::snprintf(buffer, sizeof buffer, "%s%s", prefix, field);
    return buffer;
  }

  const char* cmd_;
  Message* why_;
};

}  // namespace

bool ValidateCommand(const Command& c, const Params& params, Message* why) {
  if (why != nullptr) why->Clear();
  const LimitsParams& limits = params.limits;
  const FieldParams& field = params.field;
  Checker check(CommandName(c.type).data(), why);  // names are literals: NUL-terminated
  char prefix[32];
  switch (c.type) {
    case CommandType::kSetVelocity:
      // The angle may take any finite value: the planner wraps it (docs/math.md §1).
      return check.Symmetric("v", c.v_mps, limits.v_max_mps, "m/s", "limits.v_max") &&
             check.Finite("angle", c.angle_rad) &&
             (!c.has_w ||
              check.Symmetric("w", c.w_radps, limits.w_max_radps, "rad/s", "limits.w_max"));
    case CommandType::kSetAngularVelocity:
      return check.Symmetric("w", c.w_radps, limits.w_max_radps, "rad/s", "limits.w_max");
    case CommandType::kSetPoint:
      return check.Target("", c.target, field);
    case CommandType::kSetTrajectory:
      if (!check.Count(c.points.size(), 1, params.planner.max_trajectory_points,
                       "planner.max_trajectory_points")) {
        return false;
      }
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        if (TargetOk(c.points[i], field)) continue;
        if (!check.Target(Checker::Index(prefix, i), c.points[i], field)) return false;
      }
      return true;
    case CommandType::kFollowPath:
      if (!check.Count(c.points.size(), 2, params.planner.max_path_points,
                       "planner.max_path_points") ||
          !check.PositiveSpeed(c.v_mps, limits.v_max_mps)) {
        return false;
      }
      // Positions only: a path point's heading and tolerance are not used (docs/math.md §9).
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        // The message (and its formatting) only for a point that fails.
        if (!InsideField(c.points[i], field) &&
            !check.InField(Checker::Index(prefix, i), c.points[i].x_m, c.points[i].y_m, field)) {
          return false;
        }
      }
      for (std::size_t i = 0; i + 1 < c.points.size(); ++i) {
        if (!check.Distinct(i, c.points[i], c.points[i + 1])) return false;
      }
      return true;
    case CommandType::kHalt:
      return true;
  }
  if (why != nullptr) why->Set("unknown command type %d", static_cast<int>(c.type));
  return false;
}

}  // namespace diffctl
