// YAML loading of configs and scenarios (docs/config.md), driven by the
// schema (config/schema.h). Everything is built in a local LoadState and
// returned only when every check passed: loading is all-or-nothing.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/scenario.h"
#include "config/schema.h"
#include "core/commands.h"
#include "core/message.h"

#ifndef DIFFCTL_SOURCE_DIR
#define DIFFCTL_SOURCE_DIR "."
#endif

namespace diffctl {
namespace {

namespace fs = std::filesystem;

// Where an explicitly set key came from; `order` grows with every set, so the
// newest of two keys (a scenario override over its config) is known.
struct Origin {
  std::string file;
  int line = 0;
  long order = 0;
};

// Everything one load builds before it is committed.
struct LoadState {
  Scenario scenario;
  std::map<std::string, Origin, std::less<>> set_keys;
  long counter = 0;
  std::string file;  // the file being read (for checks with no better origin)
};

// ---- Messages ----------------------------------------------------------------

// The 1-based line of a node; `fallback` (the key's line) for an empty value,
// whose mark points past it.
int LineOf(const YAML::Node& node, int fallback = 1) {
  const YAML::Mark mark = node.Mark();
  return node.IsNull() || mark.line < 0 ? fallback : mark.line + 1;
}

// A deep copy of a node in flow style ("[1, 2]", "{a: 1}"), for one-line messages.
YAML::Node FlowCopy(const YAML::Node& node) {
  YAML::Node copy = YAML::Clone(node);
  std::vector<YAML::Node> todo = {copy};
  while (!todo.empty()) {
    YAML::Node n = todo.back();
    todo.pop_back();
    if (!n.IsSequence() && !n.IsMap()) continue;
    n.SetStyle(YAML::EmitterStyle::Flow);
    for (auto it = n.begin(); it != n.end(); ++it) {
      todo.push_back(n.IsMap() ? it->second : *it);
    }
  }
  return copy;
}

// The value as written, for "(got ...)".
std::string Got(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  std::string text;
  if (node.IsScalar()) {
    text = node.Scalar();
    if (text.empty()) return "''";
  } else {
    YAML::Emitter out;
    out << FlowCopy(node);
    text = out.c_str();
  }
  constexpr std::size_t kMax = 60;
  if (text.size() > kMax) text = text.substr(0, kMax) + "...";
  return text;
}

// "<file>:<line>: <text>"; line 0 (a command-line --set) gives "<file>: <text>".
[[noreturn]] void FailPlain(std::string_view file, int line, std::string_view text) {
  throw ConfigError(std::string(file) + (line > 0 ? ":" + std::to_string(line) : std::string()) +
                    ": " + std::string(text));
}

// "<file>:<line>: <key>: <what> (got <got>; allowed: <allowed>)"
[[noreturn]] void Fail(std::string_view file, int line, std::string_view key, std::string_view what,
                       std::string_view got, std::string_view allowed) {
  FailPlain(file, line,
            std::string(key) + ": " + std::string(what) + " (got " + std::string(got) +
                "; allowed: " + std::string(allowed) + ")");
}

std::string Join(const std::vector<std::string_view>& items) {
  std::string s;
  for (std::string_view item : items) {
    if (!s.empty()) s += ", ";
    s += item;
  }
  return s;
}

// ---- Scalars -------------------------------------------------------------------

bool IsPlainScalar(const YAML::Node& node) { return node.IsScalar() && node.Tag() != "!"; }

// A plain scalar read as a number (YAML 1.2 core schema: .nan, .inf too).
std::optional<double> ScalarNumber(const YAML::Node& node) {
  if (!IsPlainScalar(node)) return std::nullopt;
  std::string s = node.Scalar();
  static const std::set<std::string> kNan = {".nan", ".NaN", ".NAN"};
  static const std::set<std::string> kInf = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const std::set<std::string> kNegInf = {"-.inf", "-.Inf", "-.INF"};
  if (kNan.count(s)) return std::nan("");
  if (kInf.count(s)) return HUGE_VAL;
  if (kNegInf.count(s)) return -HUGE_VAL;
  if (!s.empty() && s[0] == '+') s.erase(0, 1);
  double x = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return x;
}

std::optional<bool> ScalarBool(const YAML::Node& node) {
  if (!IsPlainScalar(node)) return std::nullopt;
  const std::string& s = node.Scalar();
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  return std::nullopt;
}

bool IsAuto(const YAML::Node& node) { return node.IsScalar() && node.Scalar() == "auto"; }

// One number of a value: finite, integral when asked, within the bounds.
double ParseNumber(const YAML::Node& node, const ValueSpec& spec, bool integer,
                   std::string_view file, std::string_view key, std::string_view allowed,
                   int key_line) {
  const std::optional<double> x = ScalarNumber(node);
  const int line = LineOf(node, key_line);
  if (!x)
    Fail(file, line, key, integer ? "expected an integer" : "expected a number", Got(node),
         allowed);
  if (!std::isfinite(*x)) Fail(file, line, key, "not a finite number", Got(node), allowed);
  if (integer && *x != std::floor(*x))
    Fail(file, line, key, "expected an integer", Got(node), allowed);
  if (integer && !spec.allowed_integers.empty()) {
    const auto& ok = spec.allowed_integers;
    if (std::abs(*x) > 1e9 || std::find(ok.begin(), ok.end(), static_cast<int>(*x)) == ok.end()) {
      Fail(file, line, key, "not an allowed value", Got(node), allowed);
    }
  } else if (!spec.bounds.Contains(*x)) {
    Fail(file, line, key, "out of range", Got(node), allowed);
  }
  return *x;
}

// A YAML value checked against its spec. `key` names it in messages, which
// point at the value's line (`key_line` when the value is empty).
ConfigValue ParseValue(const YAML::Node& node, const ValueSpec& spec, std::string_view file,
                       std::string_view key, int key_line) {
  const std::string allowed = AllowedText(spec, /*with_unit=*/true);
  const int line = LineOf(node, key_line);
  ConfigValue value;
  switch (spec.type) {
    case KeyType::kNumberOrAuto:
      if (IsAuto(node)) {
        value.is_auto = true;
        return value;
      }
      if (!ScalarNumber(node))
        Fail(file, line, key, "expected a number or auto", Got(node), allowed);
      [[fallthrough]];
    case KeyType::kNumber:
      value.numbers = {ParseNumber(node, spec, false, file, key, allowed, line)};
      return value;
    case KeyType::kInteger:
      value.numbers = {ParseNumber(node, spec, true, file, key, allowed, line)};
      return value;
    case KeyType::kBool: {
      const std::optional<bool> b = ScalarBool(node);
      if (!b) Fail(file, line, key, "expected true or false", Got(node), allowed);
      value.numbers = {*b ? 1.0 : 0.0};
      return value;
    }
    case KeyType::kEnum: {
      if (!node.IsScalar())
        Fail(file, line, key, "expected one of the choices", Got(node), allowed);
      const auto it = std::find(spec.choices.begin(), spec.choices.end(), node.Scalar());
      if (it == spec.choices.end()) Fail(file, line, key, "unknown choice", Got(node), allowed);
      value.numbers = {static_cast<double>(it - spec.choices.begin())};
      return value;
    }
    case KeyType::kListOrAuto:
      if (IsAuto(node)) {
        value.is_auto = true;
        return value;
      }
      [[fallthrough]];
    case KeyType::kNumberList: {
      const std::string expected = "expected a list of " + std::to_string(spec.length) +
                                   " numbers" +
                                   (spec.type == KeyType::kListOrAuto ? " or auto" : "");
      if (!node.IsSequence()) Fail(file, line, key, expected, Got(node), allowed);
      if (static_cast<int>(node.size()) != spec.length) {
        Fail(file, line, key, "wrong list length, " + expected, Got(node), allowed);
      }
      for (std::size_t i = 0; i < node.size(); ++i) {
        const std::string element = std::string(key) + "[" + std::to_string(i) + "]";
        value.numbers.push_back(ParseNumber(node[i], spec, false, file, element, allowed, line));
      }
      return value;
    }
  }
  return value;
}

// The entries of a map in file order, with duplicate keys rejected.
std::vector<std::pair<YAML::Node, YAML::Node>> Entries(const YAML::Node& map, std::string_view file,
                                                       std::string_view where) {
  std::vector<std::pair<YAML::Node, YAML::Node>> entries;
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node key = it->first;
    const std::string prefix = where.empty() ? "" : std::string(where) + ".";
    if (!key.IsScalar())
      FailPlain(file, LineOf(key), "a key must be a plain name (got " + Got(key) + ")");
    if (!seen.insert(key.Scalar()).second) {
      FailPlain(file, LineOf(key), "duplicate key '" + prefix + key.Scalar() + "'");
    }
    entries.emplace_back(key, it->second);
  }
  return entries;
}

// ---- Config sections -------------------------------------------------------------

// The names directly below `prefix` ("robot" → mass, inertia, ...), in schema order.
std::vector<std::string_view> ChildNames(std::string_view prefix) {
  std::vector<std::string_view> names;
  const std::string head = std::string(prefix) + ".";
  for (const KeySpec& key : Schema()) {
    if (!key.path.starts_with(head)) continue;
    std::string_view rest = key.path.substr(head.size());
    rest = rest.substr(0, rest.find('.'));
    if (std::find(names.begin(), names.end(), rest) == names.end()) names.push_back(rest);
  }
  return names;
}

// Applies one map of keys (a section, or a group such as runtime.priorities)
// over the state, key by key.
void ApplyMap(LoadState* st, const YAML::Node& map, const std::string& prefix,
              std::string_view file, int line) {
  if (map.IsNull()) return;  // a section with every key commented out
  if (!map.IsMap()) {
    Fail(file, LineOf(map, line), prefix, "expected a map of keys", Got(map),
         "keys " + Join(ChildNames(prefix)));
  }
  for (const auto& [key_node, value_node] : Entries(map, file, prefix)) {
    const std::string path = prefix + "." + key_node.Scalar();
    const int key_line = LineOf(key_node);
    if (const KeySpec* key = FindKey(path)) {
      const ConfigValue value = ParseValue(value_node, key->value, file, path, key_line);
      key->write(&st->scenario, value);
      st->set_keys[path] = {std::string(file), LineOf(value_node, key_line), ++st->counter};
      continue;
    }
    if (!ChildNames(path).empty()) {
      ApplyMap(st, value_node, path, file, key_line);
      continue;
    }
    FailPlain(file, key_line,
              "unknown key '" + path + "' (known keys of " + prefix + ": " +
                  Join(ChildNames(prefix)) + ")");
  }
}

// A scenario or config file larger than kMaxInputFileBytes is refused before
// it is read: a YAML tree costs many times its text.
void CheckInputFileSize(const std::string& path, std::string_view what) {
  std::error_code ec;
  const std::uintmax_t bytes = fs::file_size(path, ec);
  if (ec || bytes <= kMaxInputFileBytes) return;  // unreadable: the read says so
  char size[32];
  std::snprintf(size, sizeof size, "%.1f MiB", static_cast<double>(bytes) / (1 << 20));
  throw ConfigError(path + ": the " + std::string(what) + " file is " + size + "; at most " +
                    std::to_string(kMaxInputFileBytes >> 20) + " MiB allowed");
}

std::optional<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return text.str();
}

