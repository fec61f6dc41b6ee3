// `diffctl report`: one self-contained HTML page of a log (docs/report.md):
// its SVG plots (paths, pose errors, velocities, θ̂, covariance with the fused
// camera cycles, duties, mode; drawn by io/plot.h with io/svg.h), and the
// run's summary and per-task timing when a summary is given. No scripts, no
// external resources; long logs are decimated per pixel column (first, min,
// max, last) so spikes survive and a 600 000-row log gives well under a few MB.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "io/log_reader.h"
#include "io/svg.h"  // XmlEscape, which the page's text goes through too

namespace diffctl {

struct ReportOptions {
  std::string title;         // empty: "diffctl report: <log file name>"
  std::string summary_path;  // where the summary came from (shown with its table), may be ""
  int width = 1000;          // width of every plot [px], at least 400
};

/// The companion summary of a log as `diffctl run` writes it: X.csv → X.json
/// (a name without an extension gets ".json" appended).
std::string CompanionSummaryPath(const std::string& log_path);

/// The report page. `summary` (may be null): a summary of `diffctl sim` or
/// `diffctl run` (with "timing": a table per task).
std::string RenderReport(const LogTable& log, const nlohmann::ordered_json* summary,
                         const ReportOptions& options);

}  // namespace diffctl
