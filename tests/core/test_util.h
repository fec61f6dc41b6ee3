// Tolerance helpers for comparing computed doubles in tests (docs/architecture.md §8: never
// EXPECT_EQ on computed doubles; state each tolerance's reason at the call).
//
//   EXPECT_TRUE(diffctl::test::Near(actual, expected, {.abs = 1e-12}));
//   EXPECT_TRUE(diffctl::test::Near(x_e, 1.3629e-3, {.abs = 1e-4, .rel = 0.03}));
//   EXPECT_TRUE(diffctl::test::AngleNear(h, -kPi, {.abs = 1e-15}));
//
// A value passes when |actual − expected| ≤ max(abs, rel·|expected|), i.e.
// either bound suffices ("3 % or 1e−4 absolute" is {.abs = 1e-4, .rel = 0.03}).
// On failure the message shows both values, the difference and the bound.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/types.h"

namespace diffctl::test {

/// Tolerance: an absolute bound, a relative bound (fraction of |expected|), or
/// both (the larger one applies). Both zero means exact equality.
struct Tolerance {
  double abs = 0.0;
  double rel = 0.0;
};

/// The bound that applies to `expected` under `tol`.
inline double Bound(double expected, Tolerance tol) {
  return std::max(tol.abs, tol.rel * std::abs(expected));
}

namespace internal {
inline ::testing::AssertionResult Report(bool ok, const char* what, double actual, double expected,
                                         double diff, double bound) {
  if (ok) return ::testing::AssertionSuccess();
  char text[256];
  std::snprintf(text, sizeof text,
                "%s: actual %.17g, expected %.17g, |diff| %.3g > bound %.3g (rel diff %.3g)", what,
                actual, expected, diff, bound,
                expected != 0.0 ? diff / std::abs(expected) : INFINITY);
  return ::testing::AssertionFailure() << text;
}
}  // namespace internal

/// |actual − expected| ≤ max(tol.abs, tol.rel·|expected|). NaN never passes.
inline ::testing::AssertionResult Near(double actual, double expected, Tolerance tol) {
  const double diff = std::abs(actual - expected);
  const double bound = Bound(expected, tol);
  return internal::Report(diff <= bound, "Near", actual, expected, diff, bound);
}

/// Like Near, on the wrapped difference wrap(actual − expected) (docs/math.md §1), so
/// that −π and π (or 0 and 2π) compare equal. Relative bounds use |expected|.
inline ::testing::AssertionResult AngleNear(double actual_rad, double expected_rad, Tolerance tol) {
  const double diff = std::abs(WrapAngle(actual_rad - expected_rad));
  const double bound = Bound(expected_rad, tol);
  return internal::Report(diff <= bound, "AngleNear", actual_rad, expected_rad, diff, bound);
}

/// Machine epsilon, for tolerances stated as "a few ulps of the result".
inline constexpr double kEps = 2.220446049250313e-16;

}  // namespace diffctl::test