YAML::Node ParseYaml(const std::string& text, std::string_view name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    FailPlain(name, e.mark.is_null() ? 1 : e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
}

// A config file's sections over the state.
void ApplyConfigText(LoadState* st, const std::string& text, std::string_view name) {
  const YAML::Node root = ParseYaml(text, name);
  if (root.IsNull()) return;  // an empty file: the defaults
  const std::vector<std::string_view> sections = SectionNames(KeyScope::kConfig);
  if (!root.IsMap()) {
    Fail(name, LineOf(root), "(top level)", "expected a map of sections", Got(root),
         Join(sections));
  }
  for (const auto& [key_node, value_node] : Entries(root, name, "")) {
    const std::string& section = key_node.Scalar();
    if (std::find(sections.begin(), sections.end(), section) == sections.end()) {
      FailPlain(
          name, LineOf(key_node),
          "unknown key '" + section + "' (known sections of a config: " + Join(sections) + ")");
    }
    ApplyMap(st, value_node, section, name, LineOf(key_node));
  }
}

// ---- Checks across keys ----------------------------------------------------------

double Number(const LoadState& st, std::string_view path) {
  return FindKey(path)->read(st.scenario).numbers.at(0);
}

// Fails at the newest origin of the keys (the one most likely just edited).
[[noreturn]] void FailCross(const LoadState& st, std::vector<std::string_view> keys,
                            std::string_view what, std::string_view got, std::string_view allowed) {
  const Origin* newest = nullptr;
  std::string_view blamed = keys.front();
  for (std::string_view key : keys) {
    const auto it = st.set_keys.find(key);
    if (it != st.set_keys.end() && (newest == nullptr || it->second.order > newest->order)) {
      newest = &it->second;
      blamed = key;
    }
  }
  Fail(newest ? std::string_view(newest->file) : std::string_view(st.file),
       newest ? newest->line : 1, blamed, what, got, allowed);
}

std::string Pair(const LoadState& st, std::string_view a, std::string_view b) {
  return std::string(a) + " = " + FormatNumber(Number(st, a)) + ", " + std::string(b) + " = " +
         FormatNumber(Number(st, b));
}

void CheckLess(const LoadState& st, std::string_view lo, std::string_view hi,
               std::string_view unit) {
  if (Number(st, lo) < Number(st, hi)) return;
  FailCross(st, {lo, hi}, std::string(lo) + " must be less than " + std::string(hi),
            Pair(st, lo, hi),
            std::string(lo) + " < " + std::string(hi) + " [" + std::string(unit) + "]");
}

// The lockstep runner steps physics on an integer grid: period × rate ∈ ℕ.
void CheckWholeSteps(const LoadState& st, std::string_view period) {
  constexpr std::string_view kRate = "runtime.physics_rate";
  const double steps = Number(st, period) * Number(st, kRate);
  const double rounded = std::round(steps);
  if (rounded >= 1.0 && std::abs(steps - rounded) <= 1e-6) return;
  FailCross(st, {period, kRate}, std::string(period) + " is not a whole number of physics steps",
            Pair(st, period, kRate) + ", " + FormatNumber(steps) + " steps",
            std::string(period) + " × " + std::string(kRate) + " an integer >= 1, within 1e-6");
}

// Checks that involve more than one key, on the merged values.
void CheckCrossKeys(const LoadState& st) {
  CheckLess(st, "field.x_min", "field.x_max", "m");
  CheckLess(st, "field.y_min", "field.y_max", "m");
  if (Number(st, "planner.speed") > Number(st, "limits.v_max")) {
    FailCross(st, {"planner.speed", "limits.v_max"}, "planner.speed exceeds limits.v_max",
              Pair(st, "planner.speed", "limits.v_max"), "planner.speed <= limits.v_max [m/s]");
  }
  CheckWholeSteps(st, "controller.period");
  CheckWholeSteps(st, "supervisor.period");
  if (Number(st, "supervisor.period") < Number(st, "controller.period")) {
    FailCross(st, {"supervisor.period", "controller.period"},
              "supervisor.period is shorter than controller.period",
              Pair(st, "supervisor.period", "controller.period"),
              "supervisor.period >= controller.period [s]");
  }
  const ControllerParams& c = st.scenario.params.controller;
  if (c.theta_min && c.theta_max) {
    for (int i = 0; i < 4; ++i) {
      if ((*c.theta_min)[i] < (*c.theta_max)[i]) continue;
      const ValueSpec& spec = FindKey("controller.theta_min")->value;
      FailCross(
          st, {"controller.theta_min", "controller.theta_max"},
          "theta_min[" + std::to_string(i) + "] is not below theta_max[" + std::to_string(i) + "]",
          "controller.theta_min = " +
              FormatValue(spec, FindKey("controller.theta_min")->read(st.scenario)) +
              ", controller.theta_max = " +
              FormatValue(spec, FindKey("controller.theta_max")->read(st.scenario)),
          "theta_min[i] < theta_max[i] for every i");
    }
  }
  // planner.max_path_points >= 2 is the lower bound of its range in the schema.
}

// ---- What this version cannot do yet -----------------------------------------------

// Every value that the schema accepts but this scenario cannot run (today:
// what needs the dynamic plant on the ideal unicycle).
void RejectNotAvailableYet(const LoadState& st) {
  const Scenario& s = st.scenario;
  // The ideal unicycle has no mass, motors or wheels to hold: what acts on
  // them needs the dynamic plant.
  auto refuse = [&](std::string_view key, std::string_view why, std::string_view allowed) {
    const auto it = st.set_keys.find(key);
    const KeySpec* spec = FindKey(key);
    FailPlain(
        it != st.set_keys.end() ? std::string_view(it->second.file) : std::string_view(st.file),
        it != st.set_keys.end() ? it->second.line : 1,
        std::string(key) + ": " + std::string(why) + " (got " +
            FormatValue(spec->value, spec->read(s)) + "; allowed: " + std::string(allowed) + ")");
  };
  if (s.plant.model == PlantModel::kKinematic) {
    if (s.plant.mass_scale != 1.0) {
      refuse("plant.mass_scale", "the kinematic plant has no mass; use plant.model: dynamic",
             "1 with plant.model: kinematic");
    }
    if (s.plant.inertia_scale != 1.0) {
      refuse("plant.inertia_scale", "the kinematic plant has no inertia; use plant.model: dynamic",
             "1 with plant.model: kinematic");
    }
    for (std::size_t i = 0; i < s.events.size(); ++i) {
      const EventSpec& e = s.events[i];
      if (e.type != EventType::kBlockWheel && e.type != EventType::kPush) continue;
      const std::string_view name = e.type == EventType::kBlockWheel ? "block_wheel" : "push";
      FailPlain(st.file, e.line,
                "events[" + std::to_string(i) + "].event: " + std::string(name) +
                    " needs plant.model: dynamic (got " + std::string(name) +
                    " on the kinematic plant; allowed there: vision_blackout, vision_outlier, "
                    "kidnap)");
    }
  }
}

// One line per explicitly set key that has no effect and differs from its
// default (a profile that restates the defaults, as rac.yaml does, is quiet),
// in schema order.
std::vector<std::string> InertKeyWarnings(const LoadState& st) {
  std::vector<std::string> warnings;
  static const Scenario defaults;
  // Keys of the other gain mode (controller.gains) set to something else
  // than their default: said once each, never silently ignored.
  const bool manual = st.scenario.params.controller.gains == GainMode::kManual;
  const std::string_view other[] = {"controller.kx", "controller.ky", "controller.kh",
                                    "controller.bandwidth", "controller.damping",
                                    "controller.longitudinal_bandwidth",
                                    "controller.schedule_speed_min"};
  for (const KeySpec& key : Schema()) {
    if (std::find(std::begin(other), std::end(other), key.path) == std::end(other)) continue;
    const bool is_manual_key = key.path == "controller.kx" || key.path == "controller.ky" ||
                               key.path == "controller.kh";
    if (is_manual_key == manual || !st.set_keys.count(key.path)) continue;
    if (FormatValue(key.value, key.read(st.scenario)) ==
        FormatValue(key.value, key.read(defaults))) {
      continue;
    }
    warnings.push_back(std::string(key.path) + " = " +
                       FormatValue(key.value, key.read(st.scenario)) + " has no effect under " +
                       "controller.gains: " + (manual ? "manual" : "bandwidth") +
                       (manual ? " (it is a bandwidth-gains key)" : " (set gains: manual to use it)"));
  }
  return warnings;
}

// ---- Scenario: commands and events --------------------------------------------------

struct FieldDef {
  std::string_view name;
  bool required;
};

struct KindDef {
  std::string_view name;
  int type;  // CommandType or EventType
  std::vector<FieldDef> fields;
};

// The commands' fields are the one table of core/commands.h, shared with the
// protocol codec; a file may also set the scenario-only ones (watchdog).
const std::vector<KindDef>& CommandDefs() {
  static const std::vector<KindDef> defs = [] {
    std::vector<KindDef> out;
    for (const CommandFields& command : kCommandFields) {
      KindDef def{command.name, static_cast<int>(command.type), {}};
      for (const CommandField& f : command.fields()) def.fields.push_back({f.name, f.required});
      out.push_back(std::move(def));
    }
    return out;
  }();
  return defs;
}

const std::vector<KindDef>& EventDefs() {
  static const std::vector<KindDef> defs = {
      {"vision_blackout", static_cast<int>(EventType::kVisionBlackout), {{"duration", true}}},
      {"block_wheel",
       static_cast<int>(EventType::kBlockWheel),
       {{"duration", true}, {"wheel", true}}},
      {"kidnap", static_cast<int>(EventType::kKidnap), {{"pose", true}}},
      {"vision_outlier", static_cast<int>(EventType::kVisionOutlier), {{"offset", true}}},
      {"push", static_cast<int>(EventType::kPush), {{"duration", true}, {"force", true}}},
  };
  return defs;
}

ValueSpec NumberSpec(std::string_view name, std::string_view unit, Bounds bounds = AnyFinite()) {
  ValueSpec spec;
  spec.type = KeyType::kNumber;
  spec.name = name;
  spec.unit = unit;
  spec.bounds = bounds;
  return spec;
}

ValueSpec ListSpec(std::string_view name, std::string_view unit, int length) {
  ValueSpec spec = NumberSpec(name, unit);
  spec.type = KeyType::kNumberList;
  spec.length = length;
  return spec;
}

ValueSpec EnumSpec(std::string_view name, std::vector<std::string_view> choices) {
  ValueSpec spec;
  spec.type = KeyType::kEnum;
  spec.name = name;
  spec.choices = std::move(choices);
  return spec;
}

// How many points a command may have, and the key that says so.
struct PointLimit {
  int count = 0;
  std::string_view key;
};

PointLimit MaxPoints(const Params& params, CommandType type) {
  if (type == CommandType::kSetTrajectory) {
    return {params.planner.max_trajectory_points, "planner.max_trajectory_points"};
  }
  return {params.planner.max_path_points, "planner.max_path_points"};
}

// One item of `commands:` or `events:`, split into its fields after the
// common checks (a map, known kind, known fields, required fields present).
class Item {
 public:
  Item(const YAML::Node& node, std::string label, std::string_view kind_key,
       const std::vector<KindDef>& defs, std::string_view file)
      : label_(std::move(label)), file_(file), line_(LineOf(node)) {
    std::vector<std::string_view> kinds;
    for (const KindDef& def : defs) kinds.push_back(def.name);
    if (!node.IsMap()) {
      Fail(file_, line_, label_, "expected a map {t, " + std::string(kind_key) + ", ...}",
           Got(node), Join(kinds));
    }
    for (const auto& [key, value] : Entries(node, file_, label_))
      fields_[key.Scalar()] = {key, value};
    const auto kind = fields_.find(std::string(kind_key));
    if (kind == fields_.end()) {
      FailPlain(file_, line_,
                label_ + "." + std::string(kind_key) + ": missing (allowed: " + Join(kinds) + ")");
    }
    const YAML::Node& kind_node = kind->second.second;
    for (const KindDef& def : defs) {
      if (kind_node.IsScalar() && kind_node.Scalar() == def.name) def_ = &def;
    }
    if (def_ == nullptr) {
      Fail(file_, LineOf(kind_node, line_), label_ + "." + std::string(kind_key),
           "unknown " + std::string(kind_key), Got(kind_node), Join(kinds));
    }
    std::vector<std::string_view> allowed = {"t", kind_key};
    std::vector<std::string_view> required = {"t", kind_key};
    std::vector<std::string_view> optional;
    for (const FieldDef& f : def_->fields) {
      allowed.push_back(f.name);
      (f.required ? required : optional).push_back(f.name);
    }
    for (const auto& [name, entry] : fields_) {
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        FailPlain(file_, LineOf(entry.first, line_),
                  label_ + "." + name + ": unknown field of " + std::string(def_->name) +
                      " (allowed: " + Join(allowed) + ")");
      }
    }
    for (std::string_view name : required) {
      if (!fields_.count(std::string(name))) {
        FailPlain(file_, line_,
                  label_ + "." + std::string(name) + ": missing required field of " +
                      std::string(def_->name) + " (required: " + Join(required) +
                      (optional.empty() ? "" : "; optional: " + Join(optional)) + ")");
      }
    }
  }

  const KindDef& def() const { return *def_; }
  int line() const { return line_; }
  bool Has(std::string_view name) const { return fields_.count(std::string(name)) > 0; }
  const YAML::Node& Node(std::string_view name) const {
    return fields_.at(std::string(name)).second;
  }
  std::string Key(std::string_view name) const { return label_ + "." + std::string(name); }

  // A field checked against its spec.
  ConfigValue Value(std::string_view name, const ValueSpec& spec) const {
    const auto& [key, value] = fields_.at(std::string(name));
    return ParseValue(value, spec, file_, Key(name), LineOf(key, line_));
  }
  double Number(std::string_view name, std::string_view unit, Bounds bounds = AnyFinite()) const {
    return Value(name, NumberSpec(name, unit, bounds)).numbers[0];
  }
  std::string_view Choice(std::string_view name, std::vector<std::string_view> choices) const {
    const ValueSpec spec = EnumSpec(name, std::move(choices));
    return spec.choices[static_cast<std::size_t>(Value(name, spec).numbers[0])];
  }

  // A list of points, each [x, y] or (when `heading_allowed`) [x, y, h].
  // At most `max` of them, counted before any is read (a huge list stops at
  // once); the lower bound is ValidateCommand's to check.
  std::vector<Waypoint> Points(std::string_view name, bool heading_allowed,
                               const PointLimit& max) const {
    const YAML::Node& node = Node(name);
    const std::string key = Key(name);
    const std::string allowed = heading_allowed ? "a list of points [x, y] or [x, y, h] [m, m, rad]"
                                                : "a list of points [x, y] [m]";
    if (!node.IsSequence()) {
      Fail(file_, LineOf(node, line_), key, "expected a list of points", Got(node), allowed);
    }
    if (node.size() > static_cast<std::size_t>(max.count)) {
      FailPlain(file_, LineOf(node, line_),
                key + ": " + std::to_string(node.size()) + " points exceed " +
                    std::string(max.key) + " = " + std::to_string(max.count));
    }
    std::vector<Waypoint> points;
    points.reserve(node.size());
    for (std::size_t i = 0; i < node.size(); ++i) {
      const YAML::Node p = node[i];
      const std::string pkey = key + "[" + std::to_string(i) + "]";
      const bool ok_length =
          p.IsSequence() && (p.size() == 2 || (heading_allowed && p.size() == 3));
      if (!ok_length) Fail(file_, LineOf(p, line_), pkey, "expected a point", Got(p), allowed);
      ValueSpec spec =
          ListSpec("coordinate", heading_allowed ? "m, m, rad" : "m", static_cast<int>(p.size()));
      const ConfigValue v = ParseValue(p, spec, file_, pkey, LineOf(p, line_));
      Waypoint w;
      w.x_m = v.numbers[0];
      w.y_m = v.numbers[1];
      if (v.numbers.size() == 3) {
        w.h_rad = v.numbers[2];
        w.has_heading = true;
      }
      points.push_back(w);
    }
    return points;
  }

 private:
  std::string label_;
  std::string_view file_;
  int line_;
  const KindDef* def_ = nullptr;
  std::map<std::string, std::pair<YAML::Node, YAML::Node>> fields_;
};

