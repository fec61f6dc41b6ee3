#include "io/report.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <deque>
#include <initializer_list>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include <fmt/format.h>

namespace diffctl {

std::string XmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default:
        // Control characters other than tab and newline are not allowed in XML.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          out += "\xEF\xBF\xBD";  // U+FFFD
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string CompanionSummaryPath(const std::string& log_path) {
  const std::size_t dot = log_path.rfind('.');
  const std::size_t slash = log_path.rfind('/');
  const bool has_extension = dot != std::string::npos && dot > 0 &&
                             (slash == std::string::npos || dot > slash + 1);
  return (has_extension ? log_path.substr(0, dot) : log_path) + ".json";
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// ---- Numbers ---------------------------------------------------------------------------

// A coordinate in the SVG: one decimal, no trailing ".0", no "-0".
void AppendCoord(std::string* out, double v) {
  if (!std::isfinite(v)) v = 0.0;
  long long tenths = std::llround(v * 10.0);
  if (tenths < 0) {
    out->push_back('-');
    tenths = -tenths;
  }
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, tenths / 10);
  out->append(buf, r.ptr);
  if (tenths % 10 != 0) {
    out->push_back('.');
    out->push_back(static_cast<char>('0' + tenths % 10));
  }
}

std::string Coord(double v) {
  std::string s;
  AppendCoord(&s, v);
  return s;
}

// A value for a table or legend: 6 significant digits.
std::string Number(double v) {
  if (std::isnan(v)) return "—";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  return fmt::format("{:.6g}", v);
}

// ---- The SVG writer --------------------------------------------------------------------

// A minimal SVG document. Text goes through XmlEscape; `extra` attributes are
// the report's own (never data).
class Svg {
 public:
  Svg(double width, double height, std::string_view id, std::string_view label) {
    out_ = fmt::format(
        R"(<svg xmlns="http://www.w3.org/2000/svg" id="{}" viewBox="0 0 {} {}" width="{}" )"
        R"(height="{}" role="img" aria-label="{}" font-family="DejaVu Sans, Helvetica, Arial, )"
        R"(sans-serif" font-size="12">)",
        XmlEscape(id), Coord(width), Coord(height), Coord(width), Coord(height),
        XmlEscape(label));
    out_ += "\n";
    Rect(0, 0, width, height, "#ffffff");
  }

  void Rect(double x, double y, double w, double h, std::string_view fill,
            std::string_view extra = {}) {
    out_ += "<rect x=\"" + Coord(x) + "\" y=\"" + Coord(y) + "\" width=\"" + Coord(w) +
            "\" height=\"" + Coord(h) + "\" fill=\"" + std::string(fill) + "\"";
    if (!extra.empty()) out_ += " " + std::string(extra);
    out_ += "/>\n";
  }
  void Line(double x1, double y1, double x2, double y2, std::string_view stroke, double width,
            std::string_view extra = {}) {
    out_ += "<line x1=\"" + Coord(x1) + "\" y1=\"" + Coord(y1) + "\" x2=\"" + Coord(x2) +
            "\" y2=\"" + Coord(y2) + "\" stroke=\"" + std::string(stroke) + "\" stroke-width=\"" +
            fmt::format("{:g}", width) + "\"";
    if (!extra.empty()) out_ += " " + std::string(extra);
    out_ += "/>\n";
  }
  void Text(double x, double y, std::string_view text, std::string_view anchor = "start",
            std::string_view extra = {}) {
    out_ += "<text x=\"" + Coord(x) + "\" y=\"" + Coord(y) + "\"";
    if (anchor != "start") out_ += " text-anchor=\"" + std::string(anchor) + "\"";
    if (!extra.empty()) out_ += " " + std::string(extra);
    out_ += ">" + XmlEscape(text) + "</text>\n";
  }
  void Path(const std::string& d, std::string_view stroke, double width,
            std::string_view extra = {}) {
    if (d.empty()) return;
    out_ += "<path fill=\"none\" stroke=\"" + std::string(stroke) + "\" stroke-width=\"" +
            fmt::format("{:g}", width) +
            "\" stroke-linejoin=\"round\" stroke-linecap=\"round\"";
    if (!extra.empty()) out_ += " " + std::string(extra);
    out_ += " d=\"" + d + "\"/>\n";
  }
  void Circle(double x, double y, double r, std::string_view fill, std::string_view stroke) {
    out_ += "<circle cx=\"" + Coord(x) + "\" cy=\"" + Coord(y) + "\" r=\"" + Coord(r) +
            "\" fill=\"" + std::string(fill) + "\" stroke=\"" + std::string(stroke) +
            "\" stroke-width=\"1.5\"/>\n";
  }
  std::string Finish() && {
    out_ += "</svg>\n";
    return std::move(out_);
  }

 private:
  std::string out_;
};

// ---- Axes ------------------------------------------------------------------------------

