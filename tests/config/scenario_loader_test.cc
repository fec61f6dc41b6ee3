// Loading scenarios (LoadScenarioText / LoadScenarioFile): top keys, the
// config path, overrides merged key by key, plant, vision, commands, events,
// what the kinematic plant refuses and warnings.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "config/scenario.h"
#include "config/schema.h"
#include "tests/config/test_util.h"

namespace diffctl {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr const char* kName = "scenarios/x.yaml";

using test::ErrorOf;

Scenario Load(const std::string& text) { return LoadScenarioText(text, kName, "scenarios"); }
std::string ScenarioErrorOf(const std::string& text) {
  return ErrorOf([&] { Load(text); });
}

// A file in a fresh directory under the test temp dir; removed with the test.
class TempFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / (std::string("diffctl_config_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& relative, const std::string& text) {
    const fs::path path = dir_ / relative;
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
    return path.string();
  }
  fs::path dir_;
};

TEST(ScenarioLoader, DefaultsWithoutConfig) {
  const Scenario s = Load("duration: 30\nseed: 7\n");
  EXPECT_EQ(s.path, kName);
  EXPECT_EQ(s.config_path, "");
  EXPECT_EQ(s.duration_s, 30.0);
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.params.controller.ky, Params{}.controller.ky);
  EXPECT_EQ(s.plant.model, PlantModel::kDynamic);  // the dynamic plant by default
  EXPECT_FALSE(s.plant.perfect_state);
  EXPECT_TRUE(s.vision.enabled);  // the chapter's robot has its overhead camera
  EXPECT_TRUE(s.commands.empty());
  EXPECT_TRUE(s.warnings.empty());
  // An empty scenario is the default one.
  EXPECT_EQ(Load("").duration_s, Scenario{}.duration_s);
}

TEST(ScenarioLoader, DurationRange) {
  EXPECT_EQ(ScenarioErrorOf("seed: 1\nduration: 0\n"),
            "scenarios/x.yaml:2: duration: out of range (got 0; allowed: 0 < duration <= 1e6 [s])");
  EXPECT_NO_THROW(Load("duration: 1e6\n"));
  EXPECT_THAT(ScenarioErrorOf("duration: 1000000.5\n"), HasSubstr("duration: out of range"));
  EXPECT_THAT(ScenarioErrorOf("duration: long\n"),
              HasSubstr("duration: expected a number (got long;"));
  EXPECT_THAT(ScenarioErrorOf("duration: .inf\n"), HasSubstr("duration: not a finite number"));
}

TEST(ScenarioLoader, Seed) {
  EXPECT_EQ(Load("seed: 18446744073709551615\n").seed, 18446744073709551615u);
  EXPECT_EQ(Load("seed: 0\n").seed, 0u);
  EXPECT_EQ(
      ScenarioErrorOf("seed: -1\n"),
      "scenarios/x.yaml:1: seed: expected a non-negative integer (got -1; allowed: an integer, "
      "0 <= seed <= 18446744073709551615)");
  EXPECT_THAT(ScenarioErrorOf("seed: 1.5\n"), HasSubstr("seed: expected a non-negative integer"));
  EXPECT_THAT(ScenarioErrorOf("seed: 18446744073709551616\n"),
              HasSubstr("seed: expected a non-negative"));
  EXPECT_THAT(ScenarioErrorOf("seed: [1]\n"),
              HasSubstr("seed: expected a non-negative integer (got [1];"));
}

TEST(ScenarioLoader, UnknownTopKey) {
  EXPECT_THAT(
      ScenarioErrorOf("duration: 5\nplnat: {}\n"),
      AllOf(StartsWith("scenarios/x.yaml:2: unknown key 'plnat' (known top-level keys: duration, "
                       "seed, config, robot, motor,"),
            HasSubstr("field, board, pose_source, plant, vision, commands, events)")));
  EXPECT_THAT(
      ScenarioErrorOf("plant:\n  mass: 1\n"),
      StartsWith("scenarios/x.yaml:2: unknown key 'plant.mass' (known keys of plant: model, "
                 "mass_scale,"));
  EXPECT_THAT(ScenarioErrorOf("duration: 5\nduration: 6\n"),
              StartsWith("scenarios/x.yaml:2: duplicate key 'duration'"));
  EXPECT_THAT(ScenarioErrorOf("- duration\n"), HasSubstr("(top level): expected a map"));
}

TEST(ScenarioLoader, YamlSyntaxError) {
  EXPECT_THAT(ScenarioErrorOf("duration: 5\ncommands:\n  - {t: 0, cmd: halt\n"),
              StartsWith("scenarios/x.yaml:4: YAML syntax error: "));
}

TEST(ScenarioLoader, ConfigRelativeToTheScenarioFile) {
  const std::string root = DIFFCTL_SOURCE_DIR;
  const Scenario s = LoadScenarioText("config: ../profiles/rac.yaml\n", kName, root + "/scenarios");
  EXPECT_EQ(s.config_path, fs::path(root + "/profiles/rac.yaml").lexically_normal().string());
}

TEST(ScenarioLoader, ConfigRelativeToTheRepoRoot) {
  // Not found next to the scenario (base dir does not exist); found in the
  // current directory (tests run from the repo root) or under DIFFCTL_SOURCE_DIR.
  const Scenario s = LoadScenarioText("config: profiles/rac.yaml\n", kName, "/nonexistent");
  EXPECT_THAT(s.config_path, HasSubstr("profiles/rac.yaml"));
  EXPECT_EQ(s.params.controller.kx, Params{}.controller.kx);
}