void ParseCommands(LoadState* st, const YAML::Node& list, int line) {
  Scenario& s = st->scenario;
  if (list.IsNull()) return;
  if (!list.IsSequence()) {
    Fail(st->file, LineOf(list, line), "commands", "expected a list of commands", Got(list),
         "a list of {t, cmd, ...}");
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Item item(list[i], "commands[" + std::to_string(i) + "]", "cmd", CommandDefs(), st->file);
    TimedCommand timed;
    timed.line = item.line();
    timed.t_s = item.Number("t", "s", Closed(0.0, s.duration_s));
    Command& c = timed.command;
    c.type = static_cast<CommandType>(item.def().type);
    const CommandFields& fields = FieldsOf(c.type);
    // A number field in the table's unit; its range is ValidateCommand's.
    const auto number = [&](std::string_view name) {
      return item.Number(name, FindField(fields, name)->unit);
    };
    switch (c.type) {
      case CommandType::kSetVelocity:
        c.v_mps = number("v");
        c.angle_rad = number("angle");
        if (item.Has("w")) {
          c.w_radps = number("w");
          c.has_w = true;
        }
        if (item.Has("frame")) c.robot_frame = item.Choice("frame", {"world", "robot"}) == "robot";
        if (item.Has("watchdog")) c.watchdog = item.Choice("watchdog", {"true", "false"}) == "true";
        break;
      case CommandType::kSetAngularVelocity:
        c.w_radps = number("w");
        if (item.Has("watchdog")) c.watchdog = item.Choice("watchdog", {"true", "false"}) == "true";
        break;
      case CommandType::kSetPoint:
        c.target.x_m = number("x");
        c.target.y_m = number("y");
        if (item.Has("h")) {
          c.target.h_rad = number("h");
          c.target.has_heading = true;
        }
        if (item.Has("tolerance")) {
          c.target.tolerance_m = number("tolerance");
          c.target.has_tolerance = true;
        }
        break;
      case CommandType::kSetTrajectory:
      case CommandType::kFollowPath: {
        const bool trajectory = c.type == CommandType::kSetTrajectory;
        auto points = std::make_shared<std::vector<Waypoint>>(
            item.Points("points", trajectory, MaxPoints(s.params, c.type)));
        if (!trajectory) c.v_mps = number("v");
        if (item.Has("tolerances")) {
          const ValueSpec spec = ListSpec("tolerance", "m", static_cast<int>(points->size()));
          const ConfigValue tolerances = item.Value("tolerances", spec);
          for (std::size_t k = 0; k < points->size(); ++k) {
            (*points)[k].tolerance_m = tolerances.numbers[k];
            (*points)[k].has_tolerance = true;
          }
        }
        c.points = std::span<const Waypoint>(*points);
        s.point_storage.push_back(std::move(points));
        break;
      }
      case CommandType::kHalt:
        break;
    }
    Message why;
    if (!ValidateCommand(c, s.params, &why)) {
      // The validator's message may start with the command's name; say it once.
      std::string_view text = why.view();
      const std::string named = std::string(item.def().name) + ": ";
      if (text.starts_with(named)) text.remove_prefix(named.size());
      FailPlain(st->file, item.line(),
                "commands[" + std::to_string(i) + "] (" + std::string(item.def().name) +
                    "): " + std::string(text));
    }
    s.commands.push_back(timed);
  }
}

