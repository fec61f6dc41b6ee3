// Loading config files (LoadConfigText / LoadConfigFile): every error path
// with file, line, key and what is allowed; cross-key checks; the comparison
// law and bandwidth gains load; warnings only for keys that do nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/scenario.h"
#include "config/schema.h"
#include "core/ekf.h"
#include "tests/config/test_util.h"

namespace diffctl {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

using test::ErrorOf;

std::string ConfigErrorOf(const std::string& text) {
  return ErrorOf([&] { LoadConfigText(text, "profiles/a.yaml"); });
}

TEST(ConfigLoader, EmptyTextGivesDefaults) {
  const Params p = LoadConfigText("", "profiles/a.yaml");
  EXPECT_EQ(p.controller.ky, Params{}.controller.ky);
  const Params q = LoadConfigText("# only a comment\n", "profiles/a.yaml");
  EXPECT_EQ(q.robot.mass_kg, Params{}.robot.mass_kg);
}

TEST(ConfigLoader, SetsKeysOfEveryType) {
  const Params p = LoadConfigText(R"(robot:
  wheel_radius: 0.03
encoder:
  quadrature: 2
  pulses_per_rev: 1024
limits:
  saturation: keep_curvature
controller:
  law: kanayama
  adaptive: false
  epsilon: [1, 2, 3, 4]
  theta_min: [0.1, 0, 0.1, 0]
  theta_max: auto
planner:
  accel: 0.25
  turn_rate: auto
runtime:
  priorities: {control: 90, log: 10}
  cpu_affinity: 2
)",
                                  "profiles/a.yaml");
  EXPECT_EQ(p.robot.wheel_radius_m, 0.03);
  EXPECT_EQ(p.encoder.quadrature, 2);
  EXPECT_EQ(p.encoder.pulses_per_rev, 1024);
  EXPECT_EQ(p.limits.saturation, WheelSaturation::kKeepCurvature);
  EXPECT_EQ(p.controller.law, TrackingLawForm::kKanayama);
  EXPECT_FALSE(p.controller.adaptive);
  EXPECT_EQ(p.controller.epsilon, (std::array<double, 4>{1, 2, 3, 4}));
  ASSERT_TRUE(p.controller.theta_min.has_value());
  EXPECT_EQ(*p.controller.theta_min, (std::array<double, 4>{0.1, 0, 0.1, 0}));
  EXPECT_FALSE(p.controller.theta_max.has_value());
  ASSERT_TRUE(p.planner.accel_mps2.has_value());
  EXPECT_EQ(*p.planner.accel_mps2, 0.25);
  EXPECT_FALSE(p.planner.turn_rate_radps.has_value());
  // Priorities in Params order: control, supervisor, vision, script, log.
  EXPECT_EQ(p.runtime.priorities, (std::array<int, 5>{90, 70, 60, 50, 10}));
  EXPECT_EQ(p.runtime.cpu_affinity, 2);
  // Keys not given keep their defaults.
  EXPECT_EQ(p.robot.track_width_m, Params{}.robot.track_width_m);
}

TEST(ConfigLoader, UnknownKeyAtEachLevel) {
  EXPECT_EQ(ConfigErrorOf("robot:\n  mass: 0.6\n  mas: 1\n"),
            "profiles/a.yaml:3: unknown key 'robot.mas' (known keys of robot: mass, inertia, "
            "wheel_radius, track_width, wheel_inertia, linear_damping, angular_damping)");
  EXPECT_THAT(
      ConfigErrorOf("field: {}\nplnner:\n  speed: 1\n"),
      AllOf(StartsWith("profiles/a.yaml:2: unknown key 'plnner' (known sections of a config: "
                       "robot, motor, encoder, limits, controller, planner,"),
            HasSubstr("field, board, pose_source)")));
  EXPECT_THAT(
      ConfigErrorOf("runtime:\n  priorities:\n    contrl: 80\n"),
      AllOf(StartsWith("profiles/a.yaml:3: unknown key 'runtime.priorities.contrl'"),
            HasSubstr("known keys of runtime.priorities: control, supervisor, vision, script, "
                      "log)")));
  // Scenario-only sections are unknown in a config.
  EXPECT_THAT(ConfigErrorOf("plant:\n  model: kinematic\n"),
              StartsWith("profiles/a.yaml:1: unknown key 'plant'"));
}

