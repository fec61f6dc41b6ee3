// The run summary as JSON (docs/log.md).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "runtime/lockstep.h"

namespace diffctl {

nlohmann::ordered_json SummaryToJson(const RunSummary& summary);

/// Writes `summary` to `path` (2-space indented, a newline at the end);
/// throws std::runtime_error naming the file when it cannot.
void WriteSummaryFile(const std::string& path, const nlohmann::ordered_json& summary);

}  // namespace diffctl