TEST(ScenarioLoader, MissingConfigNamesTheTriedPaths) {
  const std::string root = DIFFCTL_SOURCE_DIR;
  EXPECT_EQ(ErrorOf([] {
              LoadScenarioText("duration: 5\nconfig: profiles/nope.yaml\n", kName, "/base");
            }),
            "scenarios/x.yaml:2: config: file not found (got profiles/nope.yaml; tried: "
            "/base/profiles/nope.yaml, profiles/nope.yaml, " +
                fs::path(root + "/profiles/nope.yaml").lexically_normal().string() + ")");
  EXPECT_THAT(ScenarioErrorOf("config: [a]\n"),
              HasSubstr("config: expected a file path (got [a];"));
}

using ScenarioFiles = TempFiles;

TEST_F(ScenarioFiles, OverridesAreMergedKeyByKey) {
  Write("profiles/p.yaml", "controller:\n  kx: 2\n  ky: 40\nlimits:\n  v_max: 0.4\n");
  const std::string path = Write(
      "scenarios/s.yaml", "config: ../profiles/p.yaml\ncontroller: {kx: 3}\nlimits: {w_max: 5}\n");
  const Scenario s = LoadScenarioFile(path);
  EXPECT_EQ(s.path, path);
  EXPECT_EQ(s.config_path, (dir_ / "profiles/p.yaml").lexically_normal().string());
  EXPECT_EQ(s.params.controller.kx, 3.0);                     // scenario
  EXPECT_EQ(s.params.controller.ky, 40.0);                    // config
  EXPECT_EQ(s.params.controller.kh, Params{}.controller.kh);  // default
  EXPECT_EQ(s.params.limits.v_max_mps, 0.4);
  EXPECT_EQ(s.params.limits.w_max_radps, 5.0);
}

TEST_F(ScenarioFiles, ConfigAppliesWhereverItIsWritten) {
  // `config:` after the overrides still goes under them.
  Write("p.yaml", "controller:\n  kx: 2\n");
  const Scenario s = LoadScenarioFile(Write("s.yaml", "controller: {kx: 3}\nconfig: p.yaml\n"));
  EXPECT_EQ(s.params.controller.kx, 3.0);
}

TEST_F(ScenarioFiles, ErrorsInTheConfigNameTheConfigFile) {
  const std::string config = Write("p.yaml", "robot:\n  mass: 1\n  massx: 2\n");
  const std::string scenario = Write("s.yaml", "config: p.yaml\n");
  EXPECT_EQ(ErrorOf([&] { LoadScenarioFile(scenario); }),
            fs::path(config).lexically_normal().string() +
                ":3: unknown key 'robot.massx' (known keys of robot: mass, inertia, wheel_radius, "
                "track_width, wheel_inertia, linear_damping, angular_damping)");
}

TEST_F(ScenarioFiles, CrossKeyCheckBlamesTheNewestKey) {
  // The config sets planner.speed, the scenario lowers v_max below it.
  Write("p.yaml", "planner:\n  speed: 0.3\n");
  const std::string scenario = Write("s.yaml", "config: p.yaml\n\nlimits:\n  v_max: 0.25\n");
  EXPECT_EQ(ErrorOf([&] { LoadScenarioFile(scenario); }),
            scenario +
                ":4: limits.v_max: planner.speed exceeds limits.v_max (got planner.speed = 0.3, "
                "limits.v_max = 0.25; allowed: planner.speed <= limits.v_max [m/s])");
}

TEST_F(ScenarioFiles, MissingScenarioFile) {
  const std::string path = (dir_ / "none.yaml").string();
  EXPECT_EQ(ErrorOf([&] { LoadScenarioFile(path); }), path + ": cannot read the scenario file");
}

TEST(ScenarioLoader, OverridesAreValidatedLikeTheConfig) {
  EXPECT_EQ(
      ScenarioErrorOf("duration: 5\ncontroller: {kx: -1}\n"),
      "scenarios/x.yaml:2: controller.kx: out of range (got -1; allowed: 0 < kx <= 100 [1/s])");
}

TEST(ScenarioLoader, SetOverridesGoOverTheFileAndAreChecked) {
  const std::string text = "controller: {kx: 3}\nplant: {model: dynamic}\n";
  auto load = [&](std::vector<std::string> sets) {
    return LoadScenarioText(text, kName, "scenarios", sets);
  };
  const Scenario s = load({"controller.kx=5", "controller.adaptive=false", "plant.mass_scale=1.5",
                           "controller.epsilon=[1, 2, 3, 4]", "plant.perfect_state=true"});
  EXPECT_EQ(s.params.controller.kx, 5.0);  // later wins over the file
  EXPECT_FALSE(s.params.controller.adaptive);
  EXPECT_EQ(s.plant.mass_scale, 1.5);
  EXPECT_EQ(s.params.controller.epsilon, (std::array<double, 4>{1, 2, 3, 4}));
  EXPECT_TRUE(s.plant.perfect_state);
  EXPECT_EQ(s.plant.model, PlantModel::kDynamic);  // untouched keys stay
  EXPECT_EQ(load({"runtime.priorities.control=42"}).params.runtime.priorities[0], 42);
  // In order: the last of two wins.
  EXPECT_EQ(load({"controller.kx=5", "controller.kx=6"}).params.controller.kx, 6.0);

  auto error = [&](const std::string& set) { return ErrorOf([&] { load({set}); }); };
  EXPECT_EQ(error("controller.kx=-1"),
            "--set controller.kx=-1: controller.kx: out of range (got -1; allowed: 0 < kx <= 100 [1/s])");
  EXPECT_THAT(error("controller.kq=1"),
              AllOf(StartsWith("--set controller.kq=1: unknown key 'controller.kq'"),
                    HasSubstr("adaptive")));
  EXPECT_THAT(error("kx=1"), StartsWith("--set kx=1: expected SECTION.KEY=VALUE"));
  EXPECT_THAT(error("controller.kx"), StartsWith("--set controller.kx: expected SECTION.KEY=VALUE"));
  EXPECT_THAT(error("controller..kx=1"), StartsWith("--set controller..kx=1: expected"));
  EXPECT_THAT(error("nosuch.kx=1"),
              AllOf(StartsWith("--set nosuch.kx=1: unknown section 'nosuch'"), HasSubstr("plant")));
  EXPECT_THAT(error("plant.mass_scale=[1"),
              StartsWith("--set plant.mass_scale=[1: the value is not YAML"));
  EXPECT_THAT(error("controller.adaptive=maybe"),
              StartsWith("--set controller.adaptive=maybe: controller.adaptive: expected true or false"));
}