void ParseEvents(LoadState* st, const YAML::Node& list, int line) {
  Scenario& s = st->scenario;
  if (list.IsNull()) return;
  if (!list.IsSequence()) {
    Fail(st->file, LineOf(list, line), "events", "expected a list of events", Got(list),
         "a list of {t, event, ...}");
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Item item(list[i], "events[" + std::to_string(i) + "]", "event", EventDefs(), st->file);
    EventSpec e;
    e.line = item.line();
    e.t_s = item.Number("t", "s", Closed(0.0, s.duration_s));
    e.type = static_cast<EventType>(item.def().type);
    if (item.Has("duration")) e.duration_s = item.Number("duration", "s", OpenClosed(0.0, 1e6));
    if (item.Has("wheel")) e.wheel = item.Choice("wheel", {"left", "right"}) == "right" ? 1 : 0;
    if (item.Has("pose")) {
      const ConfigValue v = item.Value("pose", ListSpec("pose", "m, m, rad", 3));
      e.pose = {v.numbers[0], v.numbers[1], v.numbers[2]};
    }
    if (item.Has("offset")) {
      const ConfigValue v = item.Value("offset", ListSpec("offset", "m, m, rad", 3));
      std::copy(v.numbers.begin(), v.numbers.end(), e.offset.begin());
    }
    if (item.Has("force")) {
      const ConfigValue v = item.Value("force", ListSpec("force", "N", 2));
      std::copy(v.numbers.begin(), v.numbers.end(), e.force_N.begin());
    }
    s.events.push_back(e);
  }
}