struct Frame {
  double left = 0, top = 0, width = 1, height = 1;  // the plot area [px]
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;            // its data range
  double X(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double Y(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }
};

struct Ticks {
  std::vector<double> values;
  double step = 1.0;
};

// Ticks at 1, 2, 5 × 10^k within [lo, hi], about `target` of them.
Ticks NiceTicks(double lo, double hi, double target) {
  Ticks t;
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return t;
  const double raw = span / std::max(target, 1.0);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / magnitude;
  t.step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * magnitude;
  const double first = std::ceil(lo / t.step - 1e-9);
  for (int i = 0; i < 100; ++i) {
    double v = (first + i) * t.step;
    if (v > hi + t.step * 1e-9) break;
    if (std::abs(v) < t.step * 1e-9) v = 0.0;
    t.values.push_back(v);
  }
  return t;
}

std::string TickLabel(double v, double step) {
  if (v == 0.0) return "0";
  if (std::abs(v) >= 1e6 || step < 1e-4) return fmt::format("{:g}", v);
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::string s = fmt::format("{:.{}f}", v, decimals);
  if (s.front() == '-') s.replace(0, 1, "−");  // U+2212: a real minus sign
  return s;
}

// A range that contains [lo, hi] with a margin (5 %), or around a constant.
std::pair<double, double> Padded(double lo, double hi) {
  if (!(lo <= hi)) return {0.0, 1.0};
  if (hi - lo <= std::abs(hi) * 1e-12 + 1e-300) {
    const double pad = lo != 0.0 ? std::abs(lo) * 0.1 : 1.0;
    return {lo - pad, hi + pad};
  }
  const double pad = (hi - lo) * 0.05;
  return {lo - pad, hi + pad};
}

void DrawGridAndAxes(Svg* svg, const Frame& f, const Ticks& xt, const Ticks& yt,
                     std::string_view xlabel, std::string_view ylabel, bool x_labels = true) {
  for (double x : xt.values) svg->Line(f.X(x), f.top, f.X(x), f.top + f.height, "#e6e6e6", 1);
  for (double y : yt.values) svg->Line(f.left, f.Y(y), f.left + f.width, f.Y(y), "#e6e6e6", 1);
  if (f.y0 < 0.0 && f.y1 > 0.0) svg->Line(f.left, f.Y(0), f.left + f.width, f.Y(0), "#9a9a9a", 1);
  svg->Rect(f.left, f.top, f.width, f.height, "none", "stroke=\"#7a7a7a\" stroke-width=\"1\"");
  const double bottom = f.top + f.height;
  if (x_labels) {
    for (double x : xt.values) {
      svg->Line(f.X(x), bottom, f.X(x), bottom + 4, "#7a7a7a", 1);
      svg->Text(f.X(x), bottom + 16, TickLabel(x, xt.step), "middle", "fill=\"#333\"");
    }
    svg->Text(f.left + f.width / 2, bottom + 33, xlabel, "middle", "fill=\"#222\"");
  }
  for (double y : yt.values) {
    svg->Line(f.left - 4, f.Y(y), f.left, f.Y(y), "#7a7a7a", 1);
    svg->Text(f.left - 7, f.Y(y) + 4, TickLabel(y, yt.step), "end", "fill=\"#333\"");
  }
  if (!ylabel.empty()) {
    const double cx = 15, cy = f.top + f.height / 2;
    svg->Text(cx, cy, ylabel, "middle",
              fmt::format("fill=\"#222\" transform=\"rotate(-90 {} {})\"", Coord(cx), Coord(cy)));
  }
}

// ---- Legends ---------------------------------------------------------------------------

struct LegendItem {
  LegendItem(std::string label_, std::string color_, double width_ = 2.0, bool box_ = false,
             std::string extra_ = {})
      : label(std::move(label_)), color(std::move(color_)), width(width_), box(box_),
        extra(std::move(extra_)) {}
  std::string label;
  std::string color;
  double width;       // line width of the swatch
  bool box;           // a filled box instead of a line
  std::string extra;  // attributes of the swatch line (e.g. an opacity)
};

// Rough width of text in the 12 px sans-serif font (no layout engine here).
double TextWidth(std::string_view s) {
  double w = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if ((c & 0xC0) == 0x80) continue;  // UTF-8 continuation
    if (c == 0xCC && i + 1 < s.size()) continue;  // combining marks (U+0300..): no width
    w += (c == 'i' || c == 'l' || c == '.' || c == ',' || c == ' ' || c == '(' || c == ')')
             ? 3.6
             : 7.0;
  }
  return w;
}

struct LegendLayout {
  std::vector<std::pair<double, double>> pos;  // of each item's swatch (x, baseline y)
  double height = 0;
};

LegendLayout LayoutLegend(const std::vector<LegendItem>& items, double left, double right,
                          double top) {
  LegendLayout l;
  double x = left, y = top + 13;
  for (const LegendItem& it : items) {
    const double w = 26 + TextWidth(it.label) + 16;
    if (x > left && x + w > right) {
      x = left;
      y += 17;
    }
    l.pos.emplace_back(x, y);
    x += w;
  }
  l.height = items.empty() ? 0 : y - top + 8;
  return l;
}

