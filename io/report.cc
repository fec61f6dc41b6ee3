#include "io/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "io/plot.h"

namespace diffctl {

std::string CompanionSummaryPath(const std::string& log_path) {
  const std::size_t dot = log_path.rfind('.');
  const std::size_t slash = log_path.rfind('/');
  const bool has_extension =
      dot != std::string::npos && dot > 0 && (slash == std::string::npos || dot > slash + 1);
  return (has_extension ? log_path.substr(0, dot) : log_path) + ".json";
}

namespace {

using plot::Columns;
using plot::Data;
using plot::Plot;
using plot::Series;
using plot::TimeAxis;
using plot::XYSeries;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// A value for a table or legend: 6 significant digits.
std::string Number(double v) {
  if (std::isnan(v)) return "—";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  return fmt::format("{:.6g}", v);
}

// ---- Summary tables --------------------------------------------------------------------

std::string JsonScalar(const nlohmann::ordered_json& v) {
  if (v.is_null()) return "—";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return fmt::format("{}", v.get<std::int64_t>());
  if (v.is_number_unsigned()) return fmt::format("{}", v.get<std::uint64_t>());
  if (v.is_number()) return Number(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

bool IsScalar(const nlohmann::ordered_json& v) { return v.is_primitive(); }

// Rows (key, value) of the summary's scalars: nested objects are flattened
// with dotted keys, short arrays of numbers shown inline, arrays of strings
// one per line; "timing" has its own table.
void SummaryRows(const nlohmann::ordered_json& j, const std::string& prefix,
                 std::vector<std::pair<std::string, std::string>>* rows) {
  for (const auto& [key, value] : j.items()) {
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    if (prefix.empty() && key == "timing" && value.is_object()) continue;
    if (IsScalar(value)) {
      rows->emplace_back(name, JsonScalar(value));
    } else if (value.is_object()) {
      SummaryRows(value, name, rows);
    } else if (value.is_array()) {
      if (value.empty()) {
        rows->emplace_back(name, "none");
        continue;
      }
      bool numbers = true, strings = true;
      for (const auto& e : value) {
        numbers = numbers && (e.is_number() || e.is_null());
        strings = strings && e.is_string();
      }
      if (numbers) {
        std::string s = "[";
        for (std::size_t i = 0; i < value.size(); ++i) {
          if (i > 0) s += ", ";
          s += JsonScalar(value[i]);
        }
        rows->emplace_back(name, s + "]");
      } else if (strings) {
        std::string s;
        for (const auto& e : value) s += (s.empty() ? "" : "\n") + e.get<std::string>();
        rows->emplace_back(name, s);
      } else {
        rows->emplace_back(name, fmt::format("{} entries", value.size()));
      }
    }
  }
}

std::string SummaryTable(const nlohmann::ordered_json& summary) {
  std::vector<std::pair<std::string, std::string>> rows;
  SummaryRows(summary, "", &rows);
  std::string html = "<table class=\"metrics\">\n<tr><th>metric</th><th>value</th></tr>\n";
  for (const auto& [k, v] : rows) {
    const bool multiline = v.find('\n') != std::string::npos;
    html += "<tr><td><code>" + XmlEscape(k) + "</code></td><td" +
            (multiline ? std::string(" class=\"text\"") : std::string(" class=\"num\"")) + ">" +
            XmlEscape(v) + "</td></tr>\n";
  }
  return html + "</table>\n";
}

std::string TimingTable(const nlohmann::ordered_json& timing) {
  auto num = [](const nlohmann::ordered_json& task, const char* a, const char* b) -> std::string {
    if (!task.contains(a)) return "—";
    const auto& x = task[a];
    if (b == nullptr) return JsonScalar(x);
    if (!x.is_object() || !x.contains(b)) return "—";
    const auto& v = x[b];
    return v.is_number() ? fmt::format("{:.1f}", v.get<double>()) : JsonScalar(v);
  };
  std::string html =
      "<table class=\"timing\">\n<tr><th>task</th><th>activations</th><th>overruns</th>"
      "<th>skipped</th><th>wake-up latency p99 [µs]</th><th>max [µs]</th>"
      "<th>execution p99 [µs]</th><th>max [µs]</th></tr>\n";
  for (const auto& [name, task] : timing.items()) {
    if (!task.is_object()) continue;
    html += "<tr><td><code>" + XmlEscape(name) + "</code></td>";
    for (const std::string& cell :
         {num(task, "activations", nullptr), num(task, "overruns", nullptr),
          num(task, "skipped", nullptr), num(task, "wake_latency", "p99_us"),
          num(task, "wake_latency", "max_us"), num(task, "execution", "p99_us"),
          num(task, "execution", "max_us")}) {
      html += "<td class=\"num\">" + XmlEscape(cell) + "</td>";
    }
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

// ---- The page --------------------------------------------------------------------------

constexpr const char* kStyle = R"(
:root { color-scheme: light; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       margin: 24px auto; max-width: 1040px; padding: 0 16px; color: #1a1a1a; background: #fff;
       line-height: 1.45; }
h1 { font-size: 1.5em; margin: 0 0 .3em; }
h2 { font-size: 1.15em; margin: 1.6em 0 .5em; border-bottom: 1px solid #ddd; padding-bottom: .2em; }
.meta { color: #444; margin: .2em 0; }
nav { margin: .6em 0 0; font-size: .92em; }
nav a { color: #0b5cad; margin-right: .9em; text-decoration: none; }
figure { margin: 1.1em 0 1.5em; break-inside: avoid; }
figcaption { margin-bottom: .35em; }
figcaption b { font-weight: 600; }
figcaption span { color: #555; }
svg { display: block; max-width: 100%; height: auto; border: 1px solid #ddd; background: #fff; }
.note { color: #8a4b00; font-size: .9em; margin: .25em 0; }
table { border-collapse: collapse; font-size: .88em; margin: .4em 0 1em; }
th, td { padding: 2px 10px; border-bottom: 1px solid #eee; text-align: left; vertical-align: top; }
th { background: #f4f4f4; font-weight: 600; }
td.num { font-variant-numeric: tabular-nums; }
td.text { white-space: pre-wrap; font-size: .95em; }
table.timing td.num { text-align: right; }
code { font-family: ui-monospace, "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: .95em; }
footer { margin-top: 2em; color: #777; font-size: .85em; }
@media print { body { margin: 0; max-width: none; } h2 { break-after: avoid; } }
)";

std::string BaseName(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

struct Figure {
  std::string anchor;   // id of the <figure>
  std::string title;    // caption, bold
  std::string explain;  // caption, what it shows
  Plot plot;
};

std::string FigureHtml(const Figure& fig) {
  std::string html = "<figure id=\"" + fig.anchor + "\">\n<figcaption><b>" + XmlEscape(fig.title) +
                     "</b> <span>" + XmlEscape(fig.explain) + "</span></figcaption>\n";
  if (fig.plot.svg.empty()) {
    html += "<p class=\"note\">Not plotted: " +
            XmlEscape(fig.plot.notes.empty() ? std::string("no data") : [&] {
              std::string s;
              for (const std::string& n : fig.plot.notes) s += (s.empty() ? "" : "; ") + n;
              return s;
            }()) +
            ".</p>\n";
  } else {
    html += fig.plot.svg;
    for (const std::string& n : fig.plot.notes) {
      html += "<p class=\"note\">Left out: " + XmlEscape(n) + ".</p>\n";
    }
  }
  return html + "</figure>\n";
}

bool HasTiming(const nlohmann::ordered_json* summary) {
  return summary != nullptr && summary->contains("timing") && (*summary)["timing"].is_object();
}

// The layout of every plot over time: the log's whole time span.
TimeAxis MakeTimeAxis(const Data& t, int width) {
  TimeAxis axis;
  axis.t = &t.v;
  axis.width = width;
  if (!t.v.empty()) {
    axis.t0 = t.v.front();
    axis.t1 = t.v.back();
    if (!(axis.t1 > axis.t0)) axis.t1 = axis.t0 + 1.0;
  }
  axis.ticks = plot::NiceTicks(axis.t0, axis.t1, (width - axis.left - axis.right) / 95.0);
  return axis;
}

// ---- The sections of the page, in order ------------------------------------------------

std::string HeadHtml(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
         XmlEscape(title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
}

// The title, what the log is and where the summary came from.
std::string HeaderHtml(const std::string& title, const LogTable& log, const std::vector<double>& t,
                       const nlohmann::ordered_json* summary, const ReportOptions& options) {
  const std::size_t rows = log.rows();
  std::string html = "<h1>" + XmlEscape(title) + "</h1>\n";
  std::string meta = fmt::format("Log <code>{}</code>: {} rows, {} columns", XmlEscape(log.path),
                                 rows, log.columns.size());
  if (rows > 0) {
    meta += fmt::format(", t from {} s to {} s", Number(t.front()), Number(t.back()));
    if (rows > 1) {
      std::vector<double> dt;
      dt.reserve(rows - 1);
      for (std::size_t i = 1; i < rows; ++i) dt.push_back(t[i] - t[i - 1]);
      std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
      meta += fmt::format(", period {} ms (median)", Number(dt[dt.size() / 2] * 1e3));
    }
    const int mode = log.Column("mode");
    if (mode >= 0) meta += ", final mode <code>" + XmlEscape(log.Text(rows - 1, mode)) + "</code>";
  }
  html += "<p class=\"meta\">" + meta + ".</p>\n";
  if (summary != nullptr) {
    html +=
        "<p class=\"meta\">Summary <code>" +
        XmlEscape(options.summary_path.empty() ? std::string("(given)") : options.summary_path) +
        "</code>.</p>\n";
  }
  if (rows == 0) html += "<p class=\"note\">The log has no rows: nothing to plot.</p>\n";
  return html;
}

// The figures, one function each. Each reads its columns, plots and frees
// them in turn: a 600 000-row log needs 4.8 MB a column.

Figure PathsFigure(const LogTable& log, int width) {
  Columns c(log, {"x", "y", "x_est", "y_est", "x_ref", "y_ref"});
  const Data x = c.Take("x"), y = c.Take("y");
  const Data xe = c.Take("x_est"), ye = c.Take("y_est");
  const Data xr = c.Take("x_ref"), yr = c.Take("y_ref");
  return {"fig-path", "Paths",
          "x, y: the true pose (simulation), the estimate and the reference; equal scale.",
          plot::PathPlot({{"reference (x_ref, y_ref)", &xr, &yr, plot::kOrange, 3.0,
                           "stroke-opacity=\"0.75\""},
                          {"true (x, y)", &x, &y, plot::kBlack, 1.3, "", true},
                          {"estimate (x_est, y_est)", &xe, &ye, plot::kBlue, 1.1, "", true}},
                         width)};
}

// e_x, e_y and e_h: one pass over the rows for both figures.
std::array<Figure, 2> PoseErrorFigures(const LogTable& log, const TimeAxis& axis) {
  Columns c(log, {"e_x", "e_y", "e_h"});
  const Data ex = c.Take("e_x", 1e3), ey = c.Take("e_y", 1e3);
  const Data eh = c.Take("e_h", kRadToDeg);
  return {
      Figure{"fig-error-xy", "Pose error e_x, e_y",
             "in the robot frame (docs/math.md §2) [mm]; empty while nothing is tracked.",
             plot::TimePlot("plot-error-xy", "pose error e_x, e_y", axis,
                            {{"e_x (along)", &ex, plot::kBlue, 1.3},
                             {"e_y (lateral)", &ey, plot::kVermillion, 1.3}},
                            "error [mm]")},
      Figure{"fig-error-h", "Heading error e_h", "[deg].",
             plot::TimePlot("plot-error-h", "heading error e_h", axis,
                            {{"e_h", &eh, plot::kPurple, 1.3}}, "e_h [deg]", {}, nullptr, 150)}};
}

// `m` is "v" (linear) or "w" (angular): measured, reference and desired.
Figure VelocityFigure(const LogTable& log, const TimeAxis& axis, const std::string& m) {
  const std::string r = m + "_ref", d = m + "_d";
  Columns c(log, {m, r, d});
  const Data measured = c.Take(m), ref = c.Take(r), desired = c.Take(d);
  const bool linear = m == "v";
  return {linear ? "fig-v" : "fig-w", linear ? "Linear velocity" : "Angular velocity",
          linear ? "the reference, the law's desired (after clamps and wheel saturation) and "
                   "the measured (encoders) [m/s]."
                 : "as above [rad/s].",
          plot::TimePlot(linear ? "plot-v" : "plot-w",
                         linear ? "linear velocity" : "angular velocity", axis,
                         {{m + " (measured)", &measured, "#8c8c8c", 1.0},
                          {r, &ref, plot::kOrange, 3.0, "stroke-opacity=\"0.8\""},
                          {d, &desired, plot::kBlue, 1.3}},
                         linear ? "v [m/s]" : "ω [rad/s]")};
}

// θ̂ normalised by its first finite non-zero value, so that all four share one axis.
Figure ThetaFigure(const LogTable& log, const TimeAxis& axis) {
  Columns c(log, {"theta_1", "theta_2", "theta_3", "theta_4"});
  std::array<Data, 4> theta;
  std::vector<Series> theta_series;
  const std::array<const char*, 4> theta_colour = {plot::kBlue, plot::kVermillion, plot::kGreen,
                                                   plot::kPurple};
  for (std::size_t i = 0; i < 4; ++i) {
    Data& d = theta[i];
    d = c.Take(fmt::format("theta_{}", i + 1));
    double first = kNaN, last = kNaN;
    for (double value : d.v) {
      if (std::isfinite(value) && value != 0.0) {
        first = value;
        break;
      }
    }
    for (std::size_t k = d.v.size(); k-- > 0;) {
      if (std::isfinite(d.v[k])) {
        last = d.v[k];
        break;
      }
    }
    if (!d.absent && !d.empty) {
      if (std::isfinite(first)) {
        for (double& value : d.v) value /= first;
      } else {
        d.empty = true;  // all zero: nothing to normalise by
        d.name += " (all zero)";
      }
    }
    theta_series.emplace_back(
        fmt::format("θ̂{} (first {}, final {})", i + 1, Number(first), Number(last)), &d,
        theta_colour[i], 1.3);
  }
  return {"fig-theta", "Adapted parameters θ̂₁…θ̂₄",
          "of the MRAC (docs/math.md §5), each divided by its first value; the legend gives the "
          "first and the final raw values.",
          plot::TimePlot("plot-theta", "adapted parameters", axis, theta_series, "θ̂ / θ̂(start)")};
}

// √p_xx, √p_yy and √p_hh, each with the band of the camera's fused cycles.
std::array<Figure, 2> SigmaFigures(const LogTable& log, const TimeAxis& axis) {
  auto sqrt_scaled = [](double scale) {
    return [scale](double p) { return p >= 0.0 ? std::sqrt(p) * scale : kNaN; };
  };
  Columns c(log, {"p_xx", "p_yy", "p_hh", "vision"});
  const Data sx = c.Take("p_xx", sqrt_scaled(1e3)), sy = c.Take("p_yy", sqrt_scaled(1e3));
  const Data sh = c.Take("p_hh", sqrt_scaled(kRadToDeg));
  const Data vision = c.Take("vision");
  return {
      Figure{
          "fig-sigma-xy", "Estimate's position σ",
          "√p_xx, √p_yy of the EKF [mm]; the band above the plot shades the cycles in "
          "which a camera pose was fused (none: odometry alone).",
          plot::TimePlot("plot-sigma-xy", "position standard deviation", axis,
                         {{"√p_xx", &sx, plot::kBlue, 1.3}, {"√p_yy", &sy, plot::kVermillion, 1.3}},
                         "σ [mm]", {}, &vision)},
      Figure{"fig-sigma-h", "Estimate's heading σ", "√p_hh [deg], camera fusion as above.",
             plot::TimePlot("plot-sigma-h", "heading standard deviation", axis,
                            {{"√p_hh", &sh, plot::kPurple, 1.3}}, "σ_h [deg]", {}, &vision, 150)}};
}

Figure DutyFigure(const LogTable& log, const TimeAxis& axis) {
  Columns c(log, {"duty_l", "duty_r"});
  const Data dl = c.Take("duty_l"), dr = c.Take("duty_r");
  return {
      "fig-duty", "Duties", "of the left and right motor after the clamp [%].",
      plot::TimePlot("plot-duty", "motor duties", axis,
                     {{"duty_l", &dl, plot::kBlue, 1.2}, {"duty_r", &dr, plot::kVermillion, 1.2}},
                     "duty [%]")};
}

Figure ModeFigure(const LogTable& log, const TimeAxis& axis) {
  return {"fig-mode", "Mode", "the motion mode of every cycle.", plot::ModeBand(log, axis)};
}

// Every figure of the page, in the order of docs/report.md; none without rows.
std::vector<Figure> Figures(const LogTable& log, const TimeAxis& axis, int width) {
  std::vector<Figure> figures;
  if (log.rows() == 0) return figures;
  figures.push_back(PathsFigure(log, width));
  for (Figure& f : PoseErrorFigures(log, axis)) figures.push_back(std::move(f));
  figures.push_back(VelocityFigure(log, axis, "v"));
  figures.push_back(VelocityFigure(log, axis, "w"));
  figures.push_back(ThetaFigure(log, axis));
  for (Figure& f : SigmaFigures(log, axis)) figures.push_back(std::move(f));
  figures.push_back(DutyFigure(log, axis));
  figures.push_back(ModeFigure(log, axis));
  return figures;
}

// Links to the summary, the timing and each figure.
std::string ContentsHtml(const nlohmann::ordered_json* summary,
                         const std::vector<Figure>& figures) {
  std::string html = "<nav>";
  if (summary != nullptr) html += "<a href=\"#summary\">Summary</a>";
  if (HasTiming(summary)) html += "<a href=\"#timing\">Timing</a>";
  for (const Figure& f : figures) {
    html += "<a href=\"#" + f.anchor + "\">" + XmlEscape(f.title) + "</a>";
  }
  return html + "</nav>\n";
}

std::string PlotsHtml(const std::vector<Figure>& figures) {
  if (figures.empty()) return {};
  std::string html = "<h2 id=\"plots\">Plots</h2>\n";
  for (const Figure& f : figures) html += FigureHtml(f);
  return html;
}

// The per-task table of a `diffctl run` summary; nothing without one.
std::string TimingHtml(const nlohmann::ordered_json* summary) {
  if (!HasTiming(summary)) return {};
  return "<h2 id=\"timing\">Timing per task</h2>\n"
         "<p class=\"meta\">Of the real-time run: wake-up latency is how late a task woke "
         "after its release time, execution how long one activation ran.</p>\n" +
         TimingTable((*summary)["timing"]);
}

std::string SummaryHtml(const nlohmann::ordered_json* summary) {
  if (summary == nullptr) return {};
  return "<h2 id=\"summary\">Summary</h2>\n" +
         (summary->is_object() ? SummaryTable(*summary)
                               : "<p class=\"note\">The summary is not a JSON object.</p>\n");
}

std::string FooterHtml() {
  return "<footer>diffctl " DIFFCTL_VERSION
         " report; plots decimated per pixel column "
         "(first, min, max and last sample), paths to under a pixel.</footer>\n</body>\n</html>\n";
}

}  // namespace

std::string RenderReport(const LogTable& log, const nlohmann::ordered_json* summary,
                         const ReportOptions& options) {
  const int width = std::max(options.width, 400);
  const std::string title =
      options.title.empty() ? "diffctl report: " + BaseName(log.path) : options.title;
  Columns time_column(log, {"t"});
  const Data t = time_column.Take("t");
  const TimeAxis axis = MakeTimeAxis(t, width);  // shared by every plot over time

  std::string html;
  html.reserve(1 << 20);
  html += HeadHtml(title);
  html += HeaderHtml(title, log, t.v, summary, options);
  const std::vector<Figure> figures = Figures(log, axis, width);
  html += ContentsHtml(summary, figures);
  html += PlotsHtml(figures);
  html += TimingHtml(summary);
  html += SummaryHtml(summary);
  html += FooterHtml();
  return html;
}

}  // namespace diffctl
