// Cost of the EKF per control tick (docs/math.md §7.1 "Cost"): the bias model's
// prediction, the prediction plus an on-time fix, and the prediction plus a
// fix fused 5 ticks late (latency compensation re-predicts the ring).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <random>

#include "core/ekf.h"
#include "core/params.h"
#include "core/types.h"

namespace diffctl {
namespace {

constexpr double kTick_s = 0.01;
// A power of two so that the index wraps with a mask; the path is a circle closed in exactly
// kTicks ticks, so the truth (and its fixes) repeat and the filter tracks it forever.
constexpr std::size_t kTicks = 1024;

struct Inputs {
  std::array<WheelPair<double>, kTicks> distance_m{};  // the filter's nominal, noisy d_j
  std::array<Pose2, kTicks> fix{};                     // truth + R_v noise at the tick's end
};

// Truth: radii +0.2 % / −0.2 %, track +1 % (as the tests), v = 0.3 m/s, ω = 2π/(kTicks·T).
Inputs MakeInputs(const EkfParams& params, const DriveGeometry& nominal) {
  std::mt19937_64 rng(0x5eed'e4f0);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double a_l = 0.002, a_r = -0.002, track_true = 1.01 * nominal.track_width_m;
  const double v = 0.3, w = kTwoPi / (kTicks * kTick_s);
  const double true_l = (v - 0.5 * w * track_true) * kTick_s;
  const double true_r = (v + 0.5 * w * track_true) * kTick_s;
  Inputs in;
  Pose2 truth;
  for (std::size_t k = 0; k < kTicks; ++k) {
    const double dd = 0.5 * (true_l + true_r), dh = (true_r - true_l) / track_true;
    const double phi = truth.h + 0.5 * dh;
    truth = {truth.x + dd * std::cos(phi), truth.y + dd * std::sin(phi), WrapAngle(truth.h + dh)};
    const double nom_l = true_l / (1.0 + a_l), nom_r = true_r / (1.0 + a_r);
    const Eigen::Vector2d var = Ekf::InputVariance(params, nom_l, nom_r);
    in.distance_m[k] = {nom_l + std::sqrt(var(0)) * n01(rng), nom_r + std::sqrt(var(1)) * n01(rng)};
    in.fix[k] = {truth.x + params.vision_sigma_xy_m * n01(rng),
                 truth.y + params.vision_sigma_xy_m * n01(rng),
                 WrapAngle(truth.h + params.vision_sigma_h_rad * n01(rng))};
  }
  return in;
}

void BM_EkfPredict(benchmark::State& state) {
  const EkfParams params;  // model kBias (the default filter)
  const DriveGeometry geometry = RobotParams{}.geometry();
  const Inputs in = MakeInputs(params, geometry);
  Ekf ekf(params, geometry, kTick_s);
  std::size_t k = 0;
  for (auto _ : state) {
    // Without fixes P grows; restart every 2^16 ticks (amortised cost negligible).
    if ((k & 0xffff) == 0) ekf.Reset(Pose2{}, k * kTick_s);
    ++k;
    ekf.Predict(k * kTick_s, in.distance_m[k & (kTicks - 1)]);
    benchmark::DoNotOptimize(ekf.covariance().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EkfPredict);

void BM_EkfPredictUpdate(benchmark::State& state) {
  const EkfParams params;
  const DriveGeometry geometry = RobotParams{}.geometry();
  const Inputs in = MakeInputs(params, geometry);
  Ekf ekf(params, geometry, kTick_s);
  std::size_t k = 0;
  for (auto _ : state) {
    ++k;
    const double t = k * kTick_s;
    ekf.Predict(t, in.distance_m[(k - 1) & (kTicks - 1)]);
    FixOutcome outcome = ekf.Fuse({t, in.fix[(k - 1) & (kTicks - 1)]});
    benchmark::DoNotOptimize(outcome);
    benchmark::DoNotOptimize(ekf.covariance().data());
  }
  state.SetItemsProcessed(state.iterations());
  const double accepted = static_cast<double>(ekf.counters().accepted);
  state.counters["accepted_fraction"] = accepted / static_cast<double>(k);
}
BENCHMARK(BM_EkfPredictUpdate);

// One Predict plus one fix captured state.range(0) ticks ago (5: 50 ms of camera latency),
// fused at its capture time: correct the ring entry, then re-predict range(0) ticks.
void BM_EkfFuseLate(benchmark::State& state) {
  const EkfParams params;
  const DriveGeometry geometry = RobotParams{}.geometry();
  const Inputs in = MakeInputs(params, geometry);
  const std::size_t delay = static_cast<std::size_t>(state.range(0));
  Ekf ekf(params, geometry, kTick_s);
  std::size_t k = 0;
  for (; k < delay; ++k) ekf.Predict((k + 1) * kTick_s, in.distance_m[k & (kTicks - 1)]);
  for (auto _ : state) {
    ++k;
    ekf.Predict(k * kTick_s, in.distance_m[(k - 1) & (kTicks - 1)]);
    const std::size_t captured = k - delay;  // the fix of tick `captured`, at its time
    FixOutcome outcome =
        ekf.Fuse({static_cast<double>(captured) * kTick_s, in.fix[(captured - 1) & (kTicks - 1)]});
    benchmark::DoNotOptimize(outcome);
    benchmark::DoNotOptimize(ekf.covariance().data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["accepted_fraction"] =
      static_cast<double>(ekf.counters().accepted) / static_cast<double>(k - delay);
}
BENCHMARK(BM_EkfFuseLate)->Arg(5)->Arg(1)->Arg(20);

}  // namespace
}  // namespace diffctl
