#include "apps/report.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/output_path.h"
#include "io/log_reader.h"
#include "io/report.h"

namespace diffctl {
namespace {

// The summary file as JSON; throws naming the file, and the line of a syntax error.
nlohmann::ordered_json ReadSummary(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the summary", path));
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  try {
    return nlohmann::ordered_json::parse(s);
  } catch (const nlohmann::json::parse_error& e) {
    std::size_t line = 1;
    for (std::size_t i = 0; i < e.byte && i < s.size(); ++i) line += s[i] == '\n';
    throw std::runtime_error(fmt::format("{}:{}: not a JSON summary: {}", path, line, e.what()));
  }
}

bool IsRegularFile(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

}  // namespace

int RunReport(const ReportCliOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const LogTable log = ReadLog(o.log_path);
  for (const std::string& w : log.warnings) fmt::print(stderr, "diffctl: warning: {}\n", w);
  const auto read = Clock::now();

  nlohmann::ordered_json summary;
  std::string summary_path;
  if (!o.summary_path.empty()) {
    summary_path = o.summary_path;
    summary = ReadSummary(summary_path);
  } else if (!o.no_summary) {
    const std::string companion = CompanionSummaryPath(o.log_path);
    if (companion != o.log_path && IsRegularFile(companion)) {
      summary_path = companion;
      summary = ReadSummary(summary_path);
    }
  }

  ReportOptions options;
  options.title = o.title;
  options.summary_path = summary_path;
  const std::string html =
      RenderReport(log, summary_path.empty() ? nullptr : &summary, options);
  const auto rendered = Clock::now();

  MakeParentFolders(o.output_path, "report");
  std::ofstream out(o.output_path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(fmt::format("{}: cannot write the report", o.output_path));
  out.write(html.data(), static_cast<std::streamsize>(html.size()));
  out.close();
  if (!out) throw std::runtime_error(fmt::format("{}: writing the report failed", o.output_path));

  if (!o.quiet) {
    const auto seconds = [](Clock::duration d) { return std::chrono::duration<double>(d).count(); };
    fmt::print(stderr, "diffctl: report: {} ({:.1f} kB) from {} rows{}; read {:.3f} s, rendered {:.3f} s\n",
               o.output_path, html.size() / 1e3, log.rows(),
               summary_path.empty() ? "" : " and " + summary_path, seconds(read - start),
               seconds(rendered - read));
  }
  return 0;
}

}  // namespace diffctl