// ---- Scenario: the file -------------------------------------------------------------

std::string ResolveConfigPath(const std::string& config, const std::string& base_dir,
                              std::string_view file, int line) {
  const fs::path p(config);
  std::vector<fs::path> candidates;
  if (p.is_absolute()) {
    candidates.push_back(p);
  } else {
    candidates.push_back(fs::path(base_dir.empty() ? "." : base_dir) / p);
    candidates.push_back(p);
    candidates.push_back(fs::path(DIFFCTL_SOURCE_DIR) / p);
  }
  std::vector<std::string> tried;
  for (const fs::path& candidate : candidates) {
    const std::string normal = candidate.lexically_normal().string();
    if (std::find(tried.begin(), tried.end(), normal) != tried.end()) continue;
    tried.push_back(normal);
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return normal;
  }
  std::string list;
  for (const std::string& t : tried) list += (list.empty() ? "" : ", ") + t;
  FailPlain(file, line, "config: file not found (got " + config + "; tried: " + list + ")");
}

// The VALUE of `--set KEY=VALUE` as YAML; `origin` names the assignment.
YAML::Node OverrideValue(const std::string& origin, const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    FailPlain(origin, 0, "the value is not YAML: " + std::string(e.msg));
  }
}

// Runs `check` with errors attributed to `origin` (a `--set`) instead of the
// file; the value's own YAML marks say line 1 of the one-line text: dropped.
template <class F>
void CheckAs(LoadState* st, const std::string& origin, F&& check) {
  const std::string file = st->file;
  st->file = origin;
  try {
    check();
  } catch (const ConfigError& e) {
    std::string what = e.what();
    const std::string with_line = origin + ":1: ";
    if (what.starts_with(with_line)) what = origin + ": " + what.substr(with_line.size());
    throw ConfigError(what);
  }
  st->file = file;
}

