// The run summary as JSON (DESIGN.md §8).
#pragma once

#include <nlohmann/json.hpp>

#include "runtime/lockstep.h"

namespace diffctl {

nlohmann::ordered_json SummaryToJson(const RunSummary& summary);

}  // namespace diffctl
