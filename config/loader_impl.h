// What the loader's sources share (config/loader.cc, scalars.cc,
// cross_checks.cc, commands_events.cc, overrides.cc). Internal to the config
// library: nothing outside config/ includes it. Everything one load builds
// lives in a LoadState and is returned only when every check passed.
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/scenario.h"
#include "config/schema.h"

namespace diffctl::loader_internal {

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

// The top-level entries of a YAML map, in file order.
using EntryList = std::vector<std::pair<YAML::Node, YAML::Node>>;

// ---- Messages and the YAML tree (loader.cc) ------------------------------------

// The config file a scenario's `config:` names (relative to the scenario's
// directory, the current directory, then the source tree); throws
// ConfigError at `file`:`line` when none exists.
std::string ResolveConfigPath(const std::string& config, const std::string& base_dir,
                              std::string_view file, int line);

// Before the scenario's YAML tree is built (prescan.cc): a `commands[i].points`
// list far longer than its planner key allows is refused with the full
// load's message, in constant memory. Throws ConfigError.
void PrecheckPointLists(const std::string& text, std::string_view name,
                        const std::string& base_dir, std::span<const std::string> overrides);

// The 1-based line of a node; `fallback` (the key's line) for an empty value,
// whose mark points past it.
int LineOf(const YAML::Node& node, int fallback = 1);

// The value as written, for "(got ...)".
std::string Got(const YAML::Node& node);

// "<file>:<line>: <text>"; line 0 (a command-line --set) gives "<file>: <text>".
[[noreturn]] void FailPlain(std::string_view file, int line, std::string_view text);

// "<file>:<line>: <key>: <what> (got <got>; allowed: <allowed>)"
[[noreturn]] void Fail(std::string_view file, int line, std::string_view key, std::string_view what,
                       std::string_view got, std::string_view allowed);

// "a, b, c".
std::string Join(const std::vector<std::string_view>& items);

// The entries of a map in file order, with duplicate keys rejected.
EntryList Entries(const YAML::Node& map, std::string_view file, std::string_view where);

// Applies one map of keys (a section, or a group such as runtime.priorities)
// over the state, key by key.
void ApplyMap(LoadState* st, const YAML::Node& map, const std::string& prefix,
              std::string_view file, int line);

// ---- Scalars (scalars.cc) --------------------------------------------------------

// A scalar without the non-specific tag "!" (which makes it a string).
bool IsPlainScalar(const YAML::Node& node);

// A YAML value checked against its spec. `key` names it in messages, which
// point at the value's line (`key_line` when the value is empty).
ConfigValue ParseValue(const YAML::Node& node, const ValueSpec& spec, std::string_view file,
                       std::string_view key, int key_line);

// Specs of values that are not schema keys (duration, command and event fields).
ValueSpec NumberSpec(std::string_view name, std::string_view unit, Bounds bounds = AnyFinite());
ValueSpec ListSpec(std::string_view name, std::string_view unit, int length);
ValueSpec EnumSpec(std::string_view name, std::vector<std::string_view> choices);

// ---- Checks on the merged values (cross_checks.cc) --------------------------------

// Checks that involve more than one key, on the merged values.
void CheckCrossKeys(const LoadState& st);

// Every value that the schema accepts but this scenario cannot run (today:
// what needs the dynamic plant on the ideal unicycle).
void RejectNotAvailableYet(const LoadState& st);

// One line per explicitly set key that has no effect and differs from its
// default, in schema order.
std::vector<std::string> InertKeyWarnings(const LoadState& st);

// ---- Commands and events of a scenario (commands_events.cc) ------------------------

// `commands:` (`line`: its key's) into st->scenario.commands, each checked
// with ValidateCommand.
void ParseCommands(LoadState* st, const YAML::Node& list, int line);

// `events:` into st->scenario.events.
void ParseEvents(LoadState* st, const YAML::Node& list, int line);

// ---- --set overrides (overrides.cc) ----------------------------------------------

// The VALUE of `--set KEY=VALUE` as YAML; `origin` names the assignment.
YAML::Node OverrideValue(const std::string& origin, const std::string& text);

// Replaces (or adds) the scenario's top-level `duration`, `seed`, `commands`
// and `events` entries with those `overrides` that set them, recording in
// `top_origin` the `--set` that replaced each; returns the other overrides
// (section keys, for ApplyOverride) in order.
std::vector<std::string> ReplaceTopLevelKeys(std::span<const std::string> overrides,
                                             EntryList* entries,
                                             std::map<std::string, std::string>* top_origin);

// One `--set SECTION.KEY=VALUE`, checked like the same key in a file.
void ApplyOverride(LoadState* st, const std::string& assignment);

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

}  // namespace diffctl::loader_internal
