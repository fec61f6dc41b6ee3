// Tests of the schema table itself (config/schema.h): every key is wired to
// its own field, every default is valid, and the texts used in messages.
#include "config/schema.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "config/scenario.h"

namespace diffctl {
namespace {

using ::testing::HasSubstr;

// "runtime.priorities.control", "80" → "runtime: {priorities: {control: 80}}".
std::string YamlFor(std::string_view path, const std::string& value) {
  std::string out;
  std::string close;
  std::size_t start = 0;
  for (std::size_t dot = path.find('.'); dot != std::string_view::npos;
       dot = path.find('.', start)) {
    out += std::string(path.substr(start, dot - start)) + ": {";
    close += "}";
    start = dot + 1;
  }
  return out + std::string(path.substr(start)) + ": " + value + close + "\n";
}

TEST(Schema, YamlForBuildsNestedFlowMaps) {
  EXPECT_EQ(YamlFor("robot.mass", "1"), "robot: {mass: 1}\n");
  EXPECT_EQ(YamlFor("runtime.priorities.control", "80"), "runtime: {priorities: {control: 80}}\n");
}

TEST(Schema, PathsAreUniqueAndDocumented) {
  std::set<std::string_view> paths;
  std::set<std::string_view> fields;
  for (const KeySpec& key : Schema()) {
    EXPECT_TRUE(paths.insert(key.path).second) << key.path;
    EXPECT_TRUE(fields.insert(key.field).second) << key.field;
    EXPECT_FALSE(key.doc.empty()) << key.path;
    EXPECT_NE(key.read, nullptr);
    EXPECT_NE(key.write, nullptr);
    if (key.value.type == KeyType::kEnum) {
      EXPECT_GE(key.value.choices.size(), 2u) << key.path;
    }
    EXPECT_EQ(FindKey(key.path), &key);
  }
  EXPECT_EQ(FindKey("robot.mas"), nullptr);
}

TEST(Schema, SectionsAreInTheDocumentedOrder) {
  const std::vector<std::string_view> config = {"robot",      "motor",   "encoder",    "limits",
                                                "controller", "planner", "supervisor", "ekf",
                                                "runtime",    "server",  "field",
                                                "board", "pose_source"};
  EXPECT_EQ(SectionNames(KeyScope::kConfig), config);
  EXPECT_EQ(SectionNames(KeyScope::kScenario), (std::vector<std::string_view>{"plant", "vision"}));
}

// A value of the key's type, valid for its bounds and different from `now`.
ConfigValue OtherValue(const KeySpec& key, const ConfigValue& now) {
  const ValueSpec& v = key.value;
  ConfigValue other;
  switch (v.type) {
    case KeyType::kBool:
      other.numbers = {now.numbers[0] != 0.0 ? 0.0 : 1.0};
      return other;
    case KeyType::kString:
      other.text = now.text + "/dev/x";
      return other;
    case KeyType::kIntegerList:
      other.numbers = now.numbers;
      other.numbers.push_back(other.numbers.empty() ? 1.0 : 0.0);
      return other;
    case KeyType::kEnum:
      other.numbers = {std::fmod(now.numbers[0] + 1.0, static_cast<double>(v.choices.size()))};
      return other;
    case KeyType::kInteger:
      if (!v.allowed_integers.empty()) {
        other.numbers = {static_cast<double>(v.allowed_integers.front() == now.numbers[0]
                                                 ? v.allowed_integers.back()
                                                 : v.allowed_integers.front())};
      } else {
        other.numbers = {now.numbers[0] + 1.0 <= v.bounds.hi ? now.numbers[0] + 1.0
                                                             : now.numbers[0] - 1.0};
      }
      return other;
    default:
      break;
  }
  const double lo = std::isfinite(v.bounds.lo) ? v.bounds.lo : -1.0;
  const double hi = std::isfinite(v.bounds.hi) ? v.bounds.hi : 1.0;
  other.numbers.assign(static_cast<std::size_t>(v.length), lo + 0.37 * (hi - lo));
  if (other == now) other.numbers.assign(static_cast<std::size_t>(v.length), lo + 0.41 * (hi - lo));
  return other;
}

// Writing one key changes that key and no other: no two rows share a field.
TEST(Schema, EveryKeyHasItsOwnField) {
  const Scenario defaults;
  for (const KeySpec& key : Schema()) {
    Scenario s;
    const ConfigValue other = OtherValue(key, key.read(defaults));
    ASSERT_NE(other, key.read(defaults)) << key.path;
    key.write(&s, other);
    EXPECT_EQ(key.read(s), other) << key.path;
    for (const KeySpec& rest : Schema()) {
      if (&rest == &key) continue;
      EXPECT_EQ(rest.read(s), rest.read(defaults))
          << "writing " << key.path << " changed " << rest.path;
    }
  }
}

// Every default, written back as YAML, loads: the defaults are within range.
TEST(Schema, EveryDefaultLoads) {
  const Scenario defaults;
  for (const KeySpec& key : Schema()) {
    const std::string text = YamlFor(key.path, FormatValue(key.value, key.read(defaults)));
    if (key.scope == KeyScope::kConfig) {
      EXPECT_NO_THROW(LoadConfigText(text, "x.yaml")) << text;
    }
    EXPECT_NO_THROW(LoadScenarioText(text, "s.yaml", ".")) << text;
  }
}

TEST(Schema, DefaultsComeFromParams) {
  const Scenario defaults;
  EXPECT_EQ(FindKey("controller.ky")->read(defaults).numbers, std::vector<double>{36.0});
  EXPECT_TRUE(FindKey("planner.accel")->read(defaults).is_auto);
  EXPECT_EQ(FindKey("runtime.priorities.vision")->read(defaults).numbers,
            std::vector<double>{60.0});
}

TEST(Schema, FormatNumberIsShortestRoundTrip) {
  EXPECT_EQ(FormatNumber(0.052), "0.052");
  EXPECT_EQ(FormatNumber(1e-6), "1e-6");
  EXPECT_EQ(FormatNumber(1e9), "1e9");
  EXPECT_EQ(FormatNumber(-2.5), "-2.5");
  EXPECT_EQ(FormatNumber(1000), "1000");
  EXPECT_EQ(FormatNumber(std::nan("")), ".nan");
  EXPECT_EQ(std::stod(FormatNumber(2.0534e-3)), 2.0534e-3);
}

TEST(Schema, AllowedTexts) {
  EXPECT_EQ(AllowedText(FindKey("controller.kx")->value, true), "0 < kx <= 100 [1/s]");
  EXPECT_EQ(AllowedText(FindKey("controller.period")->value, true), "1e-4 <= period <= 1 [s]");
  EXPECT_EQ(AllowedText(FindKey("ekf.gate_probability")->value, true), "0 < gate_probability < 1");
  EXPECT_EQ(AllowedText(FindKey("controller.law")->value, true), "chapter, kanayama, pure_pursuit");
  EXPECT_EQ(AllowedText(FindKey("encoder.quadrature")->value, true), "1, 2, 4 [edges/pulse]");
  EXPECT_EQ(AllowedText(FindKey("runtime.lock_memory")->value, true), "true, false");
  EXPECT_EQ(AllowedText(FindKey("planner.accel")->value, true),
            "auto, or 0 < accel <= 1000 [m/s²]");
  EXPECT_THAT(AllowedText(FindKey("controller.epsilon")->value, true),
              HasSubstr("4 numbers, each 0 <= epsilon <= 1e9"));
  EXPECT_THAT(AllowedText(FindKey("runtime.priorities.control")->value, true),
              HasSubstr("an integer, 1 <= control <= 99"));
}

TEST(Schema, FormatValueAsYaml) {
  const Scenario defaults;
  auto show = [&](std::string_view path) {
    const KeySpec* key = FindKey(path);
    return FormatValue(key->value, key->read(defaults));
  };
  EXPECT_EQ(show("controller.law"), "chapter");
  EXPECT_EQ(show("controller.adaptive"), "true");
  EXPECT_EQ(show("controller.epsilon"), "[110, 6, 0.01, 0.0013]");
  EXPECT_EQ(show("controller.theta_max"), "auto");
  EXPECT_EQ(show("plant.initial_pose"), "[0, 0, 0]");
}

}  // namespace
}  // namespace diffctl