TEST(ScenarioLoader, RenamedKeysAreRefusedInOverridesAndSets) {
  // A scenario's override and a --set are read like the config: an old name
  // gives the new one.
  EXPECT_THAT(ScenarioErrorOf("runtime:\n  priorities: {command: 50}\n"),
              StartsWith("scenarios/x.yaml:2: runtime.priorities.command is now "
                         "runtime.priorities.script: rename the key"));
  auto error = [](const std::vector<std::string>& sets) {
    return ErrorOf([&] { LoadScenarioText("duration: 1\n", kName, "scenarios", sets); });
  };
  EXPECT_THAT(error({"runtime.priorities.telemetry=20"}),
              StartsWith("--set runtime.priorities.telemetry=20: runtime.priorities.telemetry is "
                         "now runtime.priorities.log: rename the key"));
  const std::vector<std::string> log = {"runtime.priorities.log=9"};
  EXPECT_EQ(LoadScenarioText("duration: 1\n", kName, "scenarios", log).params.runtime.priorities[4],
            9);
}

TEST(ScenarioLoader, HistoryRingBoundIsCheckedOnTheMergedValues) {
  // A short period from the file and a long history from the command line.
  const std::vector<std::string> history = {"ekf.history_s=5"};
  EXPECT_THAT(
      ErrorOf(
          [&] { LoadScenarioText("controller: {period: 0.001}\n", kName, "scenarios", history); }),
      AllOf(StartsWith("--set ekf.history_s=5"),
            HasSubstr("ekf.history_s: ekf.history_s / controller.period gives a history ring over "
                      "4096 entries (got ekf.history_s = 5, controller.period = 0.001, 5002 "
                      "entries;")));
}

TEST(ScenarioLoader, SetReplacesTopLevelKeys) {
  const std::string text =
      "duration: 10\nseed: 3\ncommands:\n  - {t: 0, cmd: halt}\n"
      "events:\n  - {t: 1, duration: 2, event: vision_blackout}\n";
  auto load = [&](std::vector<std::string> sets) {
    return LoadScenarioText(text, kName, "scenarios", sets);
  };
  ASSERT_EQ(load({}).events.size(), 1u);
  const Scenario s = load({"events=[]", "duration=2.5", "seed=9"});
  EXPECT_TRUE(s.events.empty());  // the scenario without its disturbances
  EXPECT_EQ(s.duration_s, 2.5);
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.commands.size(), 1u);  // untouched
  const Scenario c = load({"commands=[{t: 0, cmd: set_velocity, v: 0.1, angle: 0}]"});
  ASSERT_EQ(c.commands.size(), 1u);
  EXPECT_EQ(c.commands[0].t_s, 0.0);
  // A key the file lacks is added.
  const std::vector<std::string> add = {"events=[{t: 0.5, duration: 0.1, event: vision_blackout}]"};
  EXPECT_EQ(LoadScenarioText("duration: 1\n", kName, "scenarios", add).events.size(), 1u);
  // Checked like the file's own keys, and the errors name the --set.
  EXPECT_THAT(ErrorOf([&] { load({"duration=-1"}); }),
              StartsWith("--set duration=-1: duration: out of range"));
  EXPECT_THAT(ErrorOf([&] { load({"seed=x"}); }),
              StartsWith("--set seed=x: seed: expected a non-negative integer"));
  EXPECT_THAT(ErrorOf([&] { load({"events=[{t: 0, event: nosuch}]"}); }),
              AllOf(StartsWith("--set events=[{t: 0, event: nosuch}]: "), HasSubstr("nosuch")));
  EXPECT_THAT(ErrorOf([&] { load({"commands=5"}); }),
              StartsWith("--set commands=5: commands: expected a list of commands"));
  EXPECT_THAT(ErrorOf([&] { load({"events=[1"}); }),
              StartsWith("--set events=[1: the value is not YAML"));
}

TEST(ScenarioLoader, AllOrNothing) {
  Scenario s;
  s.duration_s = 3.0;
  EXPECT_THROW(s = Load("duration: 20\ncontroller: {kx: 2}\nplant: {initial_pose: [1, 2]}\n"),
               diffctl::ConfigError);
  EXPECT_EQ(s.duration_s, 3.0);
  EXPECT_EQ(s.params.controller.kx, Params{}.controller.kx);
}

