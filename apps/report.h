// `diffctl report LOG.csv -o OUT.html` (docs/report.md): reads
// a log, its summary (--summary, or the companion X.json beside X.csv), and
// writes one self-contained HTML page of plots (io/report.h).
#pragma once

#include <string>

namespace diffctl {

struct ReportCliOptions {
  std::string log_path;
  std::string output_path;   // -o, required
  std::string title;         // --title; empty: from the log's name
  std::string summary_path;  // --summary; empty: the companion JSON when it exists
  bool no_summary = false;   // --no-summary: not even the companion
  bool quiet = false;
};

/// Writes the page; prints one line (size, rows, times) to stderr unless
/// quiet. Returns the exit code; throws std::runtime_error naming the file
/// (and line) on a missing or malformed log or summary, or a failed write.
int RunReport(const ReportCliOptions& options);

}  // namespace diffctl
