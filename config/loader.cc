// YAML loading of configs and scenarios (docs/config.md), driven by the
// schema (config/schema.h): the entry points, the files and the YAML tree
// (messages, maps of keys, sections, the scenario's top level). Everything
// is built in a local LoadState (config/loader_impl.h) and returned only when
// every check passed: loading is all-or-nothing. The values themselves are
// parsed in scalars.cc, checked across keys in cross_checks.cc; commands and
// events are commands_events.cc's, `--set` overrides overrides.cc's.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/loader_impl.h"
#include "config/scenario.h"
#include "config/schema.h"

#ifndef DIFFCTL_SOURCE_DIR
#define DIFFCTL_SOURCE_DIR "."
#endif

namespace diffctl {

namespace fs = std::filesystem;

namespace loader_internal {
namespace {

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

}  // namespace

// The 1-based line of a node; `fallback` (the key's line) for an empty value,
// whose mark points past it.
int LineOf(const YAML::Node& node, int fallback) {
  const YAML::Mark mark = node.Mark();
  return node.IsNull() || mark.line < 0 ? fallback : mark.line + 1;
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

// The entries of a map in file order, with duplicate keys rejected.
EntryList Entries(const YAML::Node& map, std::string_view file, std::string_view where) {
  EntryList entries;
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
    if (const RenamedKey* renamed = FindRenamedKey(path)) {
      FailPlain(file, key_line,
                path + " is now " + std::string(renamed->now) + ": rename the key (known keys of " +
                    prefix + ": " + Join(ChildNames(prefix)) + ")");
    }
    FailPlain(file, key_line,
              "unknown key '" + path + "' (known keys of " + prefix + ": " +
                  Join(ChildNames(prefix)) + ")");
  }
}

namespace {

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

}  // namespace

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

namespace {

Scenario LoadScenario(const std::string& text, const std::string& name,
                      const std::string& base_dir, std::span<const std::string> overrides) {
  LoadState st;
  st.file = name;
  st.scenario.path = name;
  PrecheckPointLists(text, name, base_dir, overrides);
  const YAML::Node root = ParseYaml(text, name);
  EntryList entries;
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

  // `--set duration=S`, `seed=N`, `commands=[...]`, `events=[...]` replace
  // the file's top-level key; the rest are section keys, applied after the file.
  std::map<std::string, std::string> top_origin;  // top-level key -> the `--set` that replaced it
  const std::vector<std::string> section_overrides =
      ReplaceTopLevelKeys(overrides, &entries, &top_origin);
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
}  // namespace loader_internal

Params LoadConfigText(const std::string& text, const std::string& name) {
  return loader_internal::LoadConfig(text, name, nullptr);
}

Params LoadConfigText(const std::string& text, const std::string& name,
                      std::vector<std::string>* warnings) {
  return loader_internal::LoadConfig(text, name, warnings);
}

Params LoadConfigFile(const std::string& path) { return LoadConfigFile(path, nullptr); }

Params LoadConfigFile(const std::string& path, std::vector<std::string>* warnings) {
  return loader_internal::LoadConfig(loader_internal::ReadOrThrow(path, "config"), path, warnings);
}

Scenario LoadScenarioText(const std::string& text, const std::string& name,
                          const std::string& base_dir, std::span<const std::string> overrides) {
  return loader_internal::LoadScenario(text, name, base_dir, overrides);
}

Scenario LoadScenarioFile(const std::string& path, std::span<const std::string> overrides) {
  const std::string text = loader_internal::ReadOrThrow(path, "scenario");
  const std::string base_dir = fs::path(path).parent_path().string();
  return loader_internal::LoadScenario(text, path, base_dir, overrides);
}

}  // namespace diffctl
