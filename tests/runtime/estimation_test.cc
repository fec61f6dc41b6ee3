// Estimation end to end in the lockstep host: the EKF on the simulated
// encoders and camera (docs/math.md §6, §7, §7.1, §9). Expectations come from the
// χ² statistics of docs/math.md §7 and the geometry of the events.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

// Per cycle: time, NEES of the estimate against the truth (from the record's
// covariance), position and heading error, NIS of a fused fix.
struct Sample {
  double t, nees, error_xy, error_h, nis, p_trace;
  int fused, rejected;
};

class Recorder : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2& truth, double) override {
    const double p_xx = r.covariance[0], p_xy = r.covariance[1], p_xh = r.covariance[2];
    const double p_yy = r.covariance[3], p_yh = r.covariance[4], p_hh = r.covariance[5];
    const double ex = truth.x - r.estimate.x, ey = truth.y - r.estimate.y;
    const double eh = WrapAngle(truth.h - r.estimate.h);
    // eᵀ P⁻¹ e with the 3×3 inverse by cofactors.
    const double c00 = p_yy * p_hh - p_yh * p_yh, c01 = p_xh * p_yh - p_xy * p_hh;
    const double c02 = p_xy * p_yh - p_xh * p_yy, c11 = p_xx * p_hh - p_xh * p_xh;
    const double c12 = p_xh * p_xy - p_xx * p_yh, c22 = p_xx * p_yy - p_xy * p_xy;
    const double det = p_xx * c00 + p_xy * c01 + p_xh * c02;
    const double nees =
        (ex * (c00 * ex + c01 * ey + c02 * eh) + ey * (c01 * ex + c11 * ey + c12 * eh) +
         eh * (c02 * ex + c12 * ey + c22 * eh)) /
        det;
    samples.push_back(
        {r.t_s, nees, std::hypot(ex, ey), eh, r.nis, p_xx + p_yy, r.fixes_fused, r.fixes_rejected});
  }
  std::vector<Sample> samples;
};

// A turning drive on robot R0 at 100 Hz: set_velocity with a turn rate, so
// every bias is observable. The camera noise is what the filter assumes, and
// the slip what ekf.slip_k says (1 % per 10 ms tick = 0.01·√10 per 1 ms step).
Scenario Turning(double latency_s, std::uint64_t seed) {
  Scenario s = LoadScenarioText(R"(
duration: 8.0
config: profiles/r0.yaml
ekf: {slip_k: 0.01, vision_sigma_xy: 0.005, vision_sigma_h: 0.02}
plant:
  initial_pose: [0.0, -1.0, 0.0]
  wheel_radius_scale: [1.002, 0.998]
  track_width_scale: 1.01
  wheel_slip_sigma: 0.0316
vision: {rate_hz: 30, sigma_xy: 0.005, sigma_h: 0.02}
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.4, angle: 0.0, w: 0.8}
)",
                                "turning.yaml", kRoot);
  s.vision.latency_s = latency_s;
  s.seed = seed;
  return s;
}

// docs/math.md §7: over M runs, M·ε̄_k ~ χ²_{3M}; the 95 % band for M = 50 is
// [2.36, 3.72]. The mean NIS of N accepted fixes has mean 3 and σ √(6/N).
void ExpectConsistent(double latency_s) {
  constexpr int kRuns = 50;
  std::vector<double> nees_sum;
  double nis_sum = 0.0;
  int nis_n = 0;
  for (int run = 0; run < kRuns; ++run) {
    Recorder rec;
    RunLockstep(Turning(latency_s, 100 + run), &rec);
    nees_sum.resize(rec.samples.size(), 0.0);
    for (size_t k = 0; k < rec.samples.size(); ++k) {
      nees_sum[k] += rec.samples[k].nees;
      if (rec.samples[k].fused > 0 && std::isfinite(rec.samples[k].nis)) {
        nis_sum += rec.samples[k].nis;
        ++nis_n;
      }
    }
  }
  // Skip the first second: the filter starts from a guess (P₀ of docs/math.md §7)
  // with the true pose, which is not a sample of its own distribution.
  int inside = 0, counted = 0;
  double mean = 0.0;
  for (size_t k = 100; k < nees_sum.size(); ++k) {
    const double eps = nees_sum[k] / kRuns;
    inside += eps >= 2.36 && eps <= 3.72;
    mean += eps;
    ++counted;
  }
  mean /= counted;
  EXPECT_GE(static_cast<double>(inside) / counted, 0.80) << "mean NEES " << mean;
  EXPECT_GT(mean, 2.36);
  EXPECT_LT(mean, 3.72);
  const double nis_mean = nis_sum / nis_n;
  // 3 ± 4σ of the mean, σ = √(6/N): the filter's fixes are as surprising as it expects.
  EXPECT_NEAR(nis_mean, 3.0, 4.0 * std::sqrt(6.0 / nis_n) + 0.15) << nis_n << " fixes";
}

TEST(EstimationTest, ConsistentOverFiftySeededRuns) { ExpectConsistent(0.0); }

TEST(EstimationTest, ConsistentWithFiftyMillisecondsOfLatency) { ExpectConsistent(0.05); }

