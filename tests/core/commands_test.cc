// Tests of ValidateCommand (core/commands.h, docs/protocol.md): every error path
// with its message, valid commands, and that validation never allocates.
#include "core/commands.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "tests/core/alloc_guard.h"

namespace diffctl {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Default Params: v_max 0.5 m/s, ω_max 6 rad/s, field x [−2.5, 2.5] m,
// y [−2, 2] m, max_trajectory_points 1000, max_path_points 20000 (params.h).
class ValidateCommandTest : public ::testing::Test {
 protected:
  // Expects `command` to be rejected with a message containing `text`.
  ::testing::AssertionResult Rejects(const Command& command, const char* text) {
    Message why;
    if (ValidateCommand(command, params_, &why)) {
      return ::testing::AssertionFailure() << "accepted; expected \"" << text << "\"";
    }
    if (why.view().find(text) == std::string_view::npos) {
      return ::testing::AssertionFailure()
             << "message \"" << why.c_str() << "\" lacks \"" << text << "\"";
    }
    return ::testing::AssertionSuccess() << why.c_str();
  }
  ::testing::AssertionResult Accepts(const Command& command) {
    Message why;
    why.Set("stale");  // must be cleared on success
    if (!ValidateCommand(command, params_, &why)) {
      return ::testing::AssertionFailure() << "rejected: " << why.c_str();
    }
    if (!why.empty())
      return ::testing::AssertionFailure() << "message not cleared: " << why.c_str();
    return ::testing::AssertionSuccess();
  }

  static Command Velocity(double v, double angle) {
    Command c;
    c.type = CommandType::kSetVelocity;
    c.v_mps = v;
    c.angle_rad = angle;
    return c;
  }
  static Command Turn(double w) {
    Command c;
    c.type = CommandType::kSetAngularVelocity;
    c.w_radps = w;
    return c;
  }
  static Command Point(Waypoint target) {
    Command c;
    c.type = CommandType::kSetPoint;
    c.target = target;
    return c;
  }
  static Command Trajectory(const std::vector<Waypoint>& points) {
    Command c;
    c.type = CommandType::kSetTrajectory;
    c.points = points;
    return c;
  }
  static Command Path(const std::vector<Waypoint>& points, double v) {
    Command c;
    c.type = CommandType::kFollowPath;
    c.points = points;
    c.v_mps = v;
    return c;
  }
  // n points on a line along x, 1 mm apart, inside the field.
  static std::vector<Waypoint> Line(int n) {
    std::vector<Waypoint> points(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) points[static_cast<std::size_t>(i)].x_m = -2.0 + 1e-4 * i;
    return points;
  }