TEST(ConfigLoader, RenamedPriorityKeysGiveTheirNewName) {
  // The tasks are control, supervisor, vision, script, log; their old names
  // are refused with the new one, never read as something else.
  EXPECT_EQ(ConfigErrorOf("runtime:\n  priorities:\n    control: 80\n    command: 50\n"),
            "profiles/a.yaml:4: runtime.priorities.command is now runtime.priorities.script: "
            "rename the key (known keys of runtime.priorities: control, supervisor, vision, "
            "script, log)");
  EXPECT_THAT(ConfigErrorOf("runtime: {priorities: {telemetry: 20}}\n"),
              StartsWith("profiles/a.yaml:1: runtime.priorities.telemetry is now "
                         "runtime.priorities.log: rename the key"));
  // The new names set the script and log tasks' priorities.
  const Params p = LoadConfigText("runtime: {priorities: {script: 45, log: 15}}\n", "a.yaml");
  EXPECT_EQ(p.runtime.priorities, (std::array<int, 5>{80, 70, 60, 45, 15}));
}

TEST(ConfigLoader, SectionsAndGroupsMustBeMaps) {
  EXPECT_THAT(ConfigErrorOf("robot: 5\n"),
              AllOf(StartsWith("profiles/a.yaml:1: robot: expected a map of keys (got 5;"),
                    HasSubstr("mass, inertia")));
  EXPECT_THAT(ConfigErrorOf("runtime:\n  priorities: 80\n"),
              StartsWith("profiles/a.yaml:2: runtime.priorities: expected a map of keys (got 80; "
                         "allowed: keys control, supervisor"));
  EXPECT_THAT(
      ConfigErrorOf("- robot\n"),
      StartsWith("profiles/a.yaml:1: (top level): expected a map of sections (got [robot];"));
  // A section with every key commented out is empty, not an error.
  EXPECT_NO_THROW(LoadConfigText("robot:\n  # mass: 1\n", "profiles/a.yaml"));
}

TEST(ConfigLoader, WrongType) {
  EXPECT_EQ(ConfigErrorOf("robot:\n  mass: heavy\n"),
            "profiles/a.yaml:2: robot.mass: expected a number (got heavy; allowed: 0 < mass <= "
            "1000 [kg])");
  // A quoted number is a string.
  EXPECT_THAT(ConfigErrorOf("robot:\n  mass: \"0.6\"\n"),
              HasSubstr("robot.mass: expected a number (got 0.6;"));
  EXPECT_THAT(ConfigErrorOf("robot:\n  mass: [1]\n"),
              HasSubstr("robot.mass: expected a number (got [1];"));
  // An empty value is null; the message points at the key's line.
  EXPECT_THAT(ConfigErrorOf("robot:\n  mass:\n  inertia: 1\n"),
              StartsWith("profiles/a.yaml:2: robot.mass: expected a number (got null;"));
  EXPECT_THAT(
      ConfigErrorOf("encoder:\n  pulses_per_rev: 512.5\n"),
      StartsWith("profiles/a.yaml:2: encoder.pulses_per_rev: expected an integer (got 512.5; "
                 "allowed: an integer, 1 <= pulses_per_rev <= 10000000 [1/motor turn])"));
  EXPECT_EQ(
      ConfigErrorOf("runtime:\n  lock_memory: yes\n"),
      "profiles/a.yaml:2: runtime.lock_memory: expected true or false (got yes; allowed: true, "
      "false)");
  EXPECT_THAT(ConfigErrorOf("planner:\n  accel: fast\n"),
              HasSubstr("planner.accel: expected a number or auto (got fast; allowed: auto, or 0 < "
                        "accel <= 1000 [m/s²])"));
  EXPECT_THAT(
      ConfigErrorOf("controller:\n  theta_min: automatic\n"),
      HasSubstr("controller.theta_min: expected a list of 4 numbers or auto (got automatic;"));
  EXPECT_THAT(ConfigErrorOf("controller:\n  epsilon: 5\n"),
              HasSubstr("controller.epsilon: expected a list of 4 numbers (got 5;"));
}