void DrawLegend(Svg* svg, const std::vector<LegendItem>& items, const LegendLayout& l) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto [x, y] = l.pos[i];
    const LegendItem& it = items[i];
    if (it.box) {
      svg->Rect(x, y - 9, 20, 10, it.color, "stroke=\"#666\" stroke-width=\"0.5\"");
    } else {
      svg->Line(x, y - 4, x + 20, y - 4, it.color, it.width, it.extra);
    }
    svg->Text(x + 26, y, it.label, "start", "fill=\"#222\"");
  }
}

// ---- Decimation ------------------------------------------------------------------------

// The SVG path of y(t) within the frame: per pixel column its first, min,
// max and last sample in time order, so a one-cycle spike stays visible. A
// NaN breaks the line unless it falls within one pixel column between finite
// samples; a lone point becomes a dot.
std::string DecimatedPath(const std::vector<double>& t, const std::vector<double>& y,
                          const Frame& f) {
  std::string d;
  struct Bucket {
    long col = std::numeric_limits<long>::min();
    std::size_t first = 0, last = 0, lo = 0, hi = 0;
    bool break_before = false;
  } b;
  bool pen = false, gap = false, any = false;
  int subpath_points = 0;
  auto point = [&](std::size_t i, bool move) {
    if (move) {
      if (subpath_points == 1) d += "h0";
      d += 'M';
      subpath_points = 0;
    } else {
      d += 'L';
    }
    AppendCoord(&d, f.X(t[i]));
    d += ' ';
    AppendCoord(&d, f.Y(y[i]));
    ++subpath_points;
  };
  auto flush = [&] {
    if (!any) return;
    std::array<std::size_t, 4> idx{b.first, b.lo, b.hi, b.last};
    std::sort(idx.begin(), idx.end());
    const auto stop = std::unique(idx.begin(), idx.end());
    bool move = !pen || b.break_before;
    for (auto it = idx.begin(); it != stop; ++it) {
      point(*it, move);
      move = false;
    }
    pen = true;
  };
  for (std::size_t i = 0; i < y.size() && i < t.size(); ++i) {
    const double v = y[i];
    if (!std::isfinite(v) || !std::isfinite(t[i])) {
      gap = true;
      continue;
    }
    const long col = static_cast<long>(std::floor(f.X(t[i])));
    if (!any || col != b.col) {
      flush();
      b = Bucket{col, i, i, i, i, gap};
      any = true;
    } else {
      b.last = i;
      if (v < y[b.lo]) b.lo = i;
      if (v > y[b.hi]) b.hi = i;
    }
    gap = false;
  }
  flush();
  if (subpath_points == 1) d += "h0";
  return d;
}

// The SVG path of (x, y) points: a point is kept when it is at least `tol` px
// from the last kept one; NaN breaks the line.
std::string SimplifiedXYPath(const std::vector<double>& x, const std::vector<double>& y,
                             const Frame& f, double tol, std::size_t* points) {
  std::string d;
  *points = 0;
  bool pen = false;
  double lx = 0, ly = 0;
  std::size_t last_i = 0;
  bool last_kept = true;
  int subpath_points = 0;
  auto emit = [&](double px, double py, bool move) {
    if (move && subpath_points == 1) d += "h0";
    if (move) subpath_points = 0;
    d += move ? 'M' : 'L';
    AppendCoord(&d, px);
    d += ' ';
    AppendCoord(&d, py);
    ++subpath_points;
    ++*points;
  };
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      if (pen && !last_kept) emit(f.X(x[last_i]), f.Y(y[last_i]), false);
      pen = false;
      last_kept = true;
      continue;
    }
    const double px = f.X(x[i]), py = f.Y(y[i]);
    if (!pen) {
      emit(px, py, true);
      pen = true;
      lx = px;
      ly = py;
      last_kept = true;
    } else if ((px - lx) * (px - lx) + (py - ly) * (py - ly) >= tol * tol) {
      emit(px, py, false);
      lx = px;
      ly = py;
      last_kept = true;
    } else {
      last_kept = false;
    }
    last_i = i;
  }
  if (pen && !last_kept) emit(f.X(x[last_i]), f.Y(y[last_i]), false);
  if (subpath_points == 1) d += "h0";
  return d;
}

// ---- Data ------------------------------------------------------------------------------

// One column of the log, transformed, with why it cannot be plotted.
struct Data {
  std::string name;
  std::vector<double> v;
  bool absent = false;
  bool empty = true;  // no finite value
  std::string Why() const { return name + (absent ? ": absent from the log" : ": no values"); }
};

// The columns a report needs, read in one pass over the rows (the rows are
// separate blocks: one pass per column would read the whole table each time).
class Columns {
 public:
  Columns(const LogTable& log, std::initializer_list<std::string_view> names) {
    std::vector<std::size_t> cols;
    for (std::string_view name : names) {
      Data& d = data_.emplace_back();
      d.name = std::string(name);
      const int col = log.Column(name);
      d.absent = col < 0;
      if (d.absent) continue;
      cols.push_back(static_cast<std::size_t>(col));
    }
    std::vector<double*> outs;
    for (Data& d : data_) {
      if (d.absent) continue;
      d.v.resize(log.rows());
      outs.push_back(d.v.data());
    }
    const std::size_t n = cols.size();
    for (std::size_t r = 0; r < log.rows(); ++r) {
      const double* row = log.values[r].data();
      for (std::size_t k = 0; k < n; ++k) outs[k][r] = row[cols[k]];
    }
  }