TEST(ScenarioLoader, Plant) {
  const Scenario s = Load("plant:\n  model: kinematic\n  initial_pose: [1, -0.5, 0.25]\n");
  EXPECT_EQ(s.plant.initial_pose.x, 1.0);
  EXPECT_EQ(s.plant.initial_pose.y, -0.5);
  EXPECT_EQ(s.plant.initial_pose.h, 0.25);
  EXPECT_THAT(
      ScenarioErrorOf("plant:\n  initial_pose: [1, 2]\n"),
      StartsWith(
          "scenarios/x.yaml:2: plant.initial_pose: wrong list length, expected a list of 3 "
          "numbers (got [1, 2]; allowed: 3 numbers, each -10000 <= initial_pose <= 10000 [m, m, "
          "rad])"));
  EXPECT_THAT(ScenarioErrorOf("plant:\n  mass_scale: 0\n"),
              HasSubstr("plant.mass_scale: out of range (got 0; allowed: 0 < mass_scale <= 100)"));
  EXPECT_THAT(ScenarioErrorOf("plant:\n  wheel_slip_sigma: -0.1\n"),
              HasSubstr("plant.wheel_slip_sigma: out of range"));
  EXPECT_THAT(ScenarioErrorOf("plant:\n  model: ideal\n"),
              HasSubstr("plant.model: unknown choice (got ideal; allowed: kinematic, dynamic)"));
}

TEST(ScenarioLoader, Vision) {
  EXPECT_EQ(Load("vision:\n  rate_hz: 60\n").vision.rate_hz, 60.0);
  EXPECT_THAT(
      ScenarioErrorOf("vision:\n  rate_hz: 0\n"),
      HasSubstr("vision.rate_hz: out of range (got 0; allowed: 0 < rate_hz <= 10000 [Hz])"));
  EXPECT_THAT(ScenarioErrorOf("vision:\n  drop_probability: 1.5\n"),
              HasSubstr("vision.drop_probability: out of range"));
  EXPECT_THAT(ScenarioErrorOf("vision:\n  enabled: 1\n"),
              HasSubstr("vision.enabled: expected true or false (got 1;"));
}

TEST(ScenarioLoader, WhatThePlantsAndTheCameraAccept) {
  // Mass and inertia scales need the dynamic plant.
  EXPECT_NO_THROW(Load("duration: 5\nplant:\n  model: dynamic\n  mass_scale: 1.5\n"));
  EXPECT_EQ(
      ScenarioErrorOf("plant:\n  model: kinematic\n  mass_scale: 1.2\n"),
      "scenarios/x.yaml:3: plant.mass_scale: the kinematic plant has no mass; use plant.model: "
      "dynamic (got 1.2; allowed: 1 with plant.model: kinematic)");
  EXPECT_EQ(ScenarioErrorOf("plant:\n  model: kinematic\n  inertia_scale: 0.5\n"),
            "scenarios/x.yaml:3: plant.inertia_scale: the kinematic plant has no inertia; use "
            "plant.model: dynamic (got 0.5; allowed: 1 with plant.model: kinematic)");
  // Imperfect wheels, slip and the camera are simulated on either plant.
  EXPECT_NO_THROW(Load(
      "plant:\n  wheel_radius_scale: [1, 1.002]\n  track_width_scale: 1.01\n  wheel_slip_sigma: "
      "0.01\nvision:\n  rate_hz: 30\n  enabled: true\n"));
  EXPECT_EQ(Load("controller:\n  law: pure_pursuit\n").params.controller.law,
            TrackingLawForm::kPurePursuit);
}

TEST(ScenarioLoader, KeysThatTakeEffectDoNotWarn) {
  // plant.mass_scale = 1 restates the default: quiet (any other value is an error today).
  const Scenario s =
      Load("supervisor: {command_timeout: 2}\nplant: {mass_scale: 1}\nvision: {rate_hz: 60}\n");
  // vision.rate_hz and the command watchdog take effect: no warning.
  EXPECT_TRUE(s.warnings.empty());
}

TEST(ScenarioLoader, WarningsIncludeTheConfigFile) {
  // rac.yaml restates the defaults (quiet); the override of an inert key warns.
  const Scenario s =
      LoadScenarioText("config: profiles/rac.yaml\ncontroller: {ky: 90}\n", kName, ".");
  EXPECT_THAT(s.warnings, ElementsAre("controller.ky = 90 has no effect under controller.gains: "
                                      "bandwidth (set gains: manual to use it)"));
}

// ---- commands ----------------------------------------------------------------------

