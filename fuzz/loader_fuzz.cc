// libFuzzer target of the config and scenario loader (config/scenario.h):
// arbitrary text as a scenario and as a robot config. ConfigError is the
// expected outcome of bad input; anything else (another exception, a crash, a
// sanitizer report) is a finding.
//
// Lines "#set SECTION.KEY=VALUE" (YAML comments, so the text still parses)
// are also given as overrides, as `diffctl sim --set` does. A relative
// `config:` resolves against the repository (DIFFCTL_SOURCE_DIR), so the seed
// scenarios may name profiles/rac.yaml.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "config/scenario.h"

#ifndef DIFFCTL_SOURCE_DIR
#define DIFFCTL_SOURCE_DIR "."
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (text.compare(start, 5, "#set ") == 0)
      overrides.push_back(text.substr(start + 5, end - start - 5));
    start = end + 1;
  }
  try {
    const diffctl::Scenario s =
        diffctl::LoadScenarioText(text, "fuzz.yaml", DIFFCTL_SOURCE_DIR, overrides);
    (void)s;
  } catch (const diffctl::ConfigError&) {
  }
  try {
    std::vector<std::string> warnings;
    (void)diffctl::LoadConfigText(text, "fuzz.yaml", &warnings);
  } catch (const diffctl::ConfigError&) {
  }
  return 0;
}