// One `--set KEY=VALUE`: KEY a dotted config or scenario key
// (controller.adaptive, plant.mass_scale, runtime.priorities.control), VALUE
// YAML (false, 1.5, [0.1, 0.2]); checked like the same key in a file.
void ApplyOverride(LoadState* st, const std::string& assignment) {
  const std::string origin = "--set " + assignment;
  const std::size_t eq = assignment.find('=');
  const std::string key = assignment.substr(0, eq);
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const std::size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  const bool well_formed = eq != std::string::npos && parts.size() >= 2 &&
                           std::none_of(parts.begin(), parts.end(),
                                        [](const std::string& p) { return p.empty(); });
  if (!well_formed) {
    FailPlain(origin, 0,
              "expected SECTION.KEY=VALUE, e.g. controller.adaptive=false or plant.mass_scale=1.5 "
              "(in a scenario also duration, seed, commands or events=VALUE)");
  }
  const YAML::Node value = OverrideValue(origin, assignment.substr(eq + 1));
  std::vector<std::string_view> sections = SectionNames(KeyScope::kConfig);
  for (std::string_view section : SectionNames(KeyScope::kScenario)) sections.push_back(section);
  if (std::find(sections.begin(), sections.end(), parts[0]) == sections.end()) {
    FailPlain(origin, 0, "unknown section '" + parts[0] + "' (known: " + Join(sections) + ")");
  }
  YAML::Node node = value;
  for (std::size_t i = parts.size() - 1; i >= 1; --i) {
    YAML::Node map(YAML::NodeType::Map);
    map[parts[i]] = node;
    node = map;
  }
  CheckAs(st, origin, [&] { ApplyMap(st, node, parts[0], origin, 0); });
}

