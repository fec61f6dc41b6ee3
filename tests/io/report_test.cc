// Tests of the report page (io/report.h, docs/report.md): one <svg> per plot,
// every SVG well formed, the title escaped, absent and empty columns left out
// with a note, a one-cycle spike surviving the decimation, the size of a
// 100 000-row report, the summary and timing tables, and a real log of the
// lockstep host.
#include "io/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "config/scenario.h"
#include "io/log_reader.h"
#include "io/log_writer.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

const std::string kRoot = DIFFCTL_SOURCE_DIR;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The plots of a complete log, by the id of their <svg>.
const std::vector<std::string> kAllPlots = {
    "plot-path", "plot-error-xy", "plot-error-h",  "plot-v",    "plot-w",
    "plot-theta", "plot-sigma-xy", "plot-sigma-h", "plot-duty", "plot-mode"};

std::size_t Count(const std::string& haystack, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + needle.size())) {
    ++n;
  }
  return n;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, sep);) out.push_back(part);
  return out;
}

// A log in memory with the columns of LogHeader(), `rows` cycles of 1 ms, and
// every numeric cell from `value(row, column name)`; mode "path" then "hold".
template <class F>
LogTable Synthetic(std::size_t rows, F value, const std::vector<std::string>& drop = {}) {
  LogTable log;
  log.path = "synthetic.csv";
  for (const std::string& c : Split(LogHeader(), ',')) {
    if (std::find(drop.begin(), drop.end(), c) == drop.end()) log.columns.push_back(c);
  }
  log.text.resize(log.columns.size());
  const int mode = log.Column("mode");
  LogTable::TextColumn* modes =
      mode >= 0 ? &log.text[static_cast<std::size_t>(mode)] : nullptr;
  if (modes != nullptr) modes->strings = {"", "path", "hold"};
  for (std::size_t r = 0; r < rows; ++r) {
    std::vector<double>& row = log.values.emplace_back(log.columns.size(), kNaN);
    for (std::size_t c = 0; c < log.columns.size(); ++c) {
      row[c] = log.columns[c] == "t" ? static_cast<double>(r) * 1e-3
               : log.columns[c] == "mode" ? kNaN
                                          : value(r, log.columns[c]);
    }
    if (modes != nullptr) modes->ids.push_back(r < rows * 3 / 4 ? 1 : 2);
  }
  return log;
}

double Smooth(std::size_t r, const std::string& column) {
  const double t = static_cast<double>(r) * 1e-3;
  if (column.starts_with("p_")) return 1e-6 * (1.0 + 0.5 * std::sin(t));
  if (column.starts_with("theta_")) return 0.5 + 0.01 * std::sin(t);
  if (column == "vision") return r % 3 == 0 ? 1.0 : 0.0;
  return std::sin(t + static_cast<double>(column.size()));
}

// Every <svg>…</svg> of the page.
std::vector<std::string> SvgsOf(const std::string& html) {
  std::vector<std::string> out;
  for (std::size_t pos = html.find("<svg"); pos != std::string::npos;
       pos = html.find("<svg", pos + 1)) {
    const std::size_t end = html.find("</svg>", pos);
    if (end == std::string::npos) {
      out.push_back(html.substr(pos));  // unclosed: the checker below fails on it
      break;
    }
    out.push_back(html.substr(pos, end + 6 - pos));
  }
  return out;
}

// A small XML well-formedness check: tags nest and close, attribute values
// are quoted, no '<' or bare '&' in text or attributes.
::testing::AssertionResult WellFormed(const std::string& xml) {
  std::vector<std::string> open;
  std::size_t i = 0;
  while (i < xml.size()) {
    if (xml[i] == '&') {
      const std::size_t semi = xml.find(';', i);
      if (semi == std::string::npos || semi - i > 8)
        return ::testing::AssertionFailure() << "bare & at " << i;
      i = semi + 1;
      continue;
    }
    if (xml[i] != '<') {
      ++i;
      continue;
    }
    bool quoted = false;
    std::size_t j = i + 1;
    for (; j < xml.size(); ++j) {
      if (xml[j] == '"') quoted = !quoted;
      if (quoted && xml[j] == '<') return ::testing::AssertionFailure() << "< in an attribute";
      if (quoted && xml[j] == '&') {
        const std::size_t semi = xml.find(';', j);
        if (semi == std::string::npos || semi - j > 8)
          return ::testing::AssertionFailure() << "bare & in an attribute at " << j;
      }
      if (!quoted && xml[j] == '>') break;
    }
    if (j >= xml.size()) return ::testing::AssertionFailure() << "unterminated tag at " << i;
    const std::string tag = xml.substr(i + 1, j - i - 1);
    if (tag.empty()) return ::testing::AssertionFailure() << "empty tag at " << i;
    if (tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (open.empty() || open.back() != name)
        return ::testing::AssertionFailure()
               << "</" << name << "> closes " << (open.empty() ? "nothing" : open.back());
      open.pop_back();
    } else if (tag.back() != '/') {
      open.push_back(tag.substr(0, tag.find_first_of(" \n\t")));
    }
    i = j + 1;
  }
  if (!open.empty()) return ::testing::AssertionFailure() << "<" << open.back() << "> not closed";
  return ::testing::AssertionSuccess();
}

