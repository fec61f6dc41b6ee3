// Tests of the report's plots (io/plot.h): the 1-2-5 tick choice and labels,
// the padded ranges, the decimation keeping each pixel column's first, min,
// max and last sample, gaps and lone samples, the path simplification, the
// legend's wrapping, the columns read from a log, and series left out.
#include "io/plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

namespace diffctl::plot {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Tick values are multiples of a step: exact up to the rounding of one product.
constexpr double kTickTol = 1e-12;

std::size_t Count(const std::string& haystack, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + 1)) {
    ++n;
  }
  return n;
}

void ExpectTicks(const Ticks& t, double step, const std::vector<double>& values) {
  EXPECT_NEAR(t.step, step, kTickTol);
  ASSERT_EQ(t.values.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) EXPECT_NEAR(t.values[i], values[i], kTickTol);
}

TEST(PlotTest, TicksAreOneTwoFiveTimesAPowerOfTen) {
  // raw step = span / target; its mantissa picks 1 (< 1.5), 2 (< 3), 5 (< 7) or 10.
  ExpectTicks(NiceTicks(0, 10, 5), 2, {0, 2, 4, 6, 8, 10});                        // raw 2 → 2
  ExpectTicks(NiceTicks(0, 7, 2), 5, {0, 5});                                      // raw 3.5 → 5
  ExpectTicks(NiceTicks(0, 1.3, 1), 1, {0, 1});                                    // raw 1.3 → 1
  ExpectTicks(NiceTicks(0, 90, 10), 10, {0, 10, 20, 30, 40, 50, 60, 70, 80, 90});  // raw 9 → 10
  // raw 0.2 → 0.2 from the first multiple above −0.3; zero is exactly zero.
  const Ticks t = NiceTicks(-0.3, 0.7, 5);
  ExpectTicks(t, 0.2, {-0.2, 0, 0.2, 0.4, 0.6});
  EXPECT_EQ(t.values[1], 0.0);
  EXPECT_TRUE(NiceTicks(1, 1, 5).values.empty());  // no span
  EXPECT_TRUE(NiceTicks(2, 1, 5).values.empty());
  EXPECT_TRUE(NiceTicks(0, kNaN, 5).values.empty());
}

TEST(PlotTest, TickLabelsHaveTheStepsDecimalsAndARealMinus) {
  EXPECT_EQ(TickLabel(0.0, 0.2), "0");
  EXPECT_EQ(TickLabel(-0.2, 0.2), "−0.2");   // U+2212
  EXPECT_EQ(TickLabel(0.25, 0.05), "0.25");  // step 0.05: two decimals
  EXPECT_EQ(TickLabel(15, 5), "15");
  EXPECT_EQ(TickLabel(2e6, 1e6), "2e+06");  // large: %g
}

TEST(PlotTest, PaddedRanges) {
  // Tolerance: one rounding of each bound.
  constexpr double kTol = 1e-12;
  auto expect = [&](std::pair<double, double> r, double lo, double hi) {
    EXPECT_NEAR(r.first, lo, kTol);
    EXPECT_NEAR(r.second, hi, kTol);
  };
  expect(Padded(0, 10), -0.5, 10.5);  // 5 % of 10 each side
  expect(Padded(2, 2), 1.8, 2.2);     // a constant: ±10 %
  expect(Padded(0, 0), -1, 1);        // zero: ±1
  expect(Padded(1, 0), 0, 1);         // no data
  expect(Padded(kNaN, 1), 0, 1);
}

// A frame whose pixel x is t and whose pixel y is 100 − 10 y: both exact for
// the samples below (multiples of 1/8), so each sample's column is floor(t).
Frame ExactFrame() {
  Frame f;
  f.left = 0;
  f.top = 0;
  f.width = 16;
  f.height = 100;
  f.x0 = 0;
  f.x1 = 16;
  f.y0 = 0;
  f.y1 = 10;
  return f;
}

