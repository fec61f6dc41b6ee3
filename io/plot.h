// The report's plots (docs/report.md): axes with 1-2-5 ticks, legends, the
// decimation of long series to the plot's pixel columns, the log's columns as
// plottable data, and the three kinds of plot drawn with io/svg.h: values over
// time, categories (the mode) over time, and paths in the plane.
#pragma once

#include <cmath>
#include <deque>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/log_reader.h"
#include "io/svg.h"

namespace diffctl::plot {

// ---- Axes ------------------------------------------------------------------------------

/// A plot area in the SVG and the data range it shows.
struct Frame {
  double left = 0, top = 0, width = 1, height = 1;  // the plot area [px]
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;            // its data range
  /// The SVG x of the data x [px].
  double X(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  /// The SVG y of the data y [px]: up in the data is up on the page.
  double Y(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }
};

/// Tick values along an axis and their spacing.
struct Ticks {
  std::vector<double> values;
  double step = 1.0;
};

/// Ticks at 1, 2, 5 × 10^k within [lo, hi], about `target` of them; none when
/// the range is empty or not finite.
Ticks NiceTicks(double lo, double hi, double target);

/// The label of tick `v` with as many decimals as `step` needs and a real
/// minus sign (U+2212).
std::string TickLabel(double v, double step);

/// A range that contains [lo, hi] with a 5 % margin, ±10 % (±1 at 0) around a
/// constant, and [0, 1] when lo > hi (no data) or either is NaN.
std::pair<double, double> Padded(double lo, double hi);

/// The grid, the zero line, the frame, the tick marks and labels and the axis
/// labels of `f`; `x_labels` false leaves out the x ticks' labels and the x label.
void DrawGridAndAxes(Svg* svg, const Frame& f, const Ticks& xt, const Ticks& yt,
                     std::string_view xlabel, std::string_view ylabel, bool x_labels = true);

// ---- Legends ---------------------------------------------------------------------------

/// One entry of a legend: a line swatch (or a filled box) and its label.
struct LegendItem {
  LegendItem(std::string label_, std::string color_, double width_ = 2.0, bool box_ = false,
             std::string extra_ = {})
      : label(std::move(label_)),
        color(std::move(color_)),
        width(width_),
        box(box_),
        extra(std::move(extra_)) {}
  std::string label;
  std::string color;
  double width;       // line width of the swatch [px]
  bool box;           // a filled box instead of a line
  std::string extra;  // attributes of the swatch line (e.g. an opacity)
};

/// Where a legend's items go: left to right, wrapping to a new line of 17 px.
struct LegendLayout {
  std::vector<std::pair<double, double>> pos;  // of each item's swatch (x, baseline y) [px]
  double height = 0;                           // [px], 0 without items
};

/// The layout of `items` between `left` and `right` from `top` [px].
LegendLayout LayoutLegend(const std::vector<LegendItem>& items, double left, double right,
                          double top);

/// Draws `items` where `l` (their LayoutLegend) puts them.
void DrawLegend(Svg* svg, const std::vector<LegendItem>& items, const LegendLayout& l);

// ---- Decimation ------------------------------------------------------------------------

/// The SVG path of y(t) within the frame: per pixel column its first, min,
/// max and last sample in time order, so a one-cycle spike stays visible. A
/// NaN breaks the line unless it falls within one pixel column between finite
/// samples; a lone point becomes a dot ("h0").
std::string DecimatedPath(const std::vector<double>& t, const std::vector<double>& y,
                          const Frame& f);

/// The SVG path of (x, y) points: a point is kept when it is at least `tol` px
/// from the last kept one, and so is the last point before a gap or the end;
/// NaN breaks the line. `points` receives the number of points written.
std::string SimplifiedXYPath(const std::vector<double>& x, const std::vector<double>& y,
                             const Frame& f, double tol, std::size_t* points);

// ---- Data ------------------------------------------------------------------------------

/// One column of the log, transformed, with why it cannot be plotted.
struct Data {
  std::string name;
  std::vector<double> v;  // one value a row, NaN where there is none
  bool absent = false;    // not a column of the log
  bool empty = true;      // no finite value
  /// Why it is not plotted: "<name>: absent from the log" or "<name>: no values".
  std::string Why() const { return name + (absent ? ": absent from the log" : ": no values"); }
};

/// The columns a report needs, read in one pass over the rows (the rows are
/// separate blocks: one pass per column would read the whole table each time).
class Columns {
 public:
  /// Reads the columns `names` of `log` (those it has).
  Columns(const LogTable& log, std::initializer_list<std::string_view> names);