TEST(ReportTest, OneSvgPerPlotAllWellFormed) {
  const LogTable log = Synthetic(2000, Smooth);
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_EQ(Count(html, "<svg"), kAllPlots.size());
  EXPECT_EQ(Count(html, "</svg>"), kAllPlots.size());
  for (const std::string& id : kAllPlots) {
    EXPECT_EQ(Count(html, "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"" + id + "\""), 1u) << id;
  }
  for (const std::string& svg : SvgsOf(html)) EXPECT_TRUE(WellFormed(svg)) << svg.substr(0, 200);
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  EXPECT_THAT(html, HasSubstr("</html>"));
  // Self-contained: no scripts, no external resources.
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("src=")));
  EXPECT_THAT(html, Not(HasSubstr("http://e")));
  EXPECT_THAT(html, Not(HasSubstr("https://")));
  EXPECT_THAT(html, Not(HasSubstr("Not plotted")));
  EXPECT_THAT(html, Not(HasSubstr("Left out")));
  // Units and legends.
  EXPECT_THAT(html, HasSubstr(">t [s]</text>"));
  EXPECT_THAT(html, HasSubstr(">error [mm]</text>"));
  EXPECT_THAT(html, HasSubstr(">e_h [deg]</text>"));
  EXPECT_THAT(html, HasSubstr(">σ [mm]</text>"));
  EXPECT_THAT(html, HasSubstr(">x [m]</text>"));
  EXPECT_THAT(html, HasSubstr(">v_ref</text>"));
  EXPECT_THAT(html, HasSubstr(">path</text>"));  // the mode legend
  EXPECT_THAT(html, HasSubstr(">hold</text>"));
  EXPECT_THAT(html, HasSubstr("vision fused"));
  EXPECT_THAT(html, HasSubstr("diffctl report: synthetic.csv"));  // the default title
}

