// Text generated from the schema (config/schema.h): the user reference
// docs/config.md and a complete, commented YAML config.
#pragma once

#include <string>

#include "core/params.h"

namespace diffctl {

/// The whole of docs/config.md: how configs and scenario overrides work, the
/// error format, `auto`, one table per section (key, default, unit, range,
/// description) and the scenario file keys. Deterministic;
/// tests/config/config_doc_test.cc fails when docs/config.md differs from it,
/// and tools/render_config_doc.cc writes it (`./dev docs`).
std::string RenderConfigReference();

/// A config file that sets every key of `params` explicitly, each with a
/// trailing "# [unit] meaning" comment; loading it gives `params` back.
std::string RenderConfigYaml(const Params& params);

}  // namespace diffctl