TEST(ScenarioCommands, EveryCommand) {
  const Scenario s = Load(R"(duration: 30
commands:
  - {t: 0, cmd: set_velocity, v: 0.3, angle: 0.5}
  - {t: 1, cmd: set_velocity, v: -0.2, angle: 0, w: 0.5, frame: robot}
  - {t: 2, cmd: set_angular_velocity, w: -1}
  - {t: 3, cmd: set_point, x: 1, y: -1}
  - {t: 4, cmd: set_point, x: 0.5, y: 0.25, h: 1.5, tolerance: 0.01}
  - {t: 5, cmd: set_trajectory, points: [[0, 0], [1, 0, 1.57], [1, 1]], tolerances: [0.02, 0.03, 0.04]}
  - {t: 6, cmd: follow_path, points: [[0, 0], [0.5, 0.1], [1, 0]], v: 0.25}
  - {t: 30, cmd: halt}
)");
  ASSERT_EQ(s.commands.size(), 8u);
  const Command& c0 = s.commands[0].command;
  EXPECT_EQ(c0.type, CommandType::kSetVelocity);
  EXPECT_EQ(c0.v_mps, 0.3);
  EXPECT_EQ(c0.angle_rad, 0.5);
  EXPECT_FALSE(c0.has_w);
  EXPECT_FALSE(c0.robot_frame);
  EXPECT_EQ(s.commands[0].line, 3);
  const Command& c1 = s.commands[1].command;
  EXPECT_TRUE(c1.has_w);
  EXPECT_EQ(c1.w_radps, 0.5);
  EXPECT_TRUE(c1.robot_frame);
  EXPECT_EQ(s.commands[2].command.type, CommandType::kSetAngularVelocity);
  EXPECT_EQ(s.commands[2].command.w_radps, -1.0);
  const Command& c3 = s.commands[3].command;
  EXPECT_EQ(c3.type, CommandType::kSetPoint);
  EXPECT_EQ(c3.target.x_m, 1.0);
  EXPECT_EQ(c3.target.y_m, -1.0);
  EXPECT_FALSE(c3.target.has_heading);
  EXPECT_EQ(c3.target.tolerance_m, 0.0);
  const Command& c4 = s.commands[4].command;
  EXPECT_TRUE(c4.target.has_heading);
  EXPECT_EQ(c4.target.h_rad, 1.5);
  EXPECT_EQ(c4.target.tolerance_m, 0.01);
  const Command& c5 = s.commands[5].command;
  EXPECT_EQ(c5.type, CommandType::kSetTrajectory);
  ASSERT_EQ(c5.points.size(), 3u);
  EXPECT_FALSE(c5.points[0].has_heading);
  EXPECT_TRUE(c5.points[1].has_heading);
  EXPECT_EQ(c5.points[1].h_rad, 1.57);
  EXPECT_EQ(c5.points[2].y_m, 1.0);
  EXPECT_EQ(c5.points[2].tolerance_m, 0.04);
  const Command& c6 = s.commands[6].command;
  EXPECT_EQ(c6.type, CommandType::kFollowPath);
  EXPECT_EQ(c6.v_mps, 0.25);
  ASSERT_EQ(c6.points.size(), 3u);
  EXPECT_EQ(c6.points[1].x_m, 0.5);
  EXPECT_EQ(s.commands[7].command.type, CommandType::kHalt);
  EXPECT_EQ(s.commands[7].t_s, 30.0);
  EXPECT_EQ(s.point_storage.size(), 2u);
}

TEST(ScenarioCommands, PointViewsSurviveCopies) {
  Scenario copy;
  {
    const Scenario s =
        Load("commands:\n  - {t: 0, cmd: follow_path, points: [[0, 0], [1, 0.5]], v: 0.2}\n");
    copy = s;
  }
  ASSERT_EQ(copy.commands.size(), 1u);
  ASSERT_EQ(copy.commands[0].command.points.size(), 2u);
  EXPECT_EQ(copy.commands[0].command.points[1].y_m, 0.5);
  EXPECT_EQ(copy.commands[0].command.points.data(), copy.point_storage[0]->data());
}

TEST(ScenarioCommands, SortedByTimeStably) {
  const Scenario s = Load(R"(duration: 10
commands:
  - {t: 5, cmd: set_angular_velocity, w: 1}
  - {t: 1, cmd: halt}
  - {t: 5, cmd: set_angular_velocity, w: 2}
  - {t: 0, cmd: set_angular_velocity, w: 3}
)");
  ASSERT_EQ(s.commands.size(), 4u);
  EXPECT_EQ(s.commands[0].line, 6);
  EXPECT_EQ(s.commands[1].line, 4);
  EXPECT_EQ(s.commands[2].command.w_radps, 1.0);  // same t: file order kept
  EXPECT_EQ(s.commands[3].command.w_radps, 2.0);
}

TEST(ScenarioCommands, TimeWithinTheDuration) {
  EXPECT_EQ(
      ScenarioErrorOf("duration: 10\ncommands:\n  - {t: 10.5, cmd: halt}\n"),
      "scenarios/x.yaml:3: commands[0].t: out of range (got 10.5; allowed: 0 <= t <= 10 [s])");
  EXPECT_THAT(
      ScenarioErrorOf("duration: 10\ncommands:\n  - {t: 0, cmd: halt}\n  - {t: -0.1, cmd: halt}\n"),
      StartsWith("scenarios/x.yaml:4: commands[1].t: out of range (got -0.1; allowed: 0 <= t <= "
                 "10 [s])"));
  // The duration applies wherever it is written.
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 20, cmd: halt}\nduration: 15\n"),
              HasSubstr("commands[0].t: out of range (got 20; allowed: 0 <= t <= 15 [s])"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: now, cmd: halt}\n"),
              HasSubstr("commands[0].t: expected a number (got now;"));
}

TEST(ScenarioCommands, UnknownCommand) {
  EXPECT_EQ(ScenarioErrorOf("commands:\n  - {t: 0, cmd: jump}\n"),
            "scenarios/x.yaml:2: commands[0].cmd: unknown cmd (got jump; allowed: set_velocity, "
            "set_angular_velocity, set_point, set_trajectory, follow_path, halt)");
}