TEST(ConfigLoader, OutOfRangeAtBothBounds) {
  // Open lower bound: 0 is out, the smallest positive number is in.
  EXPECT_EQ(ConfigErrorOf("robot:\n  mass: 0\n"),
            "profiles/a.yaml:2: robot.mass: out of range (got 0; allowed: 0 < mass <= 1000 [kg])");
  EXPECT_NO_THROW(LoadConfigText("robot: {mass: 1e-300}\n", "a.yaml"));
  // Closed upper bound: 1000 is in, a bit more is out.
  EXPECT_NO_THROW(LoadConfigText("robot: {mass: 1000}\n", "a.yaml"));
  EXPECT_THAT(
      ConfigErrorOf("\n\nrobot:\n  mass: 1000.001\n"),
      StartsWith("profiles/a.yaml:4: robot.mass: out of range (got 1000.001; allowed: 0 < mass "
                 "<= 1000 [kg])"));
  // Closed lower bound.
  EXPECT_NO_THROW(LoadConfigText("robot: {wheel_inertia: 0}\n", "a.yaml"));
  EXPECT_THAT(ConfigErrorOf("robot:\n  wheel_inertia: -1e-9\n"),
              HasSubstr("robot.wheel_inertia: out of range (got -1e-9; allowed: 0 <= wheel_inertia "
                        "<= 10 [kg·m²])"));
  // Open upper bound.
  EXPECT_THAT(
      ConfigErrorOf("ekf:\n  gate_probability: 1\n"),
      HasSubstr("ekf.gate_probability: out of range (got 1; allowed: 0 < gate_probability < 1)"));
  EXPECT_THAT(ConfigErrorOf("ekf:\n  gate_probability: 0\n"),
              HasSubstr("ekf.gate_probability: out of range"));
  // Integers.
  EXPECT_THAT(
      ConfigErrorOf("runtime:\n  priorities:\n    vision: 100\n"),
      StartsWith("profiles/a.yaml:3: runtime.priorities.vision: out of range (got 100; allowed: "
                 "an integer, 1 <= vision <= 99)"));
  EXPECT_THAT(ConfigErrorOf("runtime:\n  priorities: {script: 0}\n"),
              HasSubstr("runtime.priorities.script: out of range (got 0;"));
  EXPECT_THAT(ConfigErrorOf("runtime:\n  cpu_affinity: -2\n"),
              HasSubstr("runtime.cpu_affinity: out of range (got -2; allowed: an integer, -1 <= "
                        "cpu_affinity <= 1023)"));
  EXPECT_THAT(
      ConfigErrorOf("encoder:\n  quadrature: 3\n"),
      HasSubstr(
          "encoder.quadrature: not an allowed value (got 3; allowed: 1, 2, 4 [edges/pulse])"));
  EXPECT_THAT(ConfigErrorOf("planner:\n  max_path_points: 1\n"),
              HasSubstr("planner.max_path_points: out of range (got 1; allowed: an integer, 2 <= "
                        "max_path_points <= 10000000)"));
  EXPECT_THAT(
      ConfigErrorOf("runtime:\n  physics_rate: 9.99\n"),
      HasSubstr("runtime.physics_rate: out of range (got 9.99; allowed: 10 <= physics_rate <= "
                "1e5 [Hz])"));
  // Within a list: the element is named.
  EXPECT_THAT(
      ConfigErrorOf("controller:\n  epsilon: [1, 2, -3, 4]\n"),
      StartsWith("profiles/a.yaml:2: controller.epsilon[2]: out of range (got -3; allowed: 4 "
                 "numbers, each 0 <= epsilon <= 1e9)"));
}

