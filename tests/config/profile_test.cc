// profiles/rac.yaml is the chapter's robot with docs/math.md's defaults: loading it
// gives exactly a default-constructed Params. RenderConfigYaml round-trips.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "config/reference.h"
#include "config/scenario.h"
#include "config/schema.h"

namespace diffctl {
namespace {

// Params has no operator==; compare every config key through the schema,
// which covers every field (schema_test checks that each key has its own).
void ExpectSameParams(const Params& actual, const Params& expected) {
  Scenario a;
  Scenario e;
  a.params = actual;
  e.params = expected;
  for (const KeySpec& key : Schema()) {
    if (key.scope != KeyScope::kConfig) continue;
    EXPECT_EQ(key.read(a), key.read(e)) << key.path << ": " << FormatValue(key.value, key.read(a))
                                        << " vs " << FormatValue(key.value, key.read(e));
  }
}

const std::string kRac = std::string(DIFFCTL_SOURCE_DIR) + "/profiles/rac.yaml";

TEST(Profile, RacEqualsTheDefaults) { ExpectSameParams(LoadConfigFile(kRac), Params{}); }

TEST(Profile, RacSetsEveryKeyExplicitly) {
  // The profile documents the robot: every config key appears in it.
  const YAML::Node root = YAML::LoadFile(kRac);
  for (const KeySpec& key : Schema()) {
    if (key.scope != KeyScope::kConfig) continue;
    YAML::Node node = YAML::Clone(root);
    std::string_view rest = key.path;
    bool found = true;
    while (found && !rest.empty()) {
      const std::size_t dot = rest.find('.');
      const std::string part(rest.substr(0, dot));
      rest = dot == std::string_view::npos ? std::string_view{} : rest.substr(dot + 1);
      found = node.IsMap() && node[part];
      if (found) node = node[part];
    }
    EXPECT_TRUE(found) << key.path << " is missing from profiles/rac.yaml";
  }
  // It restates the defaults, so loading it warns about nothing.
  std::vector<std::string> warnings;
  LoadConfigFile(kRac, &warnings);
  EXPECT_TRUE(warnings.empty());
}

TEST(Profile, RelativePathFromTheRepoRoot) {
  // Tests run from the repository root (tests/CMakeLists.txt).
  ExpectSameParams(LoadConfigFile("profiles/rac.yaml"), Params{});
}

TEST(Profile, RenderedYamlRoundTrips) {
  ExpectSameParams(LoadConfigText(RenderConfigYaml(Params{}), "rendered.yaml"), Params{});
  Params p;
  p.robot.mass_kg = 1.5;
  p.controller.law = TrackingLawForm::kKanayama;
  p.controller.theta_min = std::array<double, 4>{0.1, 0.0, 0.2, 0.0};
  p.planner.accel_mps2 = 0.2;
  p.runtime.priorities = {90, 80, 70, 60, 10};
  p.runtime.lock_memory = false;
  p.field.x_min_m = -1.0 / 3.0;  // needs all 17 digits to round-trip
  ExpectSameParams(LoadConfigText(RenderConfigYaml(p), "rendered.yaml"), p);
}

TEST(Profile, RenderedYamlHasUnitComments) {
  const std::string yaml = RenderConfigYaml(Params{});
  EXPECT_THAT(yaml, testing::HasSubstr("  mass: 0.6"));
  EXPECT_THAT(yaml, testing::HasSubstr("# [kg] mass m of the robot\n"));
  EXPECT_THAT(yaml, testing::HasSubstr("  priorities:\n    control: 80"));
}

}  // namespace
}  // namespace diffctl
