// `--set KEY=VALUE` overrides of a scenario (`diffctl sim --set`): the
// top-level keys they replace, and section keys applied over the file with
// errors that name the `--set`.
#include <algorithm>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "config/loader_impl.h"

namespace diffctl::loader_internal {

// The VALUE of `--set KEY=VALUE` as YAML; `origin` names the assignment.
YAML::Node OverrideValue(const std::string& origin, const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    FailPlain(origin, 0, "the value is not YAML: " + std::string(e.msg));
  }
}

// `--set duration=S`, `seed=N`, `commands=[...]`, `events=[...]` replace the
// file's top-level key (e.g. `--set 'events=[]'` runs a scenario without
// its disturbances), checked like it with errors naming the `--set`; the
// rest are section keys, applied after the file.
std::vector<std::string> ReplaceTopLevelKeys(std::span<const std::string> overrides,
                                             EntryList* entries,
                                             std::map<std::string, std::string>* top_origin) {
  std::vector<std::string> section_overrides;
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
    auto it = std::find_if(entries->begin(), entries->end(),
                           [&](const auto& e) { return e.first.Scalar() == key; });
    if (it != entries->end()) {
      it->second = value;
    } else {
      entries->emplace_back(YAML::Node(key), value);
    }
    (*top_origin)[key] = origin;
  }
  return section_overrides;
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

}  // namespace diffctl::loader_internal
