#include "io/svg.h"

#include <charconv>
#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace diffctl {

std::string XmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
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

void AppendSvgCoord(std::string* out, double v) {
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

std::string SvgCoord(double v) {
  std::string s;
  AppendSvgCoord(&s, v);
  return s;
}

double SvgTextWidth(std::string_view s) {
  double w = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if ((c & 0xC0) == 0x80) continue;             // UTF-8 continuation
    if (c == 0xCC && i + 1 < s.size()) continue;  // combining marks (U+0300..): no width
    w += (c == 'i' || c == 'l' || c == '.' || c == ',' || c == ' ' || c == '(' || c == ')') ? 3.6
                                                                                            : 7.0;
  }
  return w;
}

Svg::Svg(double width, double height, std::string_view id, std::string_view label) {
  out_ = fmt::format(
      R"(<svg xmlns="http://www.w3.org/2000/svg" id="{}" viewBox="0 0 {} {}" width="{}" )"
      R"(height="{}" role="img" aria-label="{}" font-family="DejaVu Sans, Helvetica, Arial, )"
      R"(sans-serif" font-size="12">)",
      XmlEscape(id), SvgCoord(width), SvgCoord(height), SvgCoord(width), SvgCoord(height),
      XmlEscape(label));
  out_ += "\n";
  Rect(0, 0, width, height, "#ffffff");
}

void Svg::Rect(double x, double y, double w, double h, std::string_view fill,
               std::string_view extra) {
  out_ += "<rect x=\"" + SvgCoord(x) + "\" y=\"" + SvgCoord(y) + "\" width=\"" + SvgCoord(w) +
          "\" height=\"" + SvgCoord(h) + "\" fill=\"" + std::string(fill) + "\"";
  AppendExtra(extra);
  out_ += "/>\n";
}

void Svg::Line(double x1, double y1, double x2, double y2, std::string_view stroke, double width,
               std::string_view extra) {
  out_ += "<line x1=\"" + SvgCoord(x1) + "\" y1=\"" + SvgCoord(y1) + "\" x2=\"" + SvgCoord(x2) +
          "\" y2=\"" + SvgCoord(y2) + "\" stroke=\"" + std::string(stroke) + "\" stroke-width=\"" +
          fmt::format("{:g}", width) + "\"";
  AppendExtra(extra);
  out_ += "/>\n";
}

void Svg::Text(double x, double y, std::string_view text, std::string_view anchor,
               std::string_view extra) {
  out_ += "<text x=\"" + SvgCoord(x) + "\" y=\"" + SvgCoord(y) + "\"";
  if (anchor != "start") {
    out_ += " text-anchor=\"";
    out_ += anchor;
    out_ += '"';
  }
  AppendExtra(extra);
  out_ += '>';
  out_ += XmlEscape(text);
  out_ += "</text>\n";
}

void Svg::Path(const std::string& d, std::string_view stroke, double width,
               std::string_view extra) {
  if (d.empty()) return;
  out_ += "<path fill=\"none\" stroke=\"" + std::string(stroke) + "\" stroke-width=\"" +
          fmt::format("{:g}", width) + "\" stroke-linejoin=\"round\" stroke-linecap=\"round\"";
  AppendExtra(extra);
  out_ += " d=\"" + d + "\"/>\n";
}

void Svg::Circle(double x, double y, double r, std::string_view fill, std::string_view stroke) {
  out_ += "<circle cx=\"" + SvgCoord(x) + "\" cy=\"" + SvgCoord(y) + "\" r=\"" + SvgCoord(r) +
          "\" fill=\"" + std::string(fill) + "\" stroke=\"" + std::string(stroke) +
          "\" stroke-width=\"1.5\"/>\n";
}

void Svg::AppendExtra(std::string_view extra) {
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on " " + std::string.
  if (extra.empty()) return;
  out_ += ' ';
  out_ += extra;
}

std::string Svg::Finish() && {
  out_ += "</svg>\n";
  return std::move(out_);
}

}  // namespace diffctl