Scenario LoadScenario(const std::string& text, const std::string& name,
                      const std::string& base_dir, std::span<const std::string> overrides) {
  LoadState st;
  st.file = name;
  st.scenario.path = name;
  const YAML::Node root = ParseYaml(text, name);
  std::vector<std::pair<YAML::Node, YAML::Node>> entries;
  if (!root.IsNull()) {
    if (!root.IsMap()) {
      Fail(name, LineOf(root), "(top level)", "expected a map", Got(root),
           "duration, seed, config, sections, plant, vision, commands, events");
    }
    entries = Entries(root, name, "");
  }

  // The config first, whatever its place in the file: the overrides go over it.
  for (const auto& [key, value] : entries) {
    if (key.Scalar() != "config") continue;
    if (!value.IsScalar() || value.Scalar().empty()) {
      Fail(name, LineOf(value, LineOf(key)), "config", "expected a file path", Got(value),
           "a path relative to the scenario, the current directory or the repo root");
    }
    const std::string path =
        ResolveConfigPath(value.Scalar(), base_dir, name, LineOf(value, LineOf(key)));
    CheckInputFileSize(path, "config");
    const std::optional<std::string> config_text = ReadFile(path);
    if (!config_text) FailPlain(name, LineOf(value), "config: cannot read " + path);
    ApplyConfigText(&st, *config_text, path);
    st.scenario.config_path = path;
  }

  // `--set duration=S`, `seed=N`, `commands=[...]`, `events=[...]` replace the
  // file's top-level key (e.g. `--set 'events=[]'` runs a scenario without
  // its disturbances), checked like it with errors naming the `--set`; the
  // rest are section keys, applied after the file.
  std::vector<std::string> section_overrides;
  std::map<std::string, std::string> top_origin;  // top-level key -> the `--set` that replaced it
  for (const std::string& assignment : overrides) {
    const std::size_t eq = assignment.find('=');
    const std::string key = assignment.substr(0, eq);
    if (eq == std::string::npos ||
        (key != "duration" && key != "seed" && key != "commands" && key != "events")) {
      section_overrides.push_back(assignment);
      continue;
    }
    const std::string origin = "--set " + assignment;
    const YAML::Node value = OverrideValue(origin, assignment.substr(eq + 1));
    auto it = std::find_if(entries.begin(), entries.end(),
                           [&](const auto& e) { return e.first.Scalar() == key; });
    if (it != entries.end()) {
      it->second = value;
    } else {
      entries.emplace_back(YAML::Node(key), value);
    }
    top_origin[key] = origin;
  }
  // Where a top-level key's errors point: the file and its line, or the `--set`.
  auto check_top = [&](const std::string& key, auto&& check) {
    const auto it = top_origin.find(key);
    if (it == top_origin.end()) {
      check(name);
    } else {
      CheckAs(&st, it->second, [&] { check(it->second); });
    }
  };

  std::vector<std::string_view> top = {"duration", "seed", "config"};
  for (std::string_view section : SectionNames(KeyScope::kConfig)) top.push_back(section);
  for (std::string_view section : SectionNames(KeyScope::kScenario)) top.push_back(section);
  top.push_back("commands");
  top.push_back("events");

  YAML::Node commands, events;
  int commands_line = 1, events_line = 1;
  for (const auto& entry : entries) {
    // Named, not structured bindings: the lambdas below capture them (clang 14).
    const YAML::Node& key = entry.first;
    const YAML::Node& value = entry.second;
    const std::string& k = key.Scalar();
    // A replaced key's value is one line of `--set` text: line 1 (CheckAs drops it).
    const int line = top_origin.contains(k) ? 1 : LineOf(key);
    if (k == "config") continue;
    if (k == "duration") {
      check_top(k, [&](const std::string& file) {
        st.scenario.duration_s =
            ParseValue(value, NumberSpec("duration", "s", OpenClosed(0.0, 1e6)), file, "duration",
                       line)
                .numbers[0];
      });
    } else if (k == "seed") {
      check_top(k, [&](const std::string& file) {
        const std::string allowed = "an integer, 0 <= seed <= 18446744073709551615";
        std::uint64_t seed = 0;
        bool parsed = false;
        if (IsPlainScalar(value) && !value.Scalar().empty()) {
          const std::string& s = value.Scalar();
          const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), seed);
          parsed = ec == std::errc() && end == s.data() + s.size();
        }
        if (!parsed)
          Fail(file, LineOf(value, line), "seed", "expected a non-negative integer", Got(value),
               allowed);
        st.scenario.seed = seed;
      });
    } else if (k == "commands") {
      commands = value;
      commands_line = line;
    } else if (k == "events") {
      events = value;
      events_line = line;
    } else if (std::find(top.begin(), top.end(), k) != top.end()) {
      ApplyMap(&st, value, k, name, line);
    } else {
      FailPlain(name, line, "unknown key '" + k + "' (known top-level keys: " + Join(top) + ")");
    }
  }
  for (const std::string& assignment : section_overrides) ApplyOverride(&st, assignment);

  CheckCrossKeys(st);
  if (commands.IsDefined()) {
    check_top("commands", [&](const std::string&) { ParseCommands(&st, commands, commands_line); });
  }
  if (events.IsDefined()) {
    check_top("events", [&](const std::string&) { ParseEvents(&st, events, events_line); });
  }
  RejectNotAvailableYet(st);
  st.scenario.warnings = InertKeyWarnings(st);

  Scenario& s = st.scenario;
  std::stable_sort(s.commands.begin(), s.commands.end(),
                   [](const TimedCommand& a, const TimedCommand& b) { return a.t_s < b.t_s; });
  std::stable_sort(s.events.begin(), s.events.end(),
                   [](const EventSpec& a, const EventSpec& b) { return a.t_s < b.t_s; });
  return std::move(st.scenario);
}

