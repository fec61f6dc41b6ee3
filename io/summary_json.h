// The run summary as JSON (docs/log.md).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "runtime/lockstep.h"
#include "runtime/pose_source.h"

namespace diffctl {

nlohmann::ordered_json SummaryToJson(const RunSummary& summary);

/// A network pose source's health (status, the run summary; docs/pose-sources.md).
nlohmann::ordered_json PoseSourceHealthJson(const PoseSourceHealth& h);

/// Writes `summary` to `path` (2-space indented, a newline at the end);
/// throws std::runtime_error naming the file when it cannot.
void WriteSummaryFile(const std::string& path, const nlohmann::ordered_json& summary);

}  // namespace diffctl