TEST(ReportTest, TheWholePageIsWellFormedBelowTheHead) {
  const LogTable log = Synthetic(500, Smooth);
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  const std::size_t body = html.find("<body>");
  const std::size_t end = html.find("</body>");
  ASSERT_NE(body, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  EXPECT_TRUE(WellFormed(html.substr(body, end + 7 - body)));
}

TEST(ReportTest, TitleIsEscaped) {
  const LogTable log = Synthetic(100, Smooth);
  ReportOptions options;
  options.title = "run <1> & \"the 'best'\"";
  const std::string html = RenderReport(log, nullptr, options);
  const std::string escaped = "run &lt;1&gt; &amp; &quot;the &#39;best&#39;&quot;";
  EXPECT_THAT(html, HasSubstr("<title>" + escaped + "</title>"));
  EXPECT_THAT(html, HasSubstr("<h1>" + escaped + "</h1>"));
  EXPECT_THAT(html, Not(HasSubstr("<1>")));
}

TEST(ReportTest, LogPathIsEscaped) {
  LogTable log = Synthetic(10, Smooth);
  log.path = "/tmp/<odd>&name.csv";
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_THAT(html, HasSubstr("/tmp/&lt;odd&gt;&amp;name.csv"));
  EXPECT_THAT(html, Not(HasSubstr("<odd>")));
}

TEST(ReportTest, AbsentColumnsAreLeftOutWithANote) {
  // No duties at all, no e_y, no θ̂₃: the duty plot goes, the others stay
  // with notes.
  const LogTable log = Synthetic(300, Smooth, {"duty_l", "duty_r", "e_y", "theta_3", "mode"});
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_THAT(html, Not(HasSubstr("id=\"plot-duty\"")));
  EXPECT_THAT(html, Not(HasSubstr("id=\"plot-mode\"")));
  EXPECT_THAT(html, HasSubstr("Not plotted: duty_l: absent from the log; duty_r: absent from the log."));
  EXPECT_THAT(html, HasSubstr("Not plotted: mode: absent from the log."));
  EXPECT_THAT(html, HasSubstr("id=\"plot-error-xy\""));
  EXPECT_THAT(html, HasSubstr("Left out: e_y: absent from the log."));
  EXPECT_THAT(html, HasSubstr("Left out: theta_3: absent from the log."));
  EXPECT_EQ(Count(html, "<svg"), kAllPlots.size() - 2);
  for (const std::string& svg : SvgsOf(html)) EXPECT_TRUE(WellFormed(svg));
}

TEST(ReportTest, EmptyColumnsAreLeftOutWithANote) {
  // A hardware log: no true pose; the EKF has no covariance yet.
  const LogTable log = Synthetic(300, [](std::size_t r, const std::string& c) {
    if (c == "x" || c == "y" || c == "h" || c.starts_with("p_")) return kNaN;
    return Smooth(r, c);
  });
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_THAT(html, HasSubstr("id=\"plot-path\""));  // estimate and reference
  EXPECT_THAT(html, HasSubstr("Left out: true (x, y) (x: no values)."));
  EXPECT_THAT(html, Not(HasSubstr("id=\"plot-sigma-xy\"")));
  EXPECT_THAT(html, HasSubstr("Not plotted: p_xx: no values; p_yy: no values."));
  EXPECT_EQ(Count(html, "<svg"), kAllPlots.size() - 2);
}

TEST(ReportTest, AllZeroThetaIsLeftOut) {
  const LogTable log = Synthetic(200, [](std::size_t r, const std::string& c) {
    return c == "theta_2" ? 0.0 : Smooth(r, c);
  });
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_THAT(html, HasSubstr("Left out: theta_2 (all zero): no values."));
  EXPECT_THAT(html, HasSubstr("id=\"plot-theta\""));
}

TEST(ReportTest, NoRowsNoPlots) {
  LogTable log;
  log.path = "empty.csv";
  log.columns = Split(LogHeader(), ',');
  log.text.resize(log.columns.size());
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_EQ(Count(html, "<svg"), 0u);
  EXPECT_THAT(html, HasSubstr("The log has no rows"));
}

// The y coordinates of the first <path> in the <svg> with this id.
std::vector<double> PathYs(const std::string& html, const std::string& id) {
  const std::size_t svg = html.find("id=\"" + id + "\"");
  const std::size_t path = html.find("<path", svg);
  const std::size_t d = html.find(" d=\"", path) + 4;
  const std::string data = html.substr(d, html.find('"', d) - d);
  std::vector<double> ys;
  std::size_t i = 0;
  while (i < data.size()) {
    if (data[i] == 'M' || data[i] == 'L') {
      const std::size_t space = data.find(' ', i);
      const std::size_t end = data.find_first_of("MLh", space);
      ys.push_back(std::stod(data.substr(space + 1, end - space - 1)));
      i = end == std::string::npos ? data.size() : end;
    } else {
      ++i;
    }
  }
  return ys;
}

TEST(ReportTest, LongLogIsDecimatedAndSpikesSurvive) {
  // 100 000 rows with noise; one cycle of e_x is a 50 mm spike over ±0.05 mm.
  const std::size_t rows = 100000, spike = 61234;
  std::uint64_t state = 12345;
  auto noise = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  };
  const LogTable log = Synthetic(rows, [&](std::size_t r, const std::string& c) {
    if (c == "e_x") return r == spike ? 0.05 : 1e-4 * noise();
    if (c == "e_y") return 1e-4 * noise();  // same plot: the same small scale
    return Smooth(r, c) + 0.01 * noise();
  });
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_LT(html.size(), 2'000'000u) << "a 100 000-row report stays small";
  EXPECT_EQ(Count(html, "<svg"), kAllPlots.size());
  for (const std::string& svg : SvgsOf(html)) EXPECT_TRUE(WellFormed(svg));
  // e_x is the first path of the error plot: its highest point (smallest y)
  // is the spike, far above the ±0.05 mm noise.
  const std::vector<double> ys = PathYs(html, "plot-error-xy");
  ASSERT_FALSE(ys.empty());
  EXPECT_LT(ys.size(), 4 * 1000u) << "at most 4 points a pixel column";
  const double top = *std::min_element(ys.begin(), ys.end());
  std::vector<double> sorted = ys;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  EXPECT_LT(top, median - 100) << "the spike is ~an area's height above the noise";
  EXPECT_EQ(std::count_if(ys.begin(), ys.end(), [&](double y) { return y < median - 100; }), 1)
      << "one spike point";
}