TEST(ScenarioCommands, UnknownField) {
  EXPECT_EQ(
      ScenarioErrorOf("commands:\n  - t: 0\n    cmd: set_point\n    x: 1\n    y: 1\n    z: 2\n"),
      "scenarios/x.yaml:6: commands[0].z: unknown field of set_point (allowed: t, cmd, x, y, h, "
      "tolerance)");
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 0, cmd: halt, v: 1}\n"),
              HasSubstr("commands[0].v: unknown field of halt (allowed: t, cmd)"));
  EXPECT_THAT(
      ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_velocity, v: 1, angle: 0, id: 3}\n"),
      HasSubstr(
          "commands[0].id: unknown field of set_velocity (allowed: t, cmd, v, angle, w, frame, "
          "watchdog)"));
}

TEST(ScenarioCommands, MissingRequiredField) {
  EXPECT_EQ(
      ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_point, y: 1}\n"),
      "scenarios/x.yaml:2: commands[0].x: missing required field of set_point (required: t, cmd, "
      "x, y; optional: h, tolerance)");
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {cmd: halt}\n"),
              HasSubstr("commands[0].t: missing required field of halt (required: t, cmd)"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 0, v: 1}\n"),
              HasSubstr("commands[0].cmd: missing (allowed: set_velocity,"));
  EXPECT_THAT(
      ScenarioErrorOf("commands:\n  - {t: 0, cmd: follow_path, points: [[0, 0], [1, 0]]}\n"),
      HasSubstr("commands[0].v: missing required field of follow_path"));
}

TEST(ScenarioCommands, WrongFieldValues) {
  EXPECT_THAT(
      ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_velocity, v: fast, angle: 0}\n"),
      StartsWith("scenarios/x.yaml:2: commands[0].v: expected a number (got fast; allowed: any "
                 "finite v [m/s])"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_velocity, v: .nan, angle: 0}\n"),
              HasSubstr("commands[0].v: not a finite number"));
  EXPECT_THAT(
      ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_velocity, v: 0.1, angle: 0, frame: body}\n"),
      HasSubstr("commands[0].frame: unknown choice (got body; allowed: world, robot)"));
  // One rule for a tolerance, (0, 1] m, with the protocol's message: 0 and 2 alike.
  for (const char* bad : {"0", "2"}) {
    EXPECT_EQ(ScenarioErrorOf(std::string("commands:\n  - {t: 0, cmd: set_point, x: 0, y: 0, "
                                          "tolerance: ") +
                              bad + "}\n"),
              std::string("scenarios/x.yaml:2: commands[0] (set_point): tolerance = ") + bad +
                  " m is outside (0, 1] m (leave it out for supervisor.arrival_tolerance)");
  }
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_trajectory, points: [[0, 0], [1, 1]], "
                              "tolerances: [0.1, 0]}\n"),
              HasSubstr("commands[0] (set_trajectory): points[1].tolerance = 0 m is outside (0, 1] m"));
  EXPECT_THAT(
      ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_trajectory, points: [[0, 0], [1]]}\n"),
      HasSubstr("commands[0].points[1]: expected a point (got [1]; allowed: a list of points [x, "
                "y] or [x, y, h] [m, m, rad])"));
  EXPECT_THAT(
      ScenarioErrorOf(
          "commands:\n  - {t: 0, cmd: follow_path, points: [[0, 0], [1, 0, 0]], v: 0.1}\n"),
      HasSubstr("commands[0].points[1]: expected a point (got [1, 0, 0]; allowed: a list of points "
                "[x, y] [m])"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_trajectory, points: [[0, x]]}\n"),
              HasSubstr("commands[0].points[0][1]: expected a number (got x;"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_trajectory, points: 3}\n"),
              HasSubstr("commands[0].points: expected a list of points (got 3;"));
  EXPECT_THAT(
      ScenarioErrorOf("commands:\n  - {t: 0, cmd: set_trajectory, points: [[0, 0], [1, 1]], "
                      "tolerances: [0.1]}\n"),
      HasSubstr(
          "commands[0].tolerances: wrong list length, expected a list of 2 numbers (got [0.1];"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - halt\n"),
              HasSubstr("commands[0]: expected a map {t, cmd, ...} (got halt;"));
  EXPECT_THAT(ScenarioErrorOf("commands: {t: 0}\n"),
              HasSubstr("commands: expected a list of commands (got {t: 0};"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 0, cmd: halt, t: 1}\n"),
              HasSubstr("duplicate key 'commands[0].t'"));
}

TEST(ScenarioCommands, ValidationFailure) {
  // A command the protocol would refuse: |v| = 100 m/s above the default
  // limits.v_max = 0.5 m/s, so the message names the range [-0.5, 0.5].
  EXPECT_EQ(ScenarioErrorOf("duration: 5\ncommands:\n  - {t: 0, cmd: halt}\n"
                            "  - {t: 1, cmd: set_velocity, v: 100, angle: 0}\n"),
            "scenarios/x.yaml:4: commands[1] (set_velocity): v = 100 m/s is outside [-0.5, 0.5] "
            "m/s (limits.v_max)");
  // The overrides are in force when commands are checked.
  EXPECT_NO_THROW(
      Load("limits: {v_max: 2}\ncommands:\n  - {t: 1, cmd: set_velocity, v: 1.5, angle: 0}\n"));
  EXPECT_THAT(ScenarioErrorOf("commands:\n  - {t: 1, cmd: set_point, x: 10, y: 0}\n"),
              StartsWith("scenarios/x.yaml:2: commands[0] (set_point): "));
}

// ---- events ------------------------------------------------------------------------

