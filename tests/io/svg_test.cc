// Tests of the SVG writer (io/svg.h): escaping, the coordinate format, the
// legend text width, and the elements as written.
#include "io/svg.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace diffctl {
namespace {

using ::testing::EndsWith;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

TEST(SvgTest, XmlEscape) {
  EXPECT_EQ(XmlEscape("a<b>&\"'c"), "a&lt;b&gt;&amp;&quot;&#39;c");
  EXPECT_EQ(XmlEscape("θ̂ ok"), "θ̂ ok");                           // UTF-8 passes through
  EXPECT_EQ(XmlEscape(std::string("a\x01z")), "a\xEF\xBF\xBDz");  // U+FFFD
  EXPECT_EQ(XmlEscape("tab\tline\n"), "tab\tline\n");             // allowed in XML
}

TEST(SvgTest, CoordinatesHaveOneDecimalAndNoNegativeZero) {
  EXPECT_EQ(SvgCoord(1.0), "1");  // no trailing ".0"
  EXPECT_EQ(SvgCoord(1.5), "1.5");
  EXPECT_EQ(SvgCoord(1234.56), "1234.6");  // 12345.6 tenths round to 12346
  EXPECT_EQ(SvgCoord(-1.25), "-1.3");      // -12.5 tenths round away from zero
  EXPECT_EQ(SvgCoord(-0.04), "0");         // -0.4 tenths round to 0: no "-0"
  EXPECT_EQ(SvgCoord(std::numeric_limits<double>::quiet_NaN()), "0");
  EXPECT_EQ(SvgCoord(std::numeric_limits<double>::infinity()), "0");
  std::string out = "M";
  AppendSvgCoord(&out, 2.96);  // 29.6 tenths round to 30
  EXPECT_EQ(out, "M3");
}

TEST(SvgTest, TextWidthCountsGlyphsNotBytes) {
  // Tolerance: sums of a few 3.6 and 7.0 px, off by rounding only.
  constexpr double kTol = 1e-12;
  EXPECT_NEAR(SvgTextWidth(""), 0.0, kTol);
  EXPECT_NEAR(SvgTextWidth("il"), 2 * 3.6, kTol);  // narrow glyphs
  EXPECT_NEAR(SvgTextWidth("MW"), 2 * 7.0, kTol);
  // θ (2 bytes) is one glyph; the combining circumflex U+0302 adds nothing.
  EXPECT_NEAR(SvgTextWidth("θ̂"), 7.0, kTol);
  EXPECT_NEAR(SvgTextWidth("σ (mm)"), 7.0 + 3.6 + 3.6 + 7.0 + 7.0 + 3.6, kTol);
}

TEST(SvgTest, DocumentAndElements) {
  Svg svg(200, 100.25, "plot-<x>", "a & b");
  svg.Line(0, 1, 2, 3, "#000", 1.5, "stroke-opacity=\"0.5\"");
  svg.Text(10, 20.5, "a<b", "middle", "fill=\"#333\"");
  svg.Text(1, 2, "plain");
  svg.Path("", "#000", 1);  // no data: no element
  svg.Path("M0 0L1 1", "#111", 2);
  svg.Circle(5, 6, 4.5, "#fff", "#222");
  const std::string out = std::move(svg).Finish();
  // The root's id and label are escaped; a white background comes first.
  EXPECT_THAT(out, StartsWith("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"plot-&lt;x&gt;\" "
                              "viewBox=\"0 0 200 100.3\" width=\"200\" height=\"100.3\" "
                              "role=\"img\" aria-label=\"a &amp; b\""));
  EXPECT_THAT(out, HasSubstr(">\n<rect x=\"0\" y=\"0\" width=\"200\" height=\"100.3\" "
                             "fill=\"#ffffff\"/>\n<line"));
  EXPECT_THAT(out, HasSubstr("<line x1=\"0\" y1=\"1\" x2=\"2\" y2=\"3\" stroke=\"#000\" "
                             "stroke-width=\"1.5\" stroke-opacity=\"0.5\"/>\n"));
  EXPECT_THAT(out, HasSubstr("<text x=\"10\" y=\"20.5\" text-anchor=\"middle\" "
                             "fill=\"#333\">a&lt;b</text>\n"));
  EXPECT_THAT(out, HasSubstr("<text x=\"1\" y=\"2\">plain</text>\n"));  // "start" is the default
  EXPECT_EQ(out.find("<path", out.find("<path") + 1), std::string::npos) << "one path only";
  EXPECT_THAT(out, HasSubstr("<path fill=\"none\" stroke=\"#111\" stroke-width=\"2\" "
                             "stroke-linejoin=\"round\" stroke-linecap=\"round\" "
                             "d=\"M0 0L1 1\"/>\n"));
  EXPECT_THAT(out, HasSubstr("<circle cx=\"5\" cy=\"6\" r=\"4.5\" fill=\"#fff\" "
                             "stroke=\"#222\" stroke-width=\"1.5\"/>\n"));
  EXPECT_THAT(out, Not(HasSubstr("a<b")));
  EXPECT_THAT(out, EndsWith("</svg>\n"));
}

}  // namespace
}  // namespace diffctl