TEST(ReportTest, SummaryAndTimingTables) {
  const LogTable log = Synthetic(100, Smooth);
  nlohmann::ordered_json summary = {
      {"rms_cross_track_m", 0.00081625},
      {"cycles", 577},
      {"ekf_final_bias", {{"a_l", -0.0005}, {"a_r", 0.25}}},
      {"theta_final", {0.6, 0.2, 0.0006, 0.0002}},
      {"final_mode", "hold <done>"},
      {"messages", {"first line", "second line"}},
      {"arrival_events", {{{"t", 0.0}}}},
      {"ekf_nees_mean", nullptr},
      {"timing",
       {{"control",
         {{"activations", 97},
          {"overruns", 1},
          {"skipped", 0},
          {"wake_latency", {{"p99_us", 150.25}, {"max_us", 15977.144}}},
          {"execution", {{"p99_us", 461.837}, {"max_us", 470.0}}}}},
        {"physics", {{"activations", 5091}, {"overruns", 4}}}}}};
  ReportOptions options;
  options.summary_path = "run.json";
  const std::string html = RenderReport(log, &summary, options);
  EXPECT_THAT(html, HasSubstr("id=\"summary\""));
  EXPECT_THAT(html, HasSubstr("<code>run.json</code>"));
  EXPECT_THAT(html, HasSubstr("<td><code>rms_cross_track_m</code></td><td class=\"num\">0.00081625</td>"));
  EXPECT_THAT(html, HasSubstr("<td><code>cycles</code></td><td class=\"num\">577</td>"));
  EXPECT_THAT(html, HasSubstr("<code>ekf_final_bias.a_l</code></td><td class=\"num\">-0.0005</td>"));
  EXPECT_THAT(html, HasSubstr("[0.6, 0.2, 0.0006, 0.0002]"));
  EXPECT_THAT(html, HasSubstr("hold &lt;done&gt;"));
  EXPECT_THAT(html, HasSubstr("first line\nsecond line"));
  EXPECT_THAT(html, HasSubstr("1 entries"));
  EXPECT_THAT(html, HasSubstr("<code>ekf_nees_mean</code></td><td class=\"num\">—</td>"));
  // The timing table, a row per task.
  EXPECT_THAT(html, HasSubstr("id=\"timing\""));
  EXPECT_THAT(html, HasSubstr("<tr><td><code>control</code></td><td class=\"num\">97</td><td "
                              "class=\"num\">1</td><td class=\"num\">0</td><td "
                              "class=\"num\">150.2</td><td class=\"num\">15977.1</td><td "
                              "class=\"num\">461.8</td><td class=\"num\">470.0</td></tr>"));
  EXPECT_THAT(html, HasSubstr("<tr><td><code>physics</code></td><td class=\"num\">5091</td><td "
                              "class=\"num\">4</td><td class=\"num\">—</td>"));
  EXPECT_THAT(html, Not(HasSubstr("<code>timing.")));  // not flattened into the summary
  const std::size_t body = html.find("<body>");
  EXPECT_TRUE(WellFormed(html.substr(body, html.find("</body>") + 7 - body)));
}

TEST(ReportTest, SimSummaryHasNoTimingTable) {
  const LogTable log = Synthetic(100, Smooth);
  const nlohmann::ordered_json summary = {{"cycles", 100}};
  const std::string html = RenderReport(log, &summary, ReportOptions{});
  EXPECT_THAT(html, HasSubstr("id=\"summary\""));
  EXPECT_THAT(html, Not(HasSubstr("id=\"timing\"")));
}

TEST(ReportTest, CompanionSummaryPath) {
  EXPECT_EQ(CompanionSummaryPath("out/run.csv"), "out/run.json");
  EXPECT_EQ(CompanionSummaryPath("run.log.csv"), "run.log.json");
  EXPECT_EQ(CompanionSummaryPath("out.d/run"), "out.d/run.json");
  EXPECT_EQ(CompanionSummaryPath("run"), "run.json");
  EXPECT_EQ(CompanionSummaryPath(".hidden"), ".hidden.json");
  EXPECT_EQ(CompanionSummaryPath("dir/.hidden"), "dir/.hidden.json");
}

TEST(ReportTest, ReportOfALockstepLog) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("diffctl_report_" + std::to_string(::getpid()) + ".csv"))
                               .string();
  const Scenario s = LoadScenarioText(
      "duration: 3.0\nseed: 2\nconfig: profiles/rac.yaml\n"
      "commands:\n  - {t: 0.2, cmd: set_trajectory, points: [[0.3, 0.0], [0.3, 0.2]]}\n",
      "report.yaml", kRoot);
  {
    CsvLogWriter writer(path);
    RunLockstep(s, &writer);
    writer.Close();
  }
  const LogTable log = ReadLog(path);
  std::filesystem::remove(path);
  const std::string html = RenderReport(log, nullptr, ReportOptions{});
  EXPECT_EQ(Count(html, "<svg"), kAllPlots.size());
  for (const std::string& svg : SvgsOf(html)) EXPECT_TRUE(WellFormed(svg));
  EXPECT_THAT(html, HasSubstr(">idle</text>"));
  EXPECT_THAT(html, HasSubstr(">trajectory</text>"));
}

}  // namespace
}  // namespace diffctl
