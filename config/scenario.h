// Loading robot configs and scenario files (docs/config.md). Loading is
// all-or-nothing: an unknown key, a wrong type or an out-of-range value throws
// ConfigError naming file, line, key, value and what is allowed.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <span>
#include <string>
#include <vector>

#include "core/commands.h"
#include "core/params.h"
#include "sim/scenario_spec.h"

namespace diffctl {

/// The largest scenario or config file the loader reads [bytes]: a larger one
/// is refused before it is read (docs/config.md).
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{16} << 20;  // 16 MiB

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A command of a scenario at simulated time t.
struct TimedCommand {
  double t_s = 0.0;
  Command command;
  int line = 0;  // 1-based line in the scenario file
};

struct Scenario {
  std::string path;         // the scenario file
  std::string config_path;  // resolved `config:` (empty: built-in defaults)
  double duration_s = 10.0;
  std::uint64_t seed = 1;
  Params params;  // config + the scenario's overrides
  PlantSpec plant;
  VisionSpec vision;
  std::vector<TimedCommand> commands;  // sorted by t (stable)
  std::vector<EventSpec> events;       // sorted by t (stable)
  // Owns the point lists that commands[i].command.points view (shared so that
  // copies of a Scenario keep the views valid).
  std::vector<std::shared_ptr<const std::vector<Waypoint>>> point_storage;
  // One line per key that was set explicitly (in the config file or the
  // scenario) to other than its default but has no effect, e.g.
  // "controller.kx = 2 has no effect under controller.gains: bandwidth ...".
  std::vector<std::string> warnings;
};

/// True when any of the scenario's commands is of `type`.
inline bool HasCommand(const Scenario& scenario, CommandType type) {
  for (const TimedCommand& c : scenario.commands) {
    if (c.command.type == type) return true;
  }
  return false;
}

/// Loads a robot + controller config (profiles/*.yaml) over the built-in
/// defaults. Throws ConfigError.
Params LoadConfigFile(const std::string& path);

/// Same, and appends to `warnings` (when not null) one line per key that was
/// set explicitly but has no effect (a key of the gain mode not chosen).
Params LoadConfigFile(const std::string& path, std::vector<std::string>* warnings);

/// Loads a scenario: its `config:` (tried relative to the scenario file's
/// directory, then the current directory, then DIFFCTL_SOURCE_DIR), then its
/// overrides (merged key by key), plant, vision, commands (each checked with
/// ValidateCommand) and events, then `overrides` in order: "SECTION.KEY=VALUE"
/// (`diffctl sim --set`), VALUE in YAML, checked like the key in a file.
/// Fills `warnings`. Throws ConfigError.
Scenario LoadScenarioFile(const std::string& path, std::span<const std::string> overrides = {});

/// Same, from text; `name` stands for the file in messages and `base_dir`
/// resolves a relative `config:`.
Scenario LoadScenarioText(const std::string& text, const std::string& name,
                          const std::string& base_dir,
                          std::span<const std::string> overrides = {});
Params LoadConfigText(const std::string& text, const std::string& name);
Params LoadConfigText(const std::string& text, const std::string& name,
                      std::vector<std::string>* warnings);

}  // namespace diffctl
