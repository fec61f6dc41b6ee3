#include "io/plot.h"

#include <algorithm>
#include <array>
#include <map>

#include <fmt/format.h>

namespace diffctl::plot {

// ---- Axes ------------------------------------------------------------------------------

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
                     std::string_view xlabel, std::string_view ylabel, bool x_labels) {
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
    svg->Text(
        cx, cy, ylabel, "middle",
        fmt::format("fill=\"#222\" transform=\"rotate(-90 {} {})\"", SvgCoord(cx), SvgCoord(cy)));
  }
}

// ---- Legends ---------------------------------------------------------------------------

LegendLayout LayoutLegend(const std::vector<LegendItem>& items, double left, double right,
                          double top) {
  LegendLayout l;
  double x = left, y = top + 13;
  for (const LegendItem& it : items) {
    const double w = 26 + SvgTextWidth(it.label) + 16;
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
    AppendSvgCoord(&d, f.X(t[i]));
    d += ' ';
    AppendSvgCoord(&d, f.Y(y[i]));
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
    AppendSvgCoord(&d, px);
    d += ' ';
    AppendSvgCoord(&d, py);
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

Columns::Columns(const LogTable& log, std::initializer_list<std::string_view> names) {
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

// ---- Plots -----------------------------------------------------------------------------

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

Plot TimePlot(std::string_view id, std::string_view label, const TimeAxis& axis,
              std::vector<Series> series, std::string_view ylabel,
              const std::vector<LegendItem>& legend_extra, const Data* strip, double area_height) {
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
  for (const Series& s : shown)
    items.emplace_back(s.label, s.color, std::max(2.0, s.width), false, s.extra);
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
      {"idle", "#c8c8c8"}, {"halted", kVermillion},
      {"velocity", kSky},  {"angular_velocity", kPurple},
      {"point", kGreen},   {"trajectory", kOrange},
      {"path", kBlue},     {"hold", "#999933"}};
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
  for (const XYSeries& s : shown)
    items.emplace_back(s.label, s.color, std::max(2.0, s.width), false, s.extra);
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

}  // namespace diffctl::plot