TEST(ConfigLoader, NonFiniteNumbers) {
  EXPECT_EQ(
      ConfigErrorOf("controller:\n  kx: .nan\n"),
      "profiles/a.yaml:2: controller.kx: not a finite number (got .nan; allowed: 0 < kx <= 100 "
      "[1/s])");
  EXPECT_THAT(ConfigErrorOf("controller:\n  kx: .inf\n"),
              HasSubstr("controller.kx: not a finite number"));
  EXPECT_THAT(ConfigErrorOf("field:\n  x_min: -.inf\n"),
              HasSubstr("field.x_min: not a finite number"));
  EXPECT_THAT(ConfigErrorOf("ekf:\n  bias_prior: [0.1, .nan, 0.1]\n"),
              HasSubstr("ekf.bias_prior[1]: not a finite number (got .nan;"));
  EXPECT_THAT(ConfigErrorOf("planner:\n  accel: .nan\n"),
              HasSubstr("planner.accel: not a finite number"));
}

TEST(ConfigLoader, BadEnum) {
  EXPECT_EQ(
      ConfigErrorOf("controller:\n  law: lqr\n"),
      "profiles/a.yaml:2: controller.law: unknown choice (got lqr; allowed: chapter, kanayama, "
      "pure_pursuit)");
  EXPECT_THAT(ConfigErrorOf("planner:\n  mode: Ghost\n"),
              HasSubstr("planner.mode: unknown choice (got Ghost; allowed: ghost, chapter)"));
  EXPECT_THAT(
      ConfigErrorOf("runtime:\n  overrun_policy: [warn]\n"),
      HasSubstr("runtime.overrun_policy: expected one of the choices (got [warn]; allowed: warn, "
                "halt)"));
}

TEST(ConfigLoader, WrongListLength) {
  EXPECT_EQ(
      ConfigErrorOf("controller:\n  epsilon: [1, 2, 3]\n"),
      "profiles/a.yaml:2: controller.epsilon: wrong list length, expected a list of 4 numbers "
      "(got [1, 2, 3]; allowed: 4 numbers, each 0 <= epsilon <= 1e9)");
  EXPECT_THAT(
      ConfigErrorOf("controller:\n  theta_max: [1, 2, 3, 4, 5]\n"),
      HasSubstr("controller.theta_max: wrong list length, expected a list of 4 numbers or auto"));
  EXPECT_THAT(ConfigErrorOf("ekf:\n  bias_prior: []\n"),
              HasSubstr("ekf.bias_prior: wrong list length"));
}

TEST(ConfigLoader, YamlSyntaxErrorNamesFileAndLine) {
  EXPECT_THAT(ConfigErrorOf("robot:\n  mass: 0.6\n  inertia: [1, 2\n"),
              AllOf(StartsWith("profiles/a.yaml:4: YAML syntax error: "), HasSubstr("flow")));
  EXPECT_THAT(ConfigErrorOf("robot:\n  mass: 1\n bad: 2\n"),
              StartsWith("profiles/a.yaml:3: YAML syntax error: "));
}

TEST(ConfigLoader, DuplicateKey) {
  EXPECT_EQ(ConfigErrorOf("robot:\n  mass: 1\n  mass: 2\n"),
            "profiles/a.yaml:3: duplicate key 'robot.mass'");
}

TEST(ConfigLoader, MissingFile) {
  EXPECT_EQ(ErrorOf([] { LoadConfigFile("/nonexistent/profile.yaml"); }),
            "/nonexistent/profile.yaml: cannot read the config file");
}

TEST(ConfigLoader, AllOrNothing) {
  // Good keys first, then a bad one: nothing is returned, the call throws.
  Params p;
  p.controller.kx = 7.0;
  EXPECT_THROW(p = LoadConfigText("controller:\n  kx: 2\n  ky: 10\n  kh: -1\n", "a.yaml"),
               diffctl::ConfigError);
  EXPECT_EQ(p.controller.kx, 7.0);
  EXPECT_EQ(p.controller.ky, Params{}.controller.ky);
}