Params LoadConfig(const std::string& text, const std::string& name,
                  std::vector<std::string>* warnings) {
  LoadState st;
  st.file = name;
  ApplyConfigText(&st, text, name);
  CheckCrossKeys(st);
  RejectNotAvailableYet(st);
  if (warnings != nullptr) {
    const std::vector<std::string> w = InertKeyWarnings(st);
    warnings->insert(warnings->end(), w.begin(), w.end());
  }
  return st.scenario.params;
}

std::string ReadOrThrow(const std::string& path, std::string_view what) {
  CheckInputFileSize(path, what);
  const std::optional<std::string> text = ReadFile(path);
  if (!text) throw ConfigError(path + ": cannot read the " + std::string(what) + " file");
  return *text;
}

}  // namespace

Params LoadConfigText(const std::string& text, const std::string& name) {
  return LoadConfig(text, name, nullptr);
}

Params LoadConfigText(const std::string& text, const std::string& name,
                      std::vector<std::string>* warnings) {
  return LoadConfig(text, name, warnings);
}

Params LoadConfigFile(const std::string& path) { return LoadConfigFile(path, nullptr); }

Params LoadConfigFile(const std::string& path, std::vector<std::string>* warnings) {
  return LoadConfig(ReadOrThrow(path, "config"), path, warnings);
}

Scenario LoadScenarioText(const std::string& text, const std::string& name,
                          const std::string& base_dir, std::span<const std::string> overrides) {
  return LoadScenario(text, name, base_dir, overrides);
}

Scenario LoadScenarioFile(const std::string& path, std::span<const std::string> overrides) {
  const std::string text = ReadOrThrow(path, "scenario");
  const std::string base_dir = fs::path(path).parent_path().string();
  return LoadScenario(text, path, base_dir, overrides);
}

}  // namespace diffctl