TEST(ScenarioEvents, EventsOfTheDynamicPlantNeedIt) {
  const std::vector<std::string> items = {
      "{t: 6, duration: 1, event: block_wheel, wheel: left}",
      "{t: 10, duration: 2, event: push, force: [0, 0.2]}",
  };
  for (const std::string& item : items) {
    EXPECT_THAT(
        ScenarioErrorOf("duration: 30\nplant: {model: kinematic}\nevents:\n  - " + item + "\n"),
        HasSubstr("needs plant.model: dynamic"))
        << item;
    EXPECT_NO_THROW(Load("duration: 30\nplant: {model: dynamic}\nevents:\n  - " + item + "\n"))
        << item;
  }
}

TEST(ScenarioEvents, CameraEventsAreAccepted) {
  const Scenario s = Load(
      "duration: 30\nevents:\n  - {t: 8, event: kidnap, pose: [1, 0.5, 0]}\n"
      "  - {t: 4, duration: 2, event: vision_blackout}\n"
      "  - {t: 9, event: vision_outlier, offset: [0.5, 0, 0]}\n");
  ASSERT_EQ(s.events.size(), 3u);
  EXPECT_EQ(s.events[0].type, EventType::kVisionBlackout);  // sorted by t
  EXPECT_EQ(s.events[0].duration_s, 2.0);
  EXPECT_EQ(s.events[1].type, EventType::kKidnap);
  EXPECT_EQ(s.events[1].pose.x, 1.0);
  EXPECT_EQ(s.events[2].type, EventType::kVisionOutlier);
  EXPECT_EQ(s.events[2].offset[0], 0.5);
}

TEST(ScenarioEvents, FieldsAreValidatedFirst) {
  EXPECT_EQ(
      ScenarioErrorOf(
          "duration: 30\nevents:\n  - {t: 6, duration: 1, event: block_wheel, wheel: middle}\n"),
      "scenarios/x.yaml:3: events[0].wheel: unknown choice (got middle; allowed: left, right)");
  EXPECT_THAT(ScenarioErrorOf("duration: 30\nevents:\n  - {t: 8, event: kidnap, pose: [1, 0.5]}\n"),
              HasSubstr("events[0].pose: wrong list length, expected a list of 3 numbers"));
  EXPECT_THAT(
      ScenarioErrorOf("duration: 30\nevents:\n  - {t: 4, duration: 0, event: vision_blackout}\n"),
      HasSubstr("events[0].duration: out of range (got 0; allowed: 0 < duration <= 1e6 [s])"));
  EXPECT_THAT(
      ScenarioErrorOf("duration: 30\nevents:\n  - {t: 4, event: vision_blackout}\n"),
      HasSubstr("events[0].duration: missing required field of vision_blackout (required: t, "
                "event, duration)"));
  EXPECT_THAT(ScenarioErrorOf("duration: 30\nevents:\n  - {t: 4, event: earthquake}\n"),
              HasSubstr("events[0].event: unknown event (got earthquake; allowed: vision_blackout, "
                        "block_wheel, kidnap, vision_outlier, push)"));
  EXPECT_THAT(
      ScenarioErrorOf("duration: 30\nevents:\n  - {t: 40, event: kidnap, pose: [0, 0, 0]}\n"),
      HasSubstr("events[0].t: out of range (got 40; allowed: 0 <= t <= 30 [s])"));
  EXPECT_THAT(ScenarioErrorOf(
                  "duration: 30\nevents:\n  - {t: 10, duration: 2, event: push, force: [0, x]}\n"),
              HasSubstr("events[0].force[1]: expected a number (got x;"));
  EXPECT_THAT(ScenarioErrorOf("events:\n  - {t: 1, event: kidnap, pose: [0, 0, 0], wheel: left}\n"),
              HasSubstr("events[0].wheel: unknown field of kidnap (allowed: t, event, pose)"));
}

// ---- input size --------------------------------------------------------------------

// A scenario with one follow_path of `points` points, one short line each.
std::string PathScenario(int points, const std::string& head = "") {
  std::string text = head + "duration: 5\ncommands:\n  - t: 0\n    cmd: follow_path\n    v: 0.2\n"
                            "    points:\n";
  for (int i = 0; i < points; ++i) text += "      - [" + std::to_string(i % 2) + ", 0." + std::to_string(i % 7) + "]\n";
  return text;
}

TEST(ScenarioInputSize, PointCountIsCheckedBeforeThePointsAreRead) {
  // planner.max_path_points (a scenario may lower it): one over names the key and the limit.
  const std::string head = "planner: {max_path_points: 100}\n";
  EXPECT_NO_THROW(Load(PathScenario(100, head)));
  EXPECT_EQ(ScenarioErrorOf(PathScenario(101, head)),
            "scenarios/x.yaml:8: commands[0].points: 101 points exceed planner.max_path_points = "
            "100");
  EXPECT_THAT(ScenarioErrorOf("planner: {max_trajectory_points: 2}\ncommands:\n  - {t: 0, cmd: "
                              "set_trajectory, points: [[0, 0], [1, 0], [1, 1]]}\n"),
              HasSubstr("commands[0].points: 3 points exceed planner.max_trajectory_points = 2"));
  // A list far over the default (20000) stops at its count, whatever its points hold.
  std::string text = "commands:\n  - {t: 0, cmd: follow_path, v: 0.2, points: [";
  for (int i = 0; i < 30000; ++i) text += i == 0 ? "x" : ", x";
  text += "]}\n";
  EXPECT_THAT(ScenarioErrorOf(text),
              HasSubstr("commands[0].points: 30000 points exceed planner.max_path_points = 20000"));
}