TEST(ConfigLoader, CrossKeyFieldEdges) {
  EXPECT_EQ(
      ConfigErrorOf("field:\n  x_min: 1\n  x_max: 1\n"),
      "profiles/a.yaml:3: field.x_max: field.x_min must be less than field.x_max (got field.x_min "
      "= 1, field.x_max = 1; allowed: field.x_min < field.x_max [m])");
  // The newest key is blamed: here x_min, set after x_max.
  EXPECT_THAT(
      ConfigErrorOf("field:\n  x_max: 0\n  x_min: 0.5\n"),
      StartsWith("profiles/a.yaml:3: field.x_min: field.x_min must be less than field.x_max"));
  EXPECT_THAT(
      ConfigErrorOf("field:\n  y_max: -3\n"),
      StartsWith("profiles/a.yaml:2: field.y_max: field.y_min must be less than field.y_max "
                 "(got field.y_min = -2, field.y_max = -3;"));
}

TEST(ConfigLoader, CrossKeySpeedWithinLimit) {
  EXPECT_EQ(
      ConfigErrorOf("limits:\n  v_max: 0.2\n"),
      "profiles/a.yaml:2: limits.v_max: planner.speed exceeds limits.v_max (got planner.speed = "
      "0.3, limits.v_max = 0.2; allowed: planner.speed <= limits.v_max [m/s])");
  EXPECT_NO_THROW(LoadConfigText("limits: {v_max: 0.3}\n", "a.yaml"));
}

TEST(ConfigLoader, CrossKeyPeriodsOnThePhysicsGrid) {
  // 0.0525 s × 1000 Hz = 52.5 steps.
  EXPECT_EQ(
      ConfigErrorOf("controller:\n  period: 0.0525\n"),
      "profiles/a.yaml:2: controller.period: controller.period is not a whole number of physics "
      "steps (got controller.period = 0.0525, runtime.physics_rate = 1000, 52.5 steps; allowed: "
      "controller.period × runtime.physics_rate an integer >= 1, within 1e-6)");
  // 0.1 s × 333 Hz = 33.3 steps; the rate was set last, so it is blamed.
  EXPECT_THAT(
      ConfigErrorOf("controller: {period: 0.1}\nruntime:\n  physics_rate: 333\n"),
      StartsWith("profiles/a.yaml:3: runtime.physics_rate: controller.period is not a whole "
                 "number of physics steps"));
  EXPECT_THAT(
      ConfigErrorOf("supervisor:\n  period: 0.1005\n"),
      AllOf(StartsWith("profiles/a.yaml:2: supervisor.period: supervisor.period is not a whole "
                       "number"),
            HasSubstr("supervisor.period = 0.1005, runtime.physics_rate = 1000")));
  // 0.052 × 1000 = 52.000000000000004: within 1e-6 of an integer.
  EXPECT_NO_THROW(
      LoadConfigText("controller: {period: 0.052}\nruntime: {physics_rate: 1000}\n", "a.yaml"));
  // 0.01 × 250 = 2.5.
  EXPECT_THAT(ConfigErrorOf("controller: {period: 0.01}\nruntime: {physics_rate: 250}\n"),
              HasSubstr("2.5 steps"));
}

TEST(ConfigLoader, CrossKeySupervisorNotFasterThanControl) {
  EXPECT_EQ(
      ConfigErrorOf("controller:\n  period: 0.2\n"),
      "profiles/a.yaml:2: controller.period: supervisor.period is shorter than controller.period "
      "(got supervisor.period = 0.1, controller.period = 0.2; allowed: supervisor.period >= "
      "controller.period [s])");
  EXPECT_NO_THROW(LoadConfigText("controller: {period: 0.1}\n", "a.yaml"));
}

