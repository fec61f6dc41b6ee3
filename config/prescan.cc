// Point lists counted before the YAML tree is built.
//
// yaml-cpp's tree costs about 50 times its text (a 15 MiB scenario with a
// 500 000-point path takes 750 MB and 4 s to build), so a list far longer
// than the planner takes would cost that much before the loader could say
// so. This pass reads the scenario as a stream of parser events, in constant
// memory, and counts the items of every `commands[i].points`; a list longer
// than kPrescanListItems that exceeds its planner key
// (planner.max_path_points, planner.max_trajectory_points) is refused here
// with the message the full load would give. Shorter lists, and everything
// else, are left to the full load, which checks them exactly.
//
// The limits are the config's (the scenario's `config:`), with the
// scenario's own `planner:` values and the `--set` overrides over them.
// Where this pass cannot tell a limit for sure (an alias, a value that is
// not a plain integer), it refuses nothing and the full load decides.
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "config/loader_impl.h"

namespace diffctl::loader_internal {
namespace {

// Lists up to this long are left to the full load (their tree is cheap:
// ~0.6 s and ~100 MB at the most).
constexpr std::int64_t kPrescanListItems = 1 << 16;

// A limit written as a plain integer in int's range; nullopt otherwise (the
// full load says what is wrong with it).
std::optional<int> PlainInteger(std::string_view text) {
  int value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

struct PointList {
  int command = 0;         // index in commands
  int line = 0;            // 1-based line of the list
  std::int64_t count = 0;  // its items
  std::string cmd;         // the command's `cmd`, when it is a plain scalar
};

// What the pass keeps: the scenario's config, its planner limits, its lists.
struct Prescan {
  std::string config;
  std::optional<int> max_path_points, max_trajectory_points;
  bool limits_unsure = false;
  std::vector<PointList> lists;  // only those longer than kPrescanListItems
};

class Counter final : public YAML::EventHandler {
 public:
  explicit Counter(Prescan* out) : out_(out) {}

  void OnDocumentStart(const YAML::Mark&) override { ++documents_; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Node(mark, Kind::kNull, nullptr); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    Node(mark, Kind::kAlias, nullptr);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    Node(mark, Kind::kScalar, &value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Node(mark, Kind::kSequence, nullptr);
  }
  void OnSequenceEnd() override { End(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Node(mark, Kind::kMap, nullptr);
  }
  void OnMapEnd() override { End(); }

 private:
  enum class Kind { kNull, kAlias, kScalar, kSequence, kMap };
  enum class Role { kOther, kRoot, kPlanner, kCommands, kCommand, kPoints };
  struct Frame {
    Role role = Role::kOther;
    bool map = false;
    bool want_key = true;  // a map: the next node is a key
    std::string key;       // a map: the key of the value that comes next
    std::int64_t items = 0;
    int line = 0;
    PointList list;  // kCommand: its points; kPoints: the list being counted
  };

  void Node(const YAML::Mark& mark, Kind kind, const std::string* scalar) {
    Role role = Role::kOther;
    if (stack_.empty()) {
      if (documents_ == 1 && kind == Kind::kMap) role = Role::kRoot;
    } else if (Frame& parent = stack_.back(); parent.map) {
      if (parent.want_key) {
        parent.key = scalar != nullptr ? *scalar : std::string();
        parent.want_key = false;
      } else {
        role = Value(&parent, kind, scalar);
        parent.want_key = true;
      }
    } else {
      ++parent.items;
      if (parent.role == Role::kCommands && kind == Kind::kMap) role = Role::kCommand;
    }
    if (kind != Kind::kSequence && kind != Kind::kMap) return;
    Frame f;
    f.role = role;
    f.map = kind == Kind::kMap;
    f.line = mark.line + 1;
    if (role == Role::kCommand) f.list.command = static_cast<int>(stack_.back().items - 1);
    stack_.push_back(std::move(f));
  }

  // A map's value: what it is, given its key.
  Role Value(Frame* parent, Kind kind, const std::string* scalar) {
    const std::string& key = parent->key;
    switch (parent->role) {
      case Role::kRoot:
        if (key == "config" && scalar != nullptr) out_->config = *scalar;
        if (key == "planner" && kind == Kind::kMap) return Role::kPlanner;
        if (key == "commands" && kind == Kind::kSequence) return Role::kCommands;
        return Role::kOther;
      case Role::kPlanner:
        if (key == "max_path_points" || key == "max_trajectory_points") {
          const std::optional<int> n = scalar != nullptr ? PlainInteger(*scalar) : std::nullopt;
          if (!n) out_->limits_unsure = true;
          (key == "max_path_points" ? out_->max_path_points : out_->max_trajectory_points) = n;
        }
        return Role::kOther;
      case Role::kCommand:
        if (key == "cmd" && scalar != nullptr) parent->list.cmd = *scalar;
        if (key == "points" && kind == Kind::kSequence) return Role::kPoints;
        return Role::kOther;
      default:
        return Role::kOther;
    }
  }

  void End() {
    Frame f = std::move(stack_.back());
    stack_.pop_back();
    if (f.role == Role::kPoints && !stack_.empty() && stack_.back().role == Role::kCommand) {
      PointList& list = stack_.back().list;
      list.line = f.line;
      list.count = f.items;
    } else if (f.role == Role::kCommand && f.list.count > kPrescanListItems) {
      out_->lists.push_back(std::move(f.list));
    }
  }

  Prescan* out_;
  std::vector<Frame> stack_;
  int documents_ = 0;
};

}  // namespace

void PrecheckPointLists(const std::string& text, std::string_view name, const std::string& base_dir,
                        std::span<const std::string> overrides) {
  for (const std::string& o : overrides) {
    if (o.starts_with("commands=")) return;  // the file's commands are replaced
  }
  Prescan scan;
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    Counter counter(&scan);
    parser.HandleNextDocument(counter);
  } catch (const YAML::Exception& e) {
    FailPlain(name, e.mark.is_null() ? 1 : e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
  if (scan.lists.empty() || scan.limits_unsure) return;

  Params params;
  if (!scan.config.empty()) {
    // Any error of the config is the full load's to report, where it has its line.
    try {
      params = LoadConfigFile(ResolveConfigPath(scan.config, base_dir, name, 1));
    } catch (const ConfigError&) {
      return;
    }
  }
  if (scan.max_path_points) params.planner.max_path_points = *scan.max_path_points;
  if (scan.max_trajectory_points)
    params.planner.max_trajectory_points = *scan.max_trajectory_points;
  for (const std::string& o : overrides) {
    for (const char* key : {"planner.max_path_points=", "planner.max_trajectory_points="}) {
      const std::string_view k(key);
      if (!o.starts_with(k)) continue;
      const std::optional<int> n = PlainInteger(std::string_view(o).substr(k.size()));
      if (!n) return;
      (k.starts_with("planner.max_path") ? params.planner.max_path_points
                                         : params.planner.max_trajectory_points) = *n;
    }
  }
  for (const PointList& list : scan.lists) {
    const bool trajectory = list.cmd == "set_trajectory";
    if (!trajectory && list.cmd != "follow_path") continue;  // the full load says what is wrong
    const int limit =
        trajectory ? params.planner.max_trajectory_points : params.planner.max_path_points;
    if (list.count <= limit) continue;
    FailPlain(name, list.line,
              "commands[" + std::to_string(list.command) +
                  "].points: " + std::to_string(list.count) + " points exceed " +
                  (trajectory ? "planner.max_trajectory_points" : "planner.max_path_points") +
                  " = " + std::to_string(limit));
  }
}

}  // namespace diffctl::loader_internal