  Params params_;
};

// ---------------------------------------------------------------- valid ----

TEST_F(ValidateCommandTest, AcceptsValidCommands) {
  EXPECT_TRUE(Accepts(Velocity(0.3, 1.0)));
  EXPECT_TRUE(Accepts(Velocity(-0.5, -1.0)));  // |v| = v_max exactly is allowed
  EXPECT_TRUE(Accepts(Velocity(0.5, 0.0)));
  EXPECT_TRUE(Accepts(Velocity(0.1, 1e6)));  // any finite angle: the planner wraps it
  Command with_w = Velocity(0.2, 0.0);
  with_w.has_w = true;
  with_w.w_radps = -6.0;  // |w| = ω_max exactly
  EXPECT_TRUE(Accepts(with_w));
  Command ignored_w = Velocity(0.2, 0.0);
  ignored_w.w_radps = kNaN;  // has_w is false: w is not part of the command
  EXPECT_TRUE(Accepts(ignored_w));
  EXPECT_TRUE(Accepts(Turn(6.0)));
  EXPECT_TRUE(Accepts(Turn(-0.1)));
  // Field corners, with and without heading, tolerance 0 (default) and 1 m.
  EXPECT_TRUE(Accepts(Point({.x_m = -2.5, .y_m = -2.0})));
  EXPECT_TRUE(Accepts(Point({.x_m = 2.5, .y_m = 2.0, .h_rad = 7.0, .has_heading = true})));
  EXPECT_TRUE(Accepts(Point({.x_m = 0.0, .y_m = 0.0, .h_rad = kNaN, .has_heading = false})));
  EXPECT_TRUE(Accepts(Point({.x_m = 1.0, .y_m = 1.0, .tolerance_m = 1.0})));
  EXPECT_TRUE(Accepts(Trajectory({{.x_m = 1.0, .y_m = 0.0}})));
  EXPECT_TRUE(Accepts(Trajectory(Line(1000))));  // exactly max_trajectory_points
  // Repeated trajectory points are allowed (each is a set_point).
  EXPECT_TRUE(Accepts(Trajectory({{.x_m = 1.0}, {.x_m = 1.0}, {.x_m = 1.0, .tolerance_m = 0.05}})));
  EXPECT_TRUE(Accepts(Path(Line(2), 0.3)));
  EXPECT_TRUE(Accepts(Path(Line(20000), 0.5)));  // exactly max_path_points, v = v_max
  // A closed path repeats its first point at the end: only neighbours must differ.
  EXPECT_TRUE(Accepts(Path({{.x_m = 0}, {.x_m = 1}, {.x_m = 1, .y_m = 1}, {.x_m = 0}}, 0.2)));
  // Path headings and tolerances are not used: not checked.
  EXPECT_TRUE(Accepts(
      Path({{.x_m = 0, .h_rad = kNaN, .has_heading = true}, {.x_m = 1, .tolerance_m = -1}}, 0.2)));
  // Two points 1e-8 m apart are distinct (the threshold is 1e-9 m).
  EXPECT_TRUE(Accepts(Path({{.x_m = 0.0}, {.x_m = 1e-8}}, 0.2)));
}

TEST_F(ValidateCommandTest, HaltIsAlwaysValid) {
  Command halt;
  halt.type = CommandType::kHalt;
  halt.v_mps = kNaN;  // fields of other commands are ignored
  halt.w_radps = kInf;
  halt.target.x_m = 99.0;
  EXPECT_TRUE(Accepts(halt));
}

TEST_F(ValidateCommandTest, NullMessageIsAllowed) {
  EXPECT_FALSE(ValidateCommand(Velocity(0.9, 0.0), params_, nullptr));
  EXPECT_TRUE(ValidateCommand(Velocity(0.1, 0.0), params_, nullptr));
}

TEST_F(ValidateCommandTest, FollowsTheConfiguredLimits) {
  params_.limits.v_max_mps = 1.0;
  EXPECT_TRUE(Accepts(Velocity(0.9, 0.0)));
  params_.limits.v_max_mps = 0.25;
  EXPECT_TRUE(Rejects(Velocity(0.3, 0.0), "is outside [-0.25, 0.25] m/s (limits.v_max)"));
  params_.field.x_max_m = 1.0;
  EXPECT_TRUE(Rejects(Point({.x_m = 1.5}), "[-2.5, 1] m"));
}

// --------------------------------------------------------- set_velocity ----

TEST_F(ValidateCommandTest, SetVelocityErrors) {
  EXPECT_TRUE(Rejects(Velocity(0.9, 0.0),
                      "set_velocity: v = 0.9 m/s is outside [-0.5, 0.5] m/s (limits.v_max)"));
  EXPECT_TRUE(Rejects(Velocity(-0.51, 0.0),
                      "set_velocity: v = -0.51 m/s is outside [-0.5, 0.5] m/s (limits.v_max)"));
  EXPECT_TRUE(Rejects(Velocity(kNaN, 0.0), "set_velocity: v is not a finite number (got nan)"));
  EXPECT_TRUE(Rejects(Velocity(kInf, 0.0), "set_velocity: v is not a finite number (got inf)"));
  EXPECT_TRUE(Rejects(Velocity(0.1, kNaN), "set_velocity: angle is not a finite number (got nan)"));
  EXPECT_TRUE(
      Rejects(Velocity(0.1, -kInf), "set_velocity: angle is not a finite number (got -inf)"));
  Command c = Velocity(0.1, 0.0);
  c.has_w = true;
  c.w_radps = 7.0;
  EXPECT_TRUE(Rejects(c, "set_velocity: w = 7 rad/s is outside [-6, 6] rad/s (limits.w_max)"));
  c.w_radps = kNaN;
  EXPECT_TRUE(Rejects(c, "set_velocity: w is not a finite number (got nan)"));
}

// ------------------------------------------------- set_angular_velocity ----

TEST_F(ValidateCommandTest, SetAngularVelocityErrors) {
  EXPECT_TRUE(Rejects(
      Turn(-6.5), "set_angular_velocity: w = -6.5 rad/s is outside [-6, 6] rad/s (limits.w_max)"));
  EXPECT_TRUE(Rejects(Turn(kNaN), "set_angular_velocity: w is not a finite number (got nan)"));
}

// ------------------------------------------------------------ set_point ----

TEST_F(ValidateCommandTest, SetPointErrors) {
  EXPECT_TRUE(Rejects(Point({.x_m = kNaN}), "set_point: x is not a finite number (got nan)"));
  EXPECT_TRUE(
      Rejects(Point({.x_m = 0, .y_m = kInf}), "set_point: y is not a finite number (got inf)"));
  EXPECT_TRUE(
      Rejects(Point({.x_m = 3.0}),
              "set_point: x = 3 m is outside the field [-2.5, 2.5] m (field.x_min..field.x_max)"));
  EXPECT_TRUE(
      Rejects(Point({.x_m = 0, .y_m = -2.25}),
              "set_point: y = -2.25 m is outside the field [-2, 2] m (field.y_min..field.y_max)"));
  EXPECT_TRUE(Rejects(Point({.x_m = 0, .y_m = 0, .h_rad = kNaN, .has_heading = true}),
                      "set_point: h is not a finite number (got nan)"));
  EXPECT_TRUE(Rejects(Point({.tolerance_m = -0.01}),
                      "set_point: tolerance = -0.01 m is outside (0, 1] m (leave it out for "
                      "supervisor.arrival_tolerance)"));
  EXPECT_TRUE(
      Rejects(Point({.tolerance_m = 1.5}), "set_point: tolerance = 1.5 m is outside (0, 1] m"));
  // One rule: a given tolerance of 0 is out of range with the same message as 2;
  // left out (0 without has_tolerance) it is supervisor.arrival_tolerance.
  EXPECT_TRUE(Rejects(Point({.tolerance_m = 0.0, .has_tolerance = true}),
                      "set_point: tolerance = 0 m is outside (0, 1] m (leave it out for "
                      "supervisor.arrival_tolerance)"));
  EXPECT_TRUE(Rejects(Point({.tolerance_m = 2.0, .has_tolerance = true}),
                      "set_point: tolerance = 2 m is outside (0, 1] m (leave it out for "
                      "supervisor.arrival_tolerance)"));
  EXPECT_TRUE(Accepts(Point({.tolerance_m = 1.0, .has_tolerance = true})));
  EXPECT_TRUE(Accepts(Point({.tolerance_m = 0.0})));
  EXPECT_TRUE(Rejects(Point({.tolerance_m = kNaN}),
                      "set_point: tolerance is not a finite number (got nan)"));
}

// ------------------------------------------------------- set_trajectory ----

TEST_F(ValidateCommandTest, SetTrajectoryErrors) {
  EXPECT_TRUE(Rejects(Trajectory({}), "set_trajectory: needs at least one point"));
  EXPECT_TRUE(Rejects(Trajectory(Line(1001)),
                      "set_trajectory: 1001 points exceed planner.max_trajectory_points = 1000"));
  std::vector<Waypoint> points = {{.x_m = 0}, {.x_m = 1}, {.x_m = 1, .y_m = 3}};
  EXPECT_TRUE(Rejects(Trajectory(points),
                      "set_trajectory: points[2].y = 3 m is outside the field [-2, 2] m "
                      "(field.y_min..field.y_max)"));
  points = {{.x_m = 0}, {.x_m = -kInf}};
  EXPECT_TRUE(
      Rejects(Trajectory(points), "set_trajectory: points[1].x is not a finite number (got -inf)"));
  points = {{.x_m = 0, .h_rad = kNaN, .has_heading = true}};
  EXPECT_TRUE(
      Rejects(Trajectory(points), "set_trajectory: points[0].h is not a finite number (got nan)"));
  points = {{.x_m = 0}, {.x_m = 0.5}, {.x_m = 1}, {.x_m = 1.5, .tolerance_m = 2}};
  EXPECT_TRUE(
      Rejects(Trajectory(points), "set_trajectory: points[3].tolerance = 2 m is outside (0, 1] m"));
}

// ---------------------------------------------------------- follow_path ----

TEST_F(ValidateCommandTest, FollowPathErrors) {
  EXPECT_TRUE(Rejects(Path({}, 0.2), "follow_path: needs at least 2 points (got 0)"));
  EXPECT_TRUE(Rejects(Path(Line(1), 0.2), "follow_path: needs at least 2 points (got 1)"));
  EXPECT_TRUE(Rejects(Path(Line(25000), 0.2),
                      "follow_path: 25000 points exceed planner.max_path_points = 20000"));
  EXPECT_TRUE(
      Rejects(Path(Line(3), 0.0), "follow_path: v = 0 m/s is outside (0, 0.5] m/s (limits.v_max)"));
  EXPECT_TRUE(Rejects(Path(Line(3), -0.2),
                      "follow_path: v = -0.2 m/s is outside (0, 0.5] m/s (limits.v_max)"));
  EXPECT_TRUE(Rejects(Path(Line(3), 0.6),
                      "follow_path: v = 0.6 m/s is outside (0, 0.5] m/s (limits.v_max)"));
  EXPECT_TRUE(Rejects(Path(Line(3), kNaN), "follow_path: v is not a finite number (got nan)"));
  std::vector<Waypoint> points = Line(4);
  points[3].x_m = 2.6;
  EXPECT_TRUE(Rejects(Path(points, 0.2),
                      "follow_path: points[3].x = 2.6 m is outside the field [-2.5, 2.5] m "
                      "(field.x_min..field.x_max)"));
  points = Line(4);
  points[1].y_m = kNaN;
  EXPECT_TRUE(
      Rejects(Path(points, 0.2), "follow_path: points[1].y is not a finite number (got nan)"));
  points = Line(8);
  points[5] = points[4];
  EXPECT_TRUE(Rejects(Path(points, 0.2), "follow_path: points 4 and 5 coincide"));
  // 1e-10 m apart is within the 1e-9 m threshold: coincident.
  points = {{.x_m = 0.5, .y_m = 0.5}, {.x_m = 0.5, .y_m = 0.5 + 1e-10}};
  EXPECT_TRUE(Rejects(Path(points, 0.2), "follow_path: points 0 and 1 coincide"));
}

// ---------------------------------------------------------- allocation ----

TEST_F(ValidateCommandTest, NeverAllocates) {
  // Every kind of command, valid and invalid, built before the guard.
  const std::vector<Waypoint> line = Line(20000);
  std::vector<Waypoint> coincide = Line(8);
  coincide[5] = coincide[4];
  const std::vector<Waypoint> outside = {{.x_m = 0}, {.x_m = 1, .y_m = 3}};
  Command with_w = Velocity(0.1, 0.0);
  with_w.has_w = true;
  with_w.w_radps = 9.0;
  Command halt;
  const std::vector<Command> commands = {Velocity(0.3, 0.0),
                                         Velocity(0.9, 0.0),
                                         Velocity(kNaN, 0.0),
                                         with_w,
                                         Turn(1.0),
                                         Turn(9.0),
                                         Point({.x_m = 1}),
                                         Point({.x_m = kNaN}),
                                         Point({.x_m = 1, .tolerance_m = 3}),
                                         Trajectory(outside),
                                         Trajectory(line),
                                         Trajectory({}),
                                         Path(line, 0.3),
                                         Path(coincide, 0.3),
                                         Path(outside, 0.3),
                                         Path(line, 0.0),
                                         halt};
  Message why;
  int accepted = 0;
  int allocations = 0;
  {
    test::AllocationGuard guard;
    for (const Command& c : commands) accepted += ValidateCommand(c, params_, &why) ? 1 : 0;
    allocations = guard.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(accepted, 5);  // velocity, turn, point, path(line), halt
}

// ------------------------------------------------------------ field table ----

TEST(CommandFieldsTest, EveryTypeHasOneEntryUnderItsName) {
  const CommandType types[] = {CommandType::kSetVelocity, CommandType::kSetAngularVelocity,
                               CommandType::kSetPoint,    CommandType::kSetTrajectory,
                               CommandType::kFollowPath,  CommandType::kHalt};
  ASSERT_EQ(std::size(types), kCommandFields.size());
  for (const CommandType type : types) {
    const CommandFields& entry = FieldsOf(type);
    EXPECT_EQ(entry.type, type);
    EXPECT_EQ(entry.name, CommandName(type));
    EXPECT_EQ(FindCommandFields(CommandName(type)), &entry);
    // Names unique within the command; a number has a unit.
    for (const CommandField& f : entry.fields()) {
      EXPECT_EQ(FindField(entry, f.name), &f) << entry.name << "." << f.name;
      if (f.type == FieldType::kNumber) {
        EXPECT_FALSE(f.unit.empty()) << entry.name << "." << f.name;
      }
      EXPECT_FALSE(f.required && f.scenario_only) << entry.name << "." << f.name;
    }
  }
  EXPECT_EQ(FindCommandFields("stop"), nullptr);
  EXPECT_EQ(FindField(FieldsOf(CommandType::kHalt), "v"), nullptr);
  // The watchdog may be turned off by a script only.
  const CommandField* watchdog = FindField(FieldsOf(CommandType::kSetVelocity), "watchdog");
  ASSERT_NE(watchdog, nullptr);
  EXPECT_TRUE(watchdog->scenario_only);
}

}  // namespace
}  // namespace diffctl
