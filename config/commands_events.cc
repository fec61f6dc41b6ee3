// The commands and events of a scenario: each item's kind and fields checked
// (a map, known kind, known and required fields), its values parsed, and
// each command checked like a protocol command (ValidateCommand).
#include <algorithm>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/loader_impl.h"
#include "core/commands.h"
#include "core/message.h"

namespace diffctl::loader_internal {
namespace {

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

}  // namespace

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

}  // namespace diffctl::loader_internal
