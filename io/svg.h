// A minimal SVG writer for the report's plots (docs/report.md): a document of
// rectangles, lines, text, paths and circles in the page's pixel coordinates,
// with coordinates written to a tenth of a pixel and every text escaped.
#pragma once

#include <string>
#include <string_view>

namespace diffctl {

/// `text` with &, <, >, " and ' as XML character references; control
/// characters other than tab and newline as U+FFFD (XML does not allow them).
std::string XmlEscape(std::string_view text);

/// Appends `v` as an SVG coordinate: one decimal, no trailing ".0", no "-0";
/// a non-finite value as 0.
void AppendSvgCoord(std::string* out, double v);

/// `v` as AppendSvgCoord writes it.
std::string SvgCoord(double v);

/// Rough width of `text` [px] in the writer's 12 px sans-serif font (there is
/// no layout engine here): enough to lay out legends.
double SvgTextWidth(std::string_view text);

/// One SVG document on a white background. Text goes through XmlEscape;
/// colours and `extra` attributes are the caller's own constants, never data.
class Svg {
 public:
  /// A `width` × `height` [px] document with the element id `id` and the
  /// accessible label `label`.
  Svg(double width, double height, std::string_view id, std::string_view label);

  /// A rectangle from (x, y), `w` × `h` [px].
  void Rect(double x, double y, double w, double h, std::string_view fill,
            std::string_view extra = {});
  /// A line from (x1, y1) to (x2, y2), `width` [px] wide.
  void Line(double x1, double y1, double x2, double y2, std::string_view stroke, double width,
            std::string_view extra = {});
  /// `text` at (x, y); `anchor` is "start", "middle" or "end".
  void Text(double x, double y, std::string_view text, std::string_view anchor = "start",
            std::string_view extra = {});
  /// An unfilled path of the path data `d`, `width` [px] wide; nothing when `d` is empty.
  void Path(const std::string& d, std::string_view stroke, double width,
            std::string_view extra = {});
  /// A circle of radius `r` [px] at (x, y).
  void Circle(double x, double y, double r, std::string_view fill, std::string_view stroke);

  /// The closed document.
  std::string Finish() &&;

 private:
  // " " and `extra` when there is one.
  void AppendExtra(std::string_view extra);

  std::string out_;
};

}  // namespace diffctl
