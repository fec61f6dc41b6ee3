// The gain search of `diffctl tune --search` (docs/tuning.md): every
// candidate it ranks lies inside the grid it reports, even when the best is
// on the grid's edge, where the refinement would step out.
#include "runtime/tuning.h"

#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

TEST(TuningTest, SearchRefinesAlongTheGridsEdgeAndStaysInside) {
  // A step on the ideal robot with the camera: the fastest gains on the grid do best.
  const std::vector<std::string> sets{"duration=6"};
  const Scenario s = LoadScenarioFile(kRoot + "/scenarios/demo/straight_offset.yaml", sets);
  GainSearchOptions options;
  options.threads = 2;
  const GainSearchResult r = SearchGains(s, options);
  const double lo = kSearchOmegaLo * r.auto_omega_n, hi = kSearchOmegaHi * r.auto_omega_n;
  ASSERT_GT(r.auto_omega_n, 0.0);
  ASSERT_FALSE(r.ranked.empty());
  // The case this test is about: the best on the ω_n edge, refined from there.
  ASSERT_EQ(r.ranked.front().omega_n, hi);
  EXPECT_GT(r.ranked.size(), 63u);  // 9 × 7 coarse points, then some refinement
  EXPECT_LE(r.ranked.size(), 71u);
  std::set<std::pair<double, double>> seen;
  for (const GainCandidate& c : r.ranked) {
    EXPECT_GE(c.omega_n, lo);
    EXPECT_LE(c.omega_n, hi);
    EXPECT_GE(c.zeta, kSearchZetaLo);
    EXPECT_LE(c.zeta, kSearchZetaHi);
    EXPECT_TRUE(seen.insert({c.omega_n, c.zeta}).second)
        << "run twice: ω_n " << c.omega_n << ", ζ " << c.zeta;
  }
  // Ranked best first.
  for (std::size_t i = 1; i < r.ranked.size(); ++i) {
    EXPECT_LE(r.ranked[i - 1].cost, r.ranked[i].cost);
  }
}

}  // namespace
}  // namespace diffctl