TEST(PlotTest, DecimationKeepsEachColumnsFirstMinMaxAndLast) {
  // 16 columns of 8 samples; y from a scrambled sequence (37 i mod 101).
  const Frame f = ExactFrame();
  std::vector<double> t, y;
  for (int i = 0; i < 128; ++i) {
    t.push_back(i * 0.125);
    y.push_back(((i * 37) % 101) / 10.1);
  }
  y[77] = 9.9;  // the one spike (column 9)
  // Expected: per column the indices of the first, the (first) min, the
  // (first) max and the last sample, sorted and without repeats.
  std::string expected;
  for (int c = 0; c < 16; ++c) {
    const int first = 8 * c, last = 8 * c + 7;
    int lo = first, hi = first;
    for (int i = first; i <= last; ++i) {
      if (y[i] < y[lo]) lo = i;
      if (y[i] > y[hi]) hi = i;
    }
    std::array<int, 4> idx{first, lo, hi, last};
    std::sort(idx.begin(), idx.end());
    const auto stop = std::unique(idx.begin(), idx.end());
    for (auto it = idx.begin(); it != stop; ++it) {
      expected += expected.empty() ? "M" : "L";
      expected += SvgCoord(f.X(t[*it])) + " " + SvgCoord(f.Y(y[*it]));
    }
  }
  const std::string d = DecimatedPath(t, y, f);
  EXPECT_EQ(d, expected);
  EXPECT_LE(Count(d, "M") + Count(d, "L"), 4u * 16u) << "at most 4 points a column";
  EXPECT_THAT(d, HasSubstr("L9.6 1")) << "the spike at t = 77/8, y = 9.9 → 100 − 99";
}

TEST(PlotTest, DecimationBreaksAtGapsAndDotsLoneSamples) {
  const Frame f = ExactFrame();
  std::vector<double> t;
  for (int i = 0; i < 64; ++i) t.push_back(i * 0.125);
  const auto samples = [](auto finite) {
    std::vector<double> y;
    for (int i = 0; i < 64; ++i) y.push_back(finite(i) ? 5.0 : kNaN);
    return y;
  };
  // A NaN within one column between finite samples: no break.
  EXPECT_EQ(Count(DecimatedPath(t, samples([](int i) { return i != 10; }), f), "M"), 1u);
  // A NaN last in its column (7 of column 0): the line breaks at column 1.
  EXPECT_EQ(Count(DecimatedPath(t, samples([](int i) { return i != 7; }), f), "M"), 2u);
  // Columns 0, 3 (only sample 24) and 5: sample 24 alone becomes a dot.
  const std::string d =
      DecimatedPath(t, samples([](int i) { return i < 8 || i == 24 || (i >= 40 && i < 48); }), f);
  EXPECT_EQ(Count(d, "M"), 3u);
  EXPECT_THAT(d, HasSubstr("M3 50h0M5 50"));
  EXPECT_EQ(Count(d, "h0"), 1u);
  EXPECT_EQ(DecimatedPath(t, samples([](int) { return false; }), f), "");
}

TEST(PlotTest, SimplifiedPathKeepsPointsAPixelApartAndTheLastOne) {
  Frame f = ExactFrame();  // pixel (x, 100 − 10 y)
  std::vector<double> x, y;
  for (int i = 0; i <= 6; ++i) {
    x.push_back(i * 0.25);  // 0.25 px apart
    y.push_back(5.0);
  }
  std::size_t points = 0;
  // Tolerance 1 px: 0 and 1 kept (4 steps of 0.25), 1.25 and 1.5 not, then the
  // last point (1.5) kept so the path ends where the data ends.
  EXPECT_EQ(SimplifiedXYPath(x, y, f, 1.0, &points), "M0 50L1 50L1.5 50");
  EXPECT_EQ(points, 3u);
  // A NaN starts a new subpath after the last point before it (0.5); 0.75 is
  // written to a tenth of a pixel, as 0.8.
  x.insert(x.begin() + 3, kNaN);
  y.insert(y.begin() + 3, 5.0);
  EXPECT_EQ(SimplifiedXYPath(x, y, f, 1.0, &points), "M0 50L0.5 50M0.8 50L1.5 50");
  EXPECT_EQ(points, 4u);
}