  /// The column `name` (one of the constructor's), transformed; taken once.
  template <class F>
  Data Take(std::string_view name, F transform) {
    for (Data& d : data_) {
      if (d.name != name) continue;
      Data out = std::move(d);
      for (double& v : out.v) {
        v = std::isfinite(v) ? transform(v) : kNaN;
        if (std::isfinite(v)) out.empty = false;
      }
      return out;
    }
    Data missing;
    missing.name = std::string(name);
    missing.absent = true;
    return missing;
  }
  Data Take(std::string_view name, double scale = 1.0) {
    return Take(name, [scale](double v) { return v * scale; });
  }

 private:
  std::deque<Data> data_;  // stable addresses
};

// Okabe–Ito colours (distinguishable with the common colour blindnesses).
constexpr const char* kBlack = "#222222";
constexpr const char* kOrange = "#E69F00";
constexpr const char* kSky = "#56B4E9";
constexpr const char* kGreen = "#009E73";
constexpr const char* kBlue = "#0072B2";
constexpr const char* kVermillion = "#D55E00";
constexpr const char* kPurple = "#CC79A7";

struct Series {
  Series(std::string label_, const Data* data_, std::string color_, double width_ = 1.3,
         std::string extra_ = {})
      : label(std::move(label_)), data(data_), color(std::move(color_)), width(width_),
        extra(std::move(extra_)) {}
  std::string label;
  const Data* data;
  std::string color;
  double width;
  std::string extra;  // attributes of the path (e.g. an opacity)
};

// The layout shared by every plot over time, so their time axes line up.
struct TimeAxis {
  const std::vector<double>* t = nullptr;
  double t0 = 0, t1 = 1;
  int width = 1000;
  double left = 74, right = 18;
  Ticks ticks;
};

// A band of shaded 1-px columns above the plot: the fraction of each column's
// time in which `flag` is 1 (vision fused).
void DrawFlagStrip(Svg* svg, const TimeAxis& axis, const Frame& f, const std::vector<double>& flag,
                   double y, double h, std::string_view color) {
  const std::vector<double>& t = *axis.t;
  const std::size_t n = std::min(t.size(), flag.size());
  const std::size_t cols = static_cast<std::size_t>(std::ceil(f.width)) + 1;
  std::vector<double> on(cols, 0.0), total(cols, 0.0);
  double typical_dt = n > 1 ? (t[n - 1] - t[0]) / static_cast<double>(n - 1) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(flag[i])) continue;
    const double ta = t[i];
    const double tb = i + 1 < n ? t[i + 1] : t[i] + typical_dt;
    double a = f.X(ta) - f.left, b = f.X(tb) - f.left;
    a = std::clamp(a, 0.0, static_cast<double>(cols) - 1e-9);
    b = std::clamp(b, 0.0, static_cast<double>(cols) - 1e-9);
    if (b <= a) b = std::min(a + 1e-6, static_cast<double>(cols) - 1e-9);
    for (std::size_t c = static_cast<std::size_t>(a); c <= static_cast<std::size_t>(b); ++c) {
      const double w = std::min(b, c + 1.0) - std::max(a, static_cast<double>(c));
      if (w <= 0) continue;
      total[c] += w;
      if (flag[i] >= 0.5) on[c] += w;
    }
  }
  std::size_t c = 0;
  while (c < cols) {
    // Opacity 0.3 + 0.7 × share in steps of 0.1: any fusion stays visible.
    auto shade = [&](std::size_t k) {
      return total[k] > 0 && on[k] > 0 ? std::round((0.3 + 0.7 * on[k] / total[k]) * 10.0) / 10.0
                                       : 0.0;
    };
    const double q = shade(c);
    std::size_t e = c + 1;
    while (e < cols && shade(e) == q) ++e;
    if (q > 0) {
      const double x0 = f.left + static_cast<double>(c);
      const double x1 = std::min(f.left + static_cast<double>(e), f.left + f.width);
      if (x1 > x0) {
        svg->Rect(x0, y, x1 - x0, h, std::string(color),
                  q < 1.0 ? fmt::format("fill-opacity=\"{:g}\"", q) : std::string());
      }
    }
    c = e;
  }
}

struct Plot {
  std::string svg;            // empty when skipped
  std::vector<std::string> notes;
};