// A list far longer than its planner key is refused before the YAML tree is
// built (config/prescan.cc), with the full load's message: it is reported
// even before an error earlier in the file, which only the tree would find.
TEST(ScenarioInputSize, AHugeListIsRefusedBeforeTheTreeIsBuilt) {
  const int n = 70000;  // over the pre-scan's threshold (65 536)
  EXPECT_EQ(ScenarioErrorOf(PathScenario(n)),
            "scenarios/x.yaml:7: commands[0].points: 70000 points exceed planner.max_path_points = "
            "20000");
  EXPECT_EQ(ScenarioErrorOf(PathScenario(n, "seed: abc\n")),
            "scenarios/x.yaml:8: commands[0].points: 70000 points exceed planner.max_path_points = "
            "20000");
  // Without the pre-scan's verdict the first error is the tree's.
  EXPECT_THAT(ScenarioErrorOf(PathScenario(100, "seed: abc\n")), HasSubstr("seed"));
  // `cmd` after `points`, a set_trajectory: its own key.
  std::string text = "commands:\n  - points:\n";
  for (int i = 0; i < n; ++i) text += "      - [0." + std::to_string(i % 9) + ", 0]\n";
  text += "    cmd: set_trajectory\n    t: 0\n";
  EXPECT_EQ(ScenarioErrorOf(text),
            "scenarios/x.yaml:3: commands[0].points: 70000 points exceed "
            "planner.max_trajectory_points = 1000");
}

// The pre-scan takes the limits the full load would: the scenario's
// `planner:` (wherever it is in the file) and `--set` raise them, and a
// `--set commands=` replaces the file's lists.
TEST(ScenarioInputSize, ThePreScanHonoursRaisedLimitsAndReplacedCommands) {
  const int n = 70000;
  const Scenario raised = Load(PathScenario(n) + "planner: {max_path_points: 80000}\n");
  ASSERT_EQ(raised.commands.size(), 1u);
  EXPECT_EQ(raised.commands[0].command.points.size(), static_cast<std::size_t>(n));
  const std::vector<std::string> set = {"planner.max_path_points=80000"};
  EXPECT_NO_THROW(LoadScenarioText(PathScenario(n), kName, "scenarios", set));
  const std::vector<std::string> lower = {"planner.max_path_points=60000"};
  EXPECT_THAT(ErrorOf([&] { LoadScenarioText(PathScenario(n), kName, "scenarios", lower); }),
              HasSubstr("70000 points exceed planner.max_path_points = 60000"));
  const std::vector<std::string> replaced = {"commands=[{t: 0, cmd: halt}]"};
  EXPECT_NO_THROW(LoadScenarioText(PathScenario(n), kName, "scenarios", replaced));
}

class ScenarioFileSize : public TempFiles {};

TEST_F(ScenarioFileSize, ThePreScanTakesTheConfigsLimits) {
  Write("low.yaml", "planner: {max_path_points: 100}\n");
  const std::string scenario = Write("s.yaml", PathScenario(70000, "config: low.yaml\n"));
  EXPECT_EQ(ErrorOf([&] { LoadScenarioFile(scenario); }),
            scenario + ":8: commands[0].points: 70000 points exceed planner.max_path_points = 100");
  // A config that cannot be read is the full load's to report.
  const std::string missing = Write("m.yaml", PathScenario(70000, "config: nowhere.yaml\n"));
  EXPECT_THAT(ErrorOf([&] { LoadScenarioFile(missing); }), HasSubstr("config: file not found"));
}

TEST_F(ScenarioFileSize, AFileOverTheLimitIsRefusedBeforeItIsRead) {
  // A 20 MiB file of valid YAML: refused by its size, with the file and the limit.
  const fs::path big = dir_ / "big.yaml";
  {
    std::ofstream out(big, std::ios::binary);
    const std::string line = "# " + std::string(1021, 'x') + "\n";  // 1 KiB
    for (int i = 0; i < 20 * 1024; ++i) out << line;
    out << "duration: 5\n";
  }
  ASSERT_GT(fs::file_size(big), kMaxInputFileBytes);
  EXPECT_EQ(ErrorOf([&] { LoadScenarioFile(big.string()); }),
            big.string() + ": the scenario file is 20.0 MiB; at most 16 MiB allowed");
  EXPECT_EQ(ErrorOf([&] { LoadConfigFile(big.string()); }),
            big.string() + ": the config file is 20.0 MiB; at most 16 MiB allowed");
  // A scenario naming it as its config: the config's size, named.
  const std::string scenario = Write("s.yaml", "config: big.yaml\n");
  EXPECT_EQ(ErrorOf([&] { LoadScenarioFile(scenario); }),
            (dir_ / "big.yaml").lexically_normal().string() +
                ": the config file is 20.0 MiB; at most 16 MiB allowed");
  // Just at the limit: read. It is a list, not a map, found at once: that error,
  // not the size's, says the file was read.
  fs::resize_file(big, 0);
  {
    std::ofstream out(big, std::ios::binary);
    out << "- a\nb: c\n";
  }
  fs::resize_file(big, kMaxInputFileBytes);  // the rest: NUL bytes, never reached
  ASSERT_EQ(fs::file_size(big), kMaxInputFileBytes);
  EXPECT_THAT(ErrorOf([&] { LoadScenarioFile(big.string()); }),
              StartsWith(big.string() + ":1: (top level): expected a map (got [a]"));
}

}  // namespace
}  // namespace diffctl