TEST(EstimationTest, BiasesConvergeOnATurningPath) {
  // True distance scales 1 + a_j = 1.002, 0.998 and L_true = L/(1 + g) with
  // L_true = 1.01 L, so g = 1/1.01 − 1. With little slip (0.1 % a tick) and
  // two laps they are learnt: within 3σ of the filter's own σ, and that σ far
  // below the prior (ekf.bias_prior: 0.005, 0.005, 0.02).
  // On one circle the wheel-distance ratio is constant and only two
  // combinations of the three biases are observable (docs/math.md §7.1
  // "Observability"): the figure-eight's changing curvature separates them.
  Scenario s = LoadScenarioFile(kRoot + "/scenarios/bench/ekf_figure_eight.yaml");
  s.events.clear();  // no blackout
  s.plant.wheel_slip_sigma = 0.001 * std::sqrt(10.0);
  s.params.ekf.slip_k = 0.001;
  const RunSummary r = RunLockstep(s, nullptr);
  const double truth[3] = {0.002, -0.002, 1.0 / 1.01 - 1.0};
  const double prior[3] = {0.005, 0.005, 0.02};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.final_bias[i], truth[i], 3.0 * r.final_bias_sigma[i]) << i;
    EXPECT_LT(r.final_bias_sigma[i], 0.1 * prior[i]) << i;
    EXPECT_LT(r.final_bias_sigma[i], 0.2 * std::abs(truth[i])) << i;  // resolved, not just bounded
  }
}

TEST(EstimationTest, OneMetreOutlierIsRejected) {
  Scenario s = Turning(0.0, 3);
  EventSpec outlier;
  outlier.type = EventType::kVisionOutlier;
  outlier.t_s = 4.0;
  outlier.offset = {1.0, 0.0, 0.0};
  s.events.push_back(outlier);
  Recorder rec;
  const RunSummary r = RunLockstep(s, &rec);
  EXPECT_EQ(r.vision_rejected, 1);
  EXPECT_EQ(r.vision_reinitialized, 0);
  // The estimate never jumped: its error stays at the filter's few-mm level.
  double worst = 0.0;
  for (const Sample& x : rec.samples) worst = std::max(worst, x.error_xy);
  EXPECT_LT(worst, 0.015);
}

TEST(EstimationTest, KidnapIsRecoveredWithinAFewFrames) {
  // Moved by 0.5 m at t = 4 s, unseen by odometry: the next fixes are far
  // outside the gate, the third in a row re-initialises the pose (docs/math.md §7),
  // so after 4 frames (4/30 s) plus a control period the estimate is back.
  Scenario s = Turning(0.0, 5);
  EventSpec kidnap;
  kidnap.type = EventType::kKidnap;
  kidnap.t_s = 4.0;
  kidnap.pose = {0.5, -0.5, 1.0};
  s.events.push_back(kidnap);
  Recorder rec;
  const RunSummary r = RunLockstep(s, &rec);
  EXPECT_GE(r.vision_reinitialized, 1);
  double error_at_4_2 = NAN;
  for (const Sample& x : rec.samples) {
    if (x.t >= 4.0 + 4.0 / 30.0 + 0.01 && std::isnan(error_at_4_2)) error_at_4_2 = x.error_xy;
  }
  EXPECT_LT(error_at_4_2, 0.02);  // 4σ of the camera's 5 mm
}

TEST(EstimationTest, BlackoutGrowsTheCovarianceAndTheFirstFixIsAccepted) {
  Scenario s = Turning(0.0, 9);
  EventSpec blackout;
  blackout.type = EventType::kVisionBlackout;
  blackout.t_s = 3.0;
  blackout.duration_s = 3.0;
  s.events.push_back(blackout);
  Recorder rec;
  const RunSummary r = RunLockstep(s, &rec);
  double p_start = NAN, p_end = NAN;
  bool first_after = false, first_accepted = false;
  for (const Sample& x : rec.samples) {
    if (x.t >= 3.05 && std::isnan(p_start)) p_start = x.p_trace;
    if (x.t < 6.0) p_end = x.p_trace;
    if (x.t >= 6.0 && !first_after && (x.fused + x.rejected) > 0) {
      first_after = true;
      first_accepted = x.fused > 0;
    }
    if (x.t > 3.1 && x.t < 6.0) {
      EXPECT_EQ(x.fused + x.rejected, 0) << x.t;  // blind
    }
  }
  EXPECT_GT(p_end, 4.0 * p_start);  // the variance grows with odometry alone
  EXPECT_TRUE(first_after);
  EXPECT_TRUE(first_accepted);  // the 99.9 % gate takes it (docs/math.md §7)
  EXPECT_EQ(r.vision_rejected, 0);
}

TEST(EstimationTest, HeadingNearPiNeverFlips) {
  // The chapter's Kalman simulation 2 drives at h = π: estimates on both
  // sides of the cut must stay close to the truth (the error is wrapped).
  Recorder rec;
  const RunSummary r =
      RunLockstep(LoadScenarioFile(kRoot + "/scenarios/chapter/kalman_2.yaml"), &rec);
  double worst = 0.0;
  for (const Sample& x : rec.samples) worst = std::max(worst, std::abs(x.error_h));
  EXPECT_LT(worst, 0.1);  // 5σ of the camera's 0.02 rad
  EXPECT_EQ(r.nonfinite_warnings, 0);
}

}  // namespace
}  // namespace diffctl