TEST(ConfigLoader, CrossKeyHistoryRingWithinTheEkfBound) {
  // ceil(5 / 0.001) + 2 = 5002 entries > 4096.
  EXPECT_EQ(
      ConfigErrorOf("controller:\n  period: 0.001\nekf:\n  history_s: 5\n"),
      "profiles/a.yaml:4: ekf.history_s: ekf.history_s / controller.period gives a history ring "
      "over 4096 entries (got ekf.history_s = 5, controller.period = 0.001, 5002 entries; "
      "allowed: ceil(ekf.history_s / controller.period) + 2 <= 4096 entries)");
  // The period was set last, so it is blamed.
  EXPECT_THAT(ConfigErrorOf("ekf: {history_s: 5}\ncontroller:\n  period: 0.001\n"),
              StartsWith("profiles/a.yaml:3: controller.period: ekf.history_s / controller.period "
                         "gives a history ring over 4096 entries"));
  // The longest history at the default period loads.
  EXPECT_NO_THROW(LoadConfigText("ekf: {history_s: 10}\n", "a.yaml"));
}

TEST(ConfigLoader, HistoryRingBoundAgreesWithTheEkf) {
  // Around the bound (4094 periods of history), the loader refuses exactly
  // the configs whose Ekf would throw, and the loaded ones construct.
  const EkfParams ekf;
  const DriveGeometry geometry = Params{}.robot.geometry();
  int refused = 0;
  for (const double history_s : {4.0, 4.093, 4.094, 4.0940001, 4.095, 4.5}) {
    const std::string text =
        "controller: {period: 0.001}\nekf: {history_s: " + FormatNumber(history_s) + "}\n";
    EkfParams p = ekf;
    p.history_s = history_s;
    bool ekf_throws = false;
    try {
      Ekf(p, geometry, 0.001);
    } catch (const std::invalid_argument&) {
      ekf_throws = true;
    }
    bool loader_refuses = false;
    try {
      LoadConfigText(text, "a.yaml");
    } catch (const ConfigError&) {
      loader_refuses = true;
    }
    EXPECT_EQ(loader_refuses, ekf_throws) << "history_s = " << history_s;
    refused += loader_refuses ? 1 : 0;
  }
  // 4.094 s is exactly 4096 entries, the longest that loads: three refused.
  EXPECT_EQ(refused, 3);
  EXPECT_NO_THROW(LoadConfigText("controller: {period: 0.001}\nekf: {history_s: 4.094}\n", "a"));
}

TEST(ConfigLoader, CrossKeyThetaBounds) {
  EXPECT_THAT(
      ConfigErrorOf("controller:\n  theta_min: [1, 0, 1, 0]\n  theta_max: [2, 1, 1, 1]\n"),
      AllOf(StartsWith("profiles/a.yaml:3: controller.theta_max: theta_min[2] is not below "
                       "theta_max[2]"),
            HasSubstr("controller.theta_min = [1, 0, 1, 0], controller.theta_max = [2, 1, 1, 1]")));
  // With one of them auto there is nothing to compare.
  EXPECT_NO_THROW(LoadConfigText("controller:\n  theta_min: [5, 5, 5, 5]\n", "a.yaml"));
}

TEST(ConfigLoader, ComparisonLawAndBandwidthGainsLoad) {
  // The pure-pursuit comparison law is a choice of controller.law.
  EXPECT_EQ(LoadConfigText("controller:\n  law: pure_pursuit\n  lookahead: 0.1\n", "a.yaml")
                .controller.law,
            TrackingLawForm::kPurePursuit);
  // Bandwidth gains with an explicit bandwidth.
  EXPECT_NO_THROW(LoadConfigText("controller:\n  gains: bandwidth\n  bandwidth: 3\n", "a.yaml"));
}

TEST(ConfigLoader, KeysThatTakeEffectDoNotWarn) {
  std::vector<std::string> warnings;
  LoadConfigText(
      "controller: {kv: 3}\nsupervisor: {command_timeout: 1}\nruntime: {priorities: {vision: "
      "30}}\n",
      "a.yaml", &warnings);
  // The MRAC gain, the command watchdog and a task priority all take effect.
  EXPECT_TRUE(warnings.empty());
  // A key that is in effect gives no warning; nor does a key left at its default.
  warnings.clear();
  LoadConfigText("controller: {kv: 3, bandwidth: 8}\n", "a.yaml", &warnings);
  EXPECT_TRUE(warnings.empty());
  // Restating a default (as profiles/rac.yaml does for every key) is quiet,
  // `auto` included.
  warnings.clear();
  LoadConfigText("controller: {bandwidth: auto, kv: 2.4, kx: 1}\n", "a.yaml", &warnings);
  EXPECT_TRUE(warnings.empty());
}