// A plot of series over time; series without values are left out with a
// note; the whole plot when none has values.
Plot TimePlot(std::string_view id, std::string_view label, const TimeAxis& axis,
              std::vector<Series> series, std::string_view ylabel,
              const std::vector<LegendItem>& legend_extra = {}, const Data* strip = nullptr,
              double area_height = 190) {
  Plot p;
  std::vector<Series> shown;
  for (const Series& s : series) {
    if (s.data == nullptr || s.data->absent || s.data->empty) {
      p.notes.push_back(s.data != nullptr ? s.data->Why() : s.label + ": absent");
    } else {
      shown.push_back(s);
    }
  }
  if (shown.empty()) return p;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Series& s : shown) {
    for (double v : s.data->v) {
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  const auto [y0, y1] = Padded(lo, hi);
  std::vector<LegendItem> items;
  for (const Series& s : shown) items.emplace_back(s.label, s.color, std::max(2.0, s.width), false, s.extra);
  const bool with_strip = strip != nullptr && !strip->absent && !strip->empty;
  if (with_strip) items.emplace_back("vision fused (shade: share of cycles)", kGreen, 0, true);
  if (strip != nullptr && !with_strip) p.notes.push_back(strip->Why());
  for (const LegendItem& e : legend_extra) items.push_back(e);
  const double w = axis.width;
  const LegendLayout legend = LayoutLegend(items, axis.left, w - axis.right, 4);
  const double strip_h = with_strip ? 12 : 0;
  Frame f;
  f.left = axis.left;
  f.top = 4 + legend.height + strip_h + 4;
  f.width = w - axis.left - axis.right;
  f.height = area_height;
  f.x0 = axis.t0;
  f.x1 = axis.t1;
  f.y0 = y0;
  f.y1 = y1;
  const double height = f.top + f.height + 42;
  Svg svg(w, height, id, label);
  DrawLegend(&svg, items, legend);
  const Ticks yt = NiceTicks(y0, y1, f.height / 38);
  DrawGridAndAxes(&svg, f, axis.ticks, yt, "t [s]", ylabel);
  if (with_strip) DrawFlagStrip(&svg, axis, f, strip->v, f.top - strip_h - 1, 9, kGreen);
  for (const Series& s : shown) {
    svg.Path(DecimatedPath(*axis.t, s.data->v, f), s.color, s.width, s.extra);
  }
  p.svg = std::move(svg).Finish();
  return p;
}

// The mode over time as coloured bands.
Plot ModeBand(const LogTable& log, const TimeAxis& axis) {
  Plot p;
  const int col = log.Column("mode");
  if (col < 0) {
    p.notes.push_back("mode: absent from the log");
    return p;
  }
  const std::vector<double>& t = *axis.t;
  struct Run {
    std::string_view mode;
    double t0, t1;
  };
  std::vector<Run> runs;
  for (std::size_t r = 0; r < log.rows(); ++r) {
    const std::string_view m = log.Text(r, col);
    if (runs.empty() || runs.back().mode != m) {
      if (!runs.empty()) runs.back().t1 = t[r];
      runs.push_back({m, t[r], t[r]});
    }
  }
  if (!runs.empty()) runs.back().t1 = std::max(t.back(), axis.t1);
  bool any = false;
  for (const Run& r : runs) any = any || !r.mode.empty();
  if (!any) {
    p.notes.push_back("mode: no values");
    return p;
  }
  static const std::map<std::string_view, const char*> kColours = {
      {"idle", "#c8c8c8"},       {"halted", kVermillion}, {"velocity", kSky},
      {"angular_velocity", kPurple}, {"point", kGreen},   {"trajectory", kOrange},
      {"path", kBlue},           {"hold", "#999933"}};
  static const std::array<const char*, 6> kSpare = {"#882255", "#44AA99", "#DDCC77",
                                                    "#117733", "#332288", "#AA4499"};
  std::vector<std::string_view> order;  // modes in order of appearance
  for (const Run& r : runs) {
    if (std::find(order.begin(), order.end(), r.mode) == order.end()) order.push_back(r.mode);
  }
  auto colour = [&](std::string_view m) -> std::string {
    if (m.empty()) return "#ffffff";
    const auto it = kColours.find(m);
    if (it != kColours.end()) return it->second;
    std::size_t k = 0;
    for (std::string_view o : order) {
      if (o == m) break;
      if (!kColours.contains(o) && !o.empty()) ++k;
    }
    return kSpare[k % kSpare.size()];
  };
  std::vector<LegendItem> items;
  for (std::string_view m : order) {
    items.emplace_back(m.empty() ? std::string("(empty)") : std::string(m), colour(m), 0, true);
  }
  const double w = axis.width;
  const LegendLayout legend = LayoutLegend(items, axis.left, w - axis.right, 4);
  Frame f;
  f.left = axis.left;
  f.top = 4 + legend.height + 4;
  f.width = w - axis.left - axis.right;
  f.height = 26;
  f.x0 = axis.t0;
  f.x1 = axis.t1;
  const double height = f.top + f.height + 42;
  Svg svg(w, height, "plot-mode", "mode over time");
  DrawLegend(&svg, items, legend);
  // Runs narrower than a pixel are merged into the pixel column's first mode
  // when there are more runs than pixels.
  if (runs.size() > static_cast<std::size_t>(f.width)) {
    std::vector<Run> merged;
    for (const Run& r : runs) {
      const long c0 = static_cast<long>(std::floor(f.X(r.t0)));
      if (!merged.empty() && static_cast<long>(std::floor(f.X(merged.back().t1))) == c0 &&
          std::floor(f.X(r.t1)) == c0) {
        merged.back().t1 = r.t1;  // inside the same pixel: keep the first mode
        continue;
      }
      if (!merged.empty() && merged.back().mode == r.mode) {
        merged.back().t1 = r.t1;
        continue;
      }
      merged.push_back(r);
    }
    runs = std::move(merged);
    p.notes.push_back("mode: it changed more often than once a pixel; narrow runs are merged");
  }
  DrawGridAndAxes(&svg, f, axis.ticks, Ticks{}, "t [s]", "");
  for (const Run& r : runs) {
    if (r.mode.empty()) continue;
    const double x0 = f.X(r.t0);
    const double x1 = std::max(f.X(r.t1), x0 + 0.5);
    svg.Rect(x0, f.top, x1 - x0, f.height, colour(r.mode));
  }
  svg.Rect(f.left, f.top, f.width, f.height, "none", "stroke=\"#7a7a7a\" stroke-width=\"1\"");
  p.svg = std::move(svg).Finish();
  return p;
}

struct XYSeries {
  XYSeries(std::string label_, const Data* x_, const Data* y_, std::string color_,
           double width_, std::string extra_ = {}, bool mark_ = false)
      : label(std::move(label_)), x(x_), y(y_), color(std::move(color_)), width(width_),
        extra(std::move(extra_)), mark(mark_) {}
  std::string label;
  const Data* x;
  const Data* y;
  std::string color;
  double width;
  std::string extra;
  bool mark;  // mark its start and end (the first such series shown)
};

// The paths in the plane, equal scale on x and y.
Plot PathPlot(const std::vector<XYSeries>& all, int width) {
  Plot p;
  std::vector<XYSeries> shown;
  for (const XYSeries& s : all) {
    const bool ok = !s.x->absent && !s.x->empty && !s.y->absent && !s.y->empty;
    if (ok) {
      shown.push_back(s);
    } else {
      p.notes.push_back(s.label + " (" + (s.x->absent || s.x->empty ? s.x->Why() : s.y->Why()) +
                        ")");
    }
  }
  if (shown.empty()) return p;
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const XYSeries& s : shown) {
    for (std::size_t i = 0; i < s.x->v.size(); ++i) {
      if (!std::isfinite(s.x->v[i]) || !std::isfinite(s.y->v[i])) continue;
      xlo = std::min(xlo, s.x->v[i]);
      xhi = std::max(xhi, s.x->v[i]);
      ylo = std::min(ylo, s.y->v[i]);
      yhi = std::max(yhi, s.y->v[i]);
    }
  }
  double dx = xhi - xlo, dy = yhi - ylo;
  const double span = std::max({dx, dy, 0.02});  // at least 2 cm across
  const double margin = span * 0.06;
  dx = std::max(dx, 1e-3) + 2 * margin;
  dy = std::max(dy, 1e-3) + 2 * margin;
  std::vector<LegendItem> items;
  for (const XYSeries& s : shown) items.emplace_back(s.label, s.color, std::max(2.0, s.width), false, s.extra);
  items.emplace_back("start ○, end ●", kBlack, 0, false, "stroke-opacity=\"0\"");
  const double left = 74, right = 18;
  const double aw = width - left - right;
  const LegendLayout legend = LayoutLegend(items, left, width - right, 4);
  const double ah = std::clamp(aw * dy / dx, 260.0, 720.0);
  const double scale = std::min(aw / dx, ah / dy);  // px per metre, both axes
  const double cx = (xlo + xhi) / 2, cy = (ylo + yhi) / 2;
  Frame f;
  f.left = left;
  f.top = 4 + legend.height + 4;
  f.width = aw;
  f.height = ah;
  f.x0 = cx - aw / (2 * scale);
  f.x1 = cx + aw / (2 * scale);
  f.y0 = cy - ah / (2 * scale);
  f.y1 = cy + ah / (2 * scale);
  const double height = f.top + f.height + 42;
  Svg svg(width, height, "plot-path", "paths in the plane");
  DrawLegend(&svg, items, legend);
  // One tick step for both axes: equal scale reads as equal grid squares.
  const Ticks xt = NiceTicks(f.x0, f.x1, aw / 90);
  Ticks yt;
  yt.step = xt.step;
  for (double v = std::ceil(f.y0 / xt.step - 1e-9) * xt.step; v <= f.y1 + xt.step * 1e-9;
       v += xt.step) {
    yt.values.push_back(std::abs(v) < xt.step * 1e-9 ? 0.0 : v);
  }
  DrawGridAndAxes(&svg, f, xt, yt, "x [m]", "y [m]");
  for (const XYSeries& s : shown) {
    // At most ~12 000 points a path: coarser when a long run overlaps itself.
    double tol = 0.75;
    std::size_t points = 0;
    std::string d = SimplifiedXYPath(s.x->v, s.y->v, f, tol, &points);
    while (points > 12000 && tol < 8) {
      tol *= 2;
      d = SimplifiedXYPath(s.x->v, s.y->v, f, tol, &points);
    }
    svg.Path(d, s.color, s.width, s.extra);
  }
  // Start and end of the first marked path shown (the truth when there is one).
  const XYSeries* marked = &shown.front();
  for (const XYSeries& m : shown) {
    if (m.mark) {
      marked = &m;
      break;
    }
  }
  const XYSeries& s = *marked;
  for (std::size_t i = 0; i < s.x->v.size(); ++i) {
    if (std::isfinite(s.x->v[i]) && std::isfinite(s.y->v[i])) {
      svg.Circle(f.X(s.x->v[i]), f.Y(s.y->v[i]), 4.5, "#ffffff", kBlack);
      break;
    }
  }
  for (std::size_t i = s.x->v.size(); i-- > 0;) {
    if (std::isfinite(s.x->v[i]) && std::isfinite(s.y->v[i])) {
      svg.Circle(f.X(s.x->v[i]), f.Y(s.y->v[i]), 4, kBlack, kBlack);
      break;
    }
  }
  p.svg = std::move(svg).Finish();
  return p;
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
  std::string html = "<figure id=\"" + fig.anchor + "\">\n<figcaption><b>" +
                     XmlEscape(fig.title) + "</b> <span>" + XmlEscape(fig.explain) +
                     "</span></figcaption>\n";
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

}  // namespace