  /// The column `name` (one of the constructor's), `transform` applied to each
  /// finite value (a non-finite result is NaN); taken once, absent otherwise.
  template <class F>
  Data Take(std::string_view name, F transform) {
    for (Data& d : data_) {
      if (d.name != name) continue;
      Data out = std::move(d);
      for (double& v : out.v) {
        v = std::isfinite(v) ? transform(v) : std::numeric_limits<double>::quiet_NaN();
        if (std::isfinite(v)) out.empty = false;
      }
      return out;
    }
    Data missing;
    missing.name = std::string(name);
    missing.absent = true;
    return missing;
  }
  /// The column `name` times `scale`.
  Data Take(std::string_view name, double scale = 1.0) {
    return Take(name, [scale](double v) { return v * scale; });
  }

 private:
  std::deque<Data> data_;  // stable addresses
};

// ---- Plots -----------------------------------------------------------------------------

// Okabe–Ito colours (distinguishable with the common colour blindnesses).
inline constexpr const char* kBlack = "#222222";
inline constexpr const char* kOrange = "#E69F00";
inline constexpr const char* kSky = "#56B4E9";
inline constexpr const char* kGreen = "#009E73";
inline constexpr const char* kBlue = "#0072B2";
inline constexpr const char* kVermillion = "#D55E00";
inline constexpr const char* kPurple = "#CC79A7";

/// One line of a plot over time.
struct Series {
  Series(std::string label_, const Data* data_, std::string color_, double width_ = 1.3,
         std::string extra_ = {})
      : label(std::move(label_)),
        data(data_),
        color(std::move(color_)),
        width(width_),
        extra(std::move(extra_)) {}
  std::string label;
  const Data* data;  // not owned
  std::string color;
  double width;       // [px]
  std::string extra;  // attributes of the path (e.g. an opacity)
};

/// The layout shared by every plot over time, so their time axes line up.
struct TimeAxis {
  const std::vector<double>* t = nullptr;  // the log's time of each row [s], not owned
  double t0 = 0, t1 = 1;                   // the span shown [s]
  int width = 1000;                        // of the whole plot [px]
  double left = 74, right = 18;            // margins around the plot area [px]
  Ticks ticks;
};

/// A band of shaded 1-px columns at `y`, `h` px high, above the plot: the
/// share of each column's time in which `flag` is 1 (vision fused).
void DrawFlagStrip(Svg* svg, const TimeAxis& axis, const Frame& f, const std::vector<double>& flag,
                   double y, double h, std::string_view color);

/// A drawn plot and what was left out of it.
struct Plot {
  std::string svg;                 // empty when skipped
  std::vector<std::string> notes;  // one per series (or column) left out
};

/// A plot of `series` over time, `area_height` [px] high, with the flag strip
/// of `strip` when given; series without values are left out with a note; the
/// whole plot when none has values.
Plot TimePlot(std::string_view id, std::string_view label, const TimeAxis& axis,
              std::vector<Series> series, std::string_view ylabel,
              const std::vector<LegendItem>& legend_extra = {}, const Data* strip = nullptr,
              double area_height = 190);

/// The log's `mode` column over time as coloured bands with a legend of the
/// modes that occur; runs narrower than a pixel are merged.
Plot ModeBand(const LogTable& log, const TimeAxis& axis);

/// One path in the plane.
struct XYSeries {
  XYSeries(std::string label_, const Data* x_, const Data* y_, std::string color_, double width_,
           std::string extra_ = {}, bool mark_ = false)
      : label(std::move(label_)),
        x(x_),
        y(y_),
        color(std::move(color_)),
        width(width_),
        extra(std::move(extra_)),
        mark(mark_) {}
  std::string label;
  const Data* x;  // not owned
  const Data* y;  // not owned
  std::string color;
  double width;       // [px]
  std::string extra;  // attributes of the path (e.g. an opacity)
  bool mark;          // mark its start and end (the first such series shown)
};

/// The paths in the plane, `width` [px] wide, equal scale on x and y with one
/// grid step; at most about 12 000 points a path.
Plot PathPlot(const std::vector<XYSeries>& all, int width);

}  // namespace diffctl::plot