TEST(PlotTest, LegendWrapsWhenTheNextItemDoesNotFit) {
  // Each item is 26 + text + 16 px wide: "abcd" is 4 × 7 = 28, so 70 px.
  const std::vector<LegendItem> items = {{"abcd", "#000"}, {"abcd", "#111"}};
  const LegendLayout one_line = LayoutLegend(items, 0, 200, 4);
  EXPECT_THAT(one_line.pos, ElementsAre(std::pair(0.0, 17.0), std::pair(70.0, 17.0)));
  EXPECT_DOUBLE_EQ(one_line.height, 21.0);  // baseline 13 below the top, 8 under it
  const LegendLayout two_lines = LayoutLegend(items, 0, 100, 4);  // 70 + 70 > 100
  EXPECT_THAT(two_lines.pos, ElementsAre(std::pair(0.0, 17.0), std::pair(0.0, 34.0)));
  EXPECT_DOUBLE_EQ(two_lines.height, 38.0);  // one more line of 17
  EXPECT_DOUBLE_EQ(LayoutLegend({}, 0, 100, 4).height, 0.0);
}

LogTable SmallLog() {
  LogTable log;
  log.path = "small.csv";
  log.columns = {"t", "a", "b"};
  log.text.resize(3);
  for (int r = 0; r < 4; ++r) {
    log.values.push_back({r * 0.5, r == 2 ? kNaN : r * 1.0, kNaN});
  }
  return log;
}

TEST(PlotTest, ColumnsAreTakenTransformedAndTellWhyNot) {
  const LogTable log = SmallLog();
  Columns c(log, {"t", "a", "b", "zz"});
  const Data a = c.Take("a", 2.0);
  ASSERT_EQ(a.v.size(), 4u);
  EXPECT_DOUBLE_EQ(a.v[3], 6.0);  // 3 × 2
  EXPECT_TRUE(std::isnan(a.v[2]));
  EXPECT_FALSE(a.empty);
  const Data b = c.Take("b", [](double v) { return v + 1; });
  EXPECT_TRUE(b.empty);
  EXPECT_FALSE(b.absent);
  EXPECT_EQ(b.Why(), "b: no values");
  const Data zz = c.Take("zz");
  EXPECT_TRUE(zz.absent);
  EXPECT_EQ(zz.Why(), "zz: absent from the log");
  // A transform's non-finite result is no value.
  const Data t = c.Take("t", [](double v) { return v > 1.0 ? kNaN : v; });
  EXPECT_FALSE(t.empty);
  EXPECT_TRUE(std::isnan(t.v[3]));
}

TEST(PlotTest, TimePlotLeavesOutSeriesWithoutValues) {
  const LogTable log = SmallLog();
  Columns c(log, {"t", "a", "b", "zz"});
  const Data t = c.Take("t"), a = c.Take("a"), b = c.Take("b"), zz = c.Take("zz");
  TimeAxis axis;
  axis.t = &t.v;
  axis.t0 = 0;
  axis.t1 = 1.5;
  axis.width = 400;
  axis.ticks = NiceTicks(0, 1.5, 3);
  const Plot p = TimePlot("plot-a", "a over time", axis,
                          {{"a", &a, kBlue}, {"b", &b, kOrange}, {"zz", &zz, kGreen}}, "a [m]");
  EXPECT_THAT(p.svg, HasSubstr("id=\"plot-a\""));
  EXPECT_EQ(Count(p.svg, "<path"), 1u) << "only a has values";
  EXPECT_THAT(p.svg, HasSubstr(">a [m]</text>"));
  EXPECT_THAT(p.notes, ElementsAre("b: no values", "zz: absent from the log"));
  const Plot none = TimePlot("plot-b", "b", axis, {{"b", &b, kOrange}}, "b");
  EXPECT_TRUE(none.svg.empty());
  EXPECT_THAT(none.notes, ElementsAre("b: no values"));
}

}  // namespace
}  // namespace diffctl::plot