TEST(ConfigLoader, KeysOfTheOtherGainModeWarn) {
  std::vector<std::string> warnings;
  const Params p = LoadConfigText("controller:\n  kx: 2\n  damping: 0.8\n", "a.yaml", &warnings);
  EXPECT_EQ(p.controller.gains, GainMode::kBandwidth);  // the default
  EXPECT_EQ(p.controller.damping, 0.8);
  EXPECT_THAT(warnings, ElementsAre("controller.kx = 2 has no effect under controller.gains: "
                                    "bandwidth (set gains: manual to use it)"));
  warnings.clear();
  LoadConfigText("controller: {gains: manual, ky: 90, bandwidth: 5, schedule_speed_min: 0.1}\n",
                 "a.yaml", &warnings);
  EXPECT_THAT(warnings,
              ElementsAre("controller.bandwidth = 5 has no effect under controller.gains: manual "
                          "(it is a bandwidth-gains key)",
                          "controller.schedule_speed_min = 0.1 has no effect under "
                          "controller.gains: manual (it is a bandwidth-gains key)"));
  EXPECT_EQ(ConfigErrorOf("controller: {damping: 0}\n"),
            "profiles/a.yaml:1: controller.damping: out of range (got 0; allowed: auto, or 0 < "
            "damping <= 10)");
}

}  // namespace
}  // namespace diffctl

namespace diffctl {
namespace {

TEST(ConfigLoader, PoseSourceKeys) {
  const Params p = LoadConfigText(
      "pose_source:\n  type: ssl_vision\n  team: blue\n  robot_id: 7\n  cameras: [0, 3]\n"
      "  min_confidence: 0.8\n  listen: 224.5.23.2:10006\n  interface: 192.168.1.20\n",
      "profiles/a.yaml");
  EXPECT_EQ(p.pose_source.type, PoseSourceType::kSslVision);
  EXPECT_EQ(p.pose_source.team, SslTeam::kBlue);
  EXPECT_EQ(p.pose_source.robot_id, 7);
  EXPECT_EQ(p.pose_source.cameras, (std::vector<int>{0, 3}));
  EXPECT_EQ(p.pose_source.listen, "224.5.23.2:10006");  // the league's group: valid, never joined here
  const Params q = LoadConfigText("pose_source:\n  type: udp\n  listen: '[::1]:9000'\n  cameras: 2\n",
                                  "profiles/a.yaml");
  EXPECT_EQ(q.pose_source.cameras, (std::vector<int>{2}));
  EXPECT_EQ(ConfigErrorOf("pose_source:\n  type: udp\n  listen: localhost:10010\n"),
            "profiles/a.yaml:3: pose_source.listen: not a numeric IPv4 address (names are not "
            "looked up) (got localhost:10010; allowed: address:port with a numeric address, e.g. "
            "127.0.0.1:10010 or [::1]:10010)");
  EXPECT_THAT(ConfigErrorOf("pose_source:\n  type: udp\n  listen: 127.0.0.1:0\n"),
              HasSubstr("the port must be a number from 1 to 65535"));
  EXPECT_THAT(ConfigErrorOf("pose_source:\n  type: ssl_vision\n  interface: eth0\n"),
              HasSubstr("pose_source.interface: not a numeric IPv4 address"));
  EXPECT_THAT(ConfigErrorOf("pose_source:\n  cameras: [1, 64]\n"),
              HasSubstr("pose_source.cameras[1]"));
  EXPECT_THAT(ConfigErrorOf("pose_source:\n  cameras: {a: 1}\n"),
              HasSubstr("expected a list of integers"));
  EXPECT_THAT(ConfigErrorOf("pose_source:\n  type: camera\n"), HasSubstr("unknown choice"));
}

}  // namespace
}  // namespace diffctl