std::string RenderReport(const LogTable& log, const nlohmann::ordered_json* summary,
                         const ReportOptions& options) {
  const int width = std::max(options.width, 400);
  const std::string title =
      options.title.empty() ? "diffctl report: " + BaseName(log.path) : options.title;
  const std::size_t rows = log.rows();

  // The time axis, shared by every plot over time.
  Columns time_column(log, {"t"});
  const Data t = time_column.Take("t");
  TimeAxis axis;
  axis.t = &t.v;
  axis.width = width;
  if (rows > 0) {
    axis.t0 = t.v.front();
    axis.t1 = t.v.back();
    if (!(axis.t1 > axis.t0)) axis.t1 = axis.t0 + 1.0;
  }
  axis.ticks = NiceTicks(axis.t0, axis.t1, (width - axis.left - axis.right) / 95.0);

  std::string html;
  html.reserve(1 << 20);
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
          "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
          XmlEscape(title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  html += "<h1>" + XmlEscape(title) + "</h1>\n";
  // What the log is.
  std::string meta = fmt::format("Log <code>{}</code>: {} rows, {} columns", XmlEscape(log.path),
                                 rows, log.columns.size());
  if (rows > 0) {
    meta += fmt::format(", t from {} s to {} s", Number(t.v.front()), Number(t.v.back()));
    if (rows > 1) {
      std::vector<double> dt;
      dt.reserve(rows - 1);
      for (std::size_t i = 1; i < rows; ++i) dt.push_back(t.v[i] - t.v[i - 1]);
      std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
      meta += fmt::format(", period {} ms (median)", Number(dt[dt.size() / 2] * 1e3));
    }
    const int mode = log.Column("mode");
    if (mode >= 0) meta += ", final mode <code>" + XmlEscape(log.Text(rows - 1, mode)) + "</code>";
  }
  html += "<p class=\"meta\">" + meta + ".</p>\n";
  if (summary != nullptr) {
    html += "<p class=\"meta\">Summary <code>" +
            XmlEscape(options.summary_path.empty() ? std::string("(given)")
                                                   : options.summary_path) +
            "</code>.</p>\n";
  }

  std::vector<Figure> figures;
  if (rows == 0) {
    html += "<p class=\"note\">The log has no rows: nothing to plot.</p>\n";
  } else {
    // Each group's columns are read, plotted and freed in turn: a 600 000-row
    // log needs 4.8 MB a column.
    {
      Columns c(log, {"x", "y", "x_est", "y_est", "x_ref", "y_ref"});
      const Data x = c.Take("x"), y = c.Take("y");
      const Data xe = c.Take("x_est"), ye = c.Take("y_est");
      const Data xr = c.Take("x_ref"), yr = c.Take("y_ref");
      figures.push_back(
          {"fig-path", "Paths",
           "x, y: the true pose (simulation), the estimate and the reference; equal scale.",
           PathPlot({{"reference (x_ref, y_ref)", &xr, &yr, kOrange, 3.0, "stroke-opacity=\"0.75\""},
                     {"true (x, y)", &x, &y, kBlack, 1.3, "", true},
                     {"estimate (x_est, y_est)", &xe, &ye, kBlue, 1.1, "", true}},
                    width)});
    }
    {
      Columns c(log, {"e_x", "e_y", "e_h"});
      const Data ex = c.Take("e_x", 1e3), ey = c.Take("e_y", 1e3);
      const Data eh = c.Take("e_h", kRadToDeg);
      figures.push_back(
          {"fig-error-xy", "Pose error e_x, e_y",
           "in the robot frame (docs/math.md §2) [mm]; empty while nothing is tracked.",
           TimePlot("plot-error-xy", "pose error e_x, e_y", axis,
                    {{"e_x (along)", &ex, kBlue, 1.3}, {"e_y (lateral)", &ey, kVermillion, 1.3}},
                    "error [mm]")});
      figures.push_back({"fig-error-h", "Heading error e_h", "[deg].",
                         TimePlot("plot-error-h", "heading error e_h", axis,
                                  {{"e_h", &eh, kPurple, 1.3}}, "e_h [deg]", {}, nullptr, 150)});
    }
    for (const char* q : {"v", "w"}) {
      const std::string m = q, r = m + "_ref", d = m + "_d";
      Columns c(log, {m, r, d});
      const Data measured = c.Take(m), ref = c.Take(r), desired = c.Take(d);
      const bool linear = m == "v";
      figures.push_back(
          {linear ? "fig-v" : "fig-w", linear ? "Linear velocity" : "Angular velocity",
           linear ? "the reference, the law's desired (after clamps and wheel saturation) and "
                    "the measured (encoders) [m/s]."
                  : "as above [rad/s].",
           TimePlot(linear ? "plot-v" : "plot-w", linear ? "linear velocity" : "angular velocity",
                    axis,
                    {{m + " (measured)", &measured, "#8c8c8c", 1.0},
                     {r, &ref, kOrange, 3.0, "stroke-opacity=\"0.8\""},
                     {d, &desired, kBlue, 1.3}},
                    linear ? "v [m/s]" : "ω [rad/s]")});
    }
    {
      // θ̂ normalised by its first finite non-zero value.
      Columns c(log, {"theta_1", "theta_2", "theta_3", "theta_4"});
      std::array<Data, 4> theta;
      std::vector<Series> theta_series;
      const std::array<const char*, 4> theta_colour = {kBlue, kVermillion, kGreen, kPurple};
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
      figures.push_back({"fig-theta", "Adapted parameters θ̂₁…θ̂₄",
                         "of the MRAC (docs/math.md §5), each divided by its first value; the "
                         "legend "
                         "gives the first and the final raw values.",
                         TimePlot("plot-theta", "adapted parameters", axis, theta_series,
                                  "θ̂ / θ̂(start)")});
    }
    {
      auto sqrt_scaled = [](double scale) {
        return [scale](double p) { return p >= 0.0 ? std::sqrt(p) * scale : kNaN; };
      };
      Columns c(log, {"p_xx", "p_yy", "p_hh", "vision"});
      const Data sx = c.Take("p_xx", sqrt_scaled(1e3)), sy = c.Take("p_yy", sqrt_scaled(1e3));
      const Data sh = c.Take("p_hh", sqrt_scaled(kRadToDeg));
      const Data vision = c.Take("vision");
      figures.push_back(
          {"fig-sigma-xy", "Estimate's position σ",
           "√p_xx, √p_yy of the EKF [mm]; the band above the plot shades the cycles in which a "
           "camera pose was fused (none: odometry alone).",
           TimePlot("plot-sigma-xy", "position standard deviation", axis,
                    {{"√p_xx", &sx, kBlue, 1.3}, {"√p_yy", &sy, kVermillion, 1.3}}, "σ [mm]", {},
                    &vision)});
      figures.push_back({"fig-sigma-h", "Estimate's heading σ",
                         "√p_hh [deg], camera fusion as above.",
                         TimePlot("plot-sigma-h", "heading standard deviation", axis,
                                  {{"√p_hh", &sh, kPurple, 1.3}}, "σ_h [deg]", {}, &vision, 150)});
    }
    {
      Columns c(log, {"duty_l", "duty_r"});
      const Data dl = c.Take("duty_l"), dr = c.Take("duty_r");
      figures.push_back({"fig-duty", "Duties", "of the left and right motor after the clamp [%].",
                         TimePlot("plot-duty", "motor duties", axis,
                                  {{"duty_l", &dl, kBlue, 1.2}, {"duty_r", &dr, kVermillion, 1.2}},
                                  "duty [%]")});
    }
    figures.push_back({"fig-mode", "Mode", "the motion mode of every cycle.", ModeBand(log, axis)});
  }

  // Contents.
  html += "<nav>";
  if (summary != nullptr) html += "<a href=\"#summary\">Summary</a>";
  if (summary != nullptr && summary->contains("timing") && (*summary)["timing"].is_object())
    html += "<a href=\"#timing\">Timing</a>";
  for (const Figure& f : figures) {
    html += "<a href=\"#" + f.anchor + "\">" + XmlEscape(f.title) + "</a>";
  }
  html += "</nav>\n";

  if (!figures.empty()) {
    html += "<h2 id=\"plots\">Plots</h2>\n";
    for (const Figure& f : figures) html += FigureHtml(f);
  }
  if (summary != nullptr) {
    if (summary->contains("timing") && (*summary)["timing"].is_object()) {
      html += "<h2 id=\"timing\">Timing per task</h2>\n"
              "<p class=\"meta\">Of the real-time run: wake-up latency is how late a task woke "
              "after its release time, execution how long one activation ran.</p>\n";
      html += TimingTable((*summary)["timing"]);
    }
    html += "<h2 id=\"summary\">Summary</h2>\n";
    html += summary->is_object() ? SummaryTable(*summary)
                                 : "<p class=\"note\">The summary is not a JSON object.</p>\n";
  }
  html += "<footer>diffctl " DIFFCTL_VERSION " report; plots decimated per pixel column "
          "(first, min, max and last sample), paths to under a pixel.</footer>\n</body>\n</html>\n";
  return html;
}

}  // namespace diffctl
