// Benchmarks of the follow_path building blocks: PathSpline (fit, sequential
// and random Evaluate), PathSpeedProfile (Build, SpeedAt), PolylineTracker.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/path_profile.h"
#include "core/polyline.h"
#include "core/spline.h"
#include "core/types.h"

namespace diffctl {
namespace {

// Figure-eight (sin t, sin t cos t), ~2 m × 1 m, `n` points, closed.
std::vector<Waypoint> FigureEight(int n) {
  std::vector<Waypoint> pts(static_cast<size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) {
    const double t = kTwoPi * (i % n) / n;
    pts[i].x_m = std::sin(t);
    pts[i].y_m = std::sin(t) * std::cos(t);
  }
  return pts;
}

// Sequential access as the ghost does it: 0.5 m/s at 1 kHz, ds = 0.5 mm a call.
void BM_SplineEvaluate(benchmark::State& state) {
  PathSpline spline(1000);
  if (!spline.Fit(FigureEight(300))) state.SkipWithError("fit failed");  // ≈ 2 cm apart
  int hint = 0;
  double s = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(spline.Evaluate(s, &hint));
    s += 5e-4;
    if (s > spline.length_m()) s -= spline.length_m();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SplineEvaluate);

// Random access over a 10 000-point path (binary search each call).
void BM_SplineEvaluateRandom(benchmark::State& state) {
  PathSpline spline(10000);
  if (!spline.Fit(FigureEight(9999))) state.SkipWithError("fit failed");
  int hint = 0;
  double u = 0.1234;
  for (auto _ : state) {
    u = std::fmod(u + 0.6180339887498949, 1.0);
    benchmark::DoNotOptimize(spline.Evaluate(u * spline.length_m(), &hint));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SplineEvaluateRandom);

void BM_SplineFit(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Waypoint> pts = FigureEight(n);
  PathSpline spline(n + 1);
  for (auto _ : state) benchmark::DoNotOptimize(spline.Fit(pts));
  state.SetItemsProcessed(state.iterations() * n);  // points per second
}
BENCHMARK(BM_SplineFit)->Arg(300)->Arg(10000);

// The speed limits of robot R0 (docs/math.md §10) at 0.5 m/s.
PathSpeedLimits R0Limits() {
  return {.v_mps = 0.5,
          .accel_mps2 = 4.0,
          .w_max_radps = 6.0,
          .angular_accel_max_radps2 = 53.0,
          .wheel_speed_max_mps = 0.9,
          .track_width_m = 0.15};
}

void BM_ProfileBuild(benchmark::State& state) {
  PathSpline spline(1000);
  if (!spline.Fit(FigureEight(300))) state.SkipWithError("fit failed");
  PathSpeedProfile profile(PathSpeedProfile::kSamplesPerSegment * 1000 + 1);
  const PathSpeedLimits limits = R0Limits();
  for (auto _ : state) benchmark::DoNotOptimize(profile.Build(spline, limits));
  state.SetItemsProcessed(state.iterations() * profile.size());  // samples per second
}
BENCHMARK(BM_ProfileBuild);

void BM_ProfileSpeedAt(benchmark::State& state) {
  PathSpline spline(1000);
  if (!spline.Fit(FigureEight(300))) state.SkipWithError("fit failed");
  PathSpeedProfile profile(PathSpeedProfile::kSamplesPerSegment * 1000 + 1);
  const PathSpeedLimits limits = R0Limits();
  if (!profile.Build(spline, limits)) state.SkipWithError("build failed");
  int hint = 0;
  double s = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(profile.SpeedAt(s, &hint));
    s += 5e-4;
    if (s > profile.length_m()) s = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProfileSpeedAt);

// Cross-track metric: a point following a 1 cm polyline of the figure-eight at 0.5 mm a call.
void BM_PolylineUpdate(benchmark::State& state) {
  const std::vector<Waypoint> pts = FigureEight(628);
  PolylineTracker tracker(629);
  if (!tracker.Set(pts)) state.SkipWithError("set failed");
  int k = 0;
  for (auto _ : state) {
    const double t = kTwoPi * k / 12000.0;
    benchmark::DoNotOptimize(tracker.Update(std::sin(t) + 1e-3, std::sin(t) * std::cos(t)));
    if (++k > 12000) {
      k = 0;
      tracker.Reset();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PolylineUpdate);

}  // namespace
}  // namespace diffctl
