// Tests of core/ekf.h: the bias-augmented EKF (docs/math.md §7.1) and the 3-state
// pose EKF (docs/math.md §7), the gate, re-initialisation, and latency-compensated
// fusion (docs/math.md §7.1 "Latency", §9). Every expected value is derived in a
// comment; tolerances state their reason (tests/core/test_util.h). Randomness
// is std::mt19937_64 with fixed seeds, so every run is the same.
#include "core/ekf.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include "core/params.h"
#include "core/types.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::AngleNear;
using test::kEps;
using test::Near;
using Vector6 = Ekf::Vector6;
using Matrix6 = Ekf::Matrix6;

constexpr DriveGeometry kGeometry{0.025, 0.07};  // R = 25 mm, L = 70 mm (docs/math.md §4)
constexpr double kTick_s = 0.01;                 // 10 ms control ticks (docs/math.md §7.1 tests)

// The estimation target's miscalibration (scenarios/bench/ekf_figure_eight.yaml):
// radii +0.2 % (left) and −0.2 % (right), the track 1 % wider than nominal. True distance = (1 + a_j) d_j, so a_L = 0.002,
// a_R = −0.002; L_true = L/(1 + g) = 1.01 L gives g = 1/1.01 − 1 = −0.00990099.
constexpr double kTrueAl = 0.002;
constexpr double kTrueAr = -0.002;
constexpr double kTrueG = 1.0 / 1.01 - 1.0;

// χ²-based bands of docs/math.md §7 "NEES": M·ε̄ ~ χ²_{3M}, 95 % band for M = 50.
constexpr double kNeesLo50 = 2.36;
constexpr double kNeesHi50 = 3.72;

// ---------------------------------------------------------- simulation ----

/// The true robot: the midpoint rule of docs/math.md §6 with the TRUE geometry, fed
/// by a (v, ω) path. It emits what the filter sees: nominal wheel distances
/// d_j = d̃_j/(1 + a_j) plus noise of variance Σ_u(d_j) (docs/math.md §7.1), and
/// camera fixes with R_v noise.
class TruthSim {
 public:
  TruthSim(const EkfParams& params, double a_l, double a_r, double g, const Pose2& start,
           std::uint64_t seed)
      : params_(params),
        a_l_(a_l),
        a_r_(a_r),
        track_true_m_(kGeometry.track_width_m / (1.0 + g)),
        pose_(start),
        prev_(start),
        rng_(seed) {}

  /// One tick of length T at (v, ω); returns the filter's (noisy, nominal) distances.
  WheelPair<double> Step(double v_mps, double w_radps, double tick_s) {
    true_l_ = (v_mps - 0.5 * w_radps * track_true_m_) * tick_s;  // d̃_L
    true_r_ = (v_mps + 0.5 * w_radps * track_true_m_) * tick_s;  // d̃_R
    prev_ = pose_;
    pose_ = Advance(prev_, 1.0);
    const double nom_l = true_l_ / (1.0 + a_l_), nom_r = true_r_ / (1.0 + a_r_);
    const Eigen::Vector2d var = Ekf::InputVariance(params_, nom_l, nom_r);
    return {nom_l + std::sqrt(var(0)) * normal_(rng_), nom_r + std::sqrt(var(1)) * normal_(rng_)};
  }
  /// The true pose at the fraction α of the last tick (constant wheel speeds over it).
  Pose2 AtFraction(double alpha) const { return Advance(prev_, alpha); }
  /// A camera fix of `truth` with R_v noise, stamped t_s.
  PoseFix Fix(double t_s, const Pose2& truth) {
    return {t_s,
            {truth.x + params_.vision_sigma_xy_m * normal_(rng_),
             truth.y + params_.vision_sigma_xy_m * normal_(rng_),
             WrapAngle(truth.h + params_.vision_sigma_h_rad * normal_(rng_))}};
  }
  const Pose2& pose() const { return pose_; }
  std::mt19937_64& rng() { return rng_; }

 private:
  Pose2 Advance(const Pose2& p, double alpha) const {
    const double dd = 0.5 * alpha * (true_l_ + true_r_);
    const double dh = alpha * (true_r_ - true_l_) / track_true_m_;
    const double phi = p.h + 0.5 * dh;
    return {p.x + dd * std::cos(phi), p.y + dd * std::sin(phi), WrapAngle(p.h + dh)};
  }

  EkfParams params_;
  double a_l_, a_r_, track_true_m_;
  double true_l_ = 0.0, true_r_ = 0.0;
  Pose2 pose_, prev_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// The turning path of the consistency tests: v = 0.3 m/s, ω = 0.9 sin(0.35 t).
Twist2 TurningPath(double t_s) { return {0.3, 0.9 * std::sin(0.35 * t_s)}; }
Twist2 StraightPath(double) { return {0.3, 0.0}; }

struct RunSpec {
  EkfModel model = EkfModel::kBias;
  Twist2 (*path)(double) = TurningPath;
  int ticks = 400;
  int fix_every = 3;
  int delay_ticks = 0;            // fixes arrive this many ticks after capture
  double capture_fraction = 1.0;  // capture at t_{k−1} + fraction·T (1: at the tick)
  bool random_biases = true;      // truth biases drawn from the filter's prior (else the target's)
};

struct RunResult {
  std::vector<double> nees;  // per tick, after the tick's Predict and fusions
  std::vector<double> nis;   // accepted (gated) fixes
  std::array<double, 3> bias{};
  std::array<double, 3> bias_true{};
  Matrix6 p_final = Matrix6::Zero();
  int outcomes_other = 0;  // anything but kAccepted/kInitialized
};

/// One seeded run: truth start drawn from N(x̂₀, P₀,pose) and biases from the prior,
/// so that the filter's initial P is the truth's initial error covariance.
RunResult Run(const RunSpec& spec, std::uint64_t seed) {
  EkfParams params;
  params.model = spec.model;
  std::mt19937_64 init_rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> n01(0.0, 1.0);
  double a_l = kTrueAl, a_r = kTrueAr, g = kTrueG;
  if (spec.model == EkfModel::kPose) {
    a_l = a_r = g = 0.0;  // the 3-state filter assumes the nominal geometry
  } else if (spec.random_biases) {
    a_l = params.bias_prior[0] * n01(init_rng);
    a_r = params.bias_prior[1] * n01(init_rng);
    g = params.bias_prior[2] * n01(init_rng);
  }
  // P₀,pose = diag(0.01², 0.01², 0.05²) (docs/math.md §7).
  const Pose2 start{0.01 * n01(init_rng), 0.01 * n01(init_rng), 0.05 * n01(init_rng)};
  TruthSim sim(params, a_l, a_r, g, start, seed);
  Ekf ekf(params, kGeometry, kTick_s);
  ekf.Reset(Pose2{}, 0.0);

  RunResult r;
  r.bias_true = {a_l, a_r, g};
  std::deque<PoseFix> pending;
  for (int k = 1; k <= spec.ticks; ++k) {
    const double t = k * kTick_s;
    const Twist2 u = spec.path(t - kTick_s);
    ekf.Predict(t, sim.Step(u.v, u.w, kTick_s));
    if (k % spec.fix_every == 0) {
      const double t_c = t - kTick_s + spec.capture_fraction * kTick_s;
      pending.push_back(sim.Fix(t_c, sim.AtFraction(spec.capture_fraction)));
    }
    // Deliver fixes whose delay has passed (captured ≥ delay ticks ago).
    while (!pending.empty() && pending.front().t_s <= t - spec.delay_ticks * kTick_s + 1e-9) {
      const FixOutcome o = ekf.Fuse(pending.front());
      pending.pop_front();
      if (o == FixOutcome::kAccepted) {
        r.nis.push_back(ekf.last_nis());
      } else if (o != FixOutcome::kInitialized) {
        ++r.outcomes_other;
      }
    }
    r.nees.push_back(ekf.Nees(sim.pose()));
  }
  r.bias = ekf.bias();
  r.p_final = ekf.covariance();
  return r;
}

struct Consistency {
  double mean_nees = 0.0;       // over all ticks and runs
  double band_fraction = 0.0;   // ticks whose run-averaged NEES is inside the band
  double above_fraction = 0.0;  // ... above it (overconfidence)
  double mean_nis = 0.0;        // over all accepted fixes
  double nis_half_band = 0.0;   // 1.96·√(6/N): 95 % band of the mean of N χ²₃ samples
  int nis_count = 0;
  int outcomes_other = 0;
  double mean_var_g = 0.0;  // final P(g, g), averaged
};

Consistency MonteCarlo(const RunSpec& spec, int runs, std::uint64_t seed0) {
  std::vector<double> sum(spec.ticks, 0.0);
  Consistency c;
  double nis_sum = 0.0;
  for (int m = 0; m < runs; ++m) {
    const RunResult r = Run(spec, seed0 + 7919 * m);
    for (int k = 0; k < spec.ticks; ++k) sum[k] += r.nees[k];
    for (double d2 : r.nis) nis_sum += d2;
    c.nis_count += static_cast<int>(r.nis.size());
    c.outcomes_other += r.outcomes_other;
    c.mean_var_g += r.p_final(5, 5) / runs;
  }
  int inside = 0, above = 0;
  for (int k = 0; k < spec.ticks; ++k) {
    const double mean_k = sum[k] / runs;
    c.mean_nees += mean_k / spec.ticks;
    if (mean_k >= kNeesLo50 && mean_k <= kNeesHi50) ++inside;
    if (mean_k > kNeesHi50) ++above;
  }
  c.band_fraction = static_cast<double>(inside) / spec.ticks;
  c.above_fraction = static_cast<double>(above) / spec.ticks;
  c.mean_nis = nis_sum / c.nis_count;
  c.nis_half_band = 1.96 * std::sqrt(6.0 / c.nis_count);
  return c;
}

void Report(const char* name, const Consistency& c) {
  std::printf(
      "[%s] mean NEES %.3f, %.1f %% of ticks in [%.2f, %.2f], mean NIS %.3f ± %.3f (N = %d)"
      ", other outcomes %d\n",
      name, c.mean_nees, 100.0 * c.band_fraction, kNeesLo50, kNeesHi50, c.mean_nis, c.nis_half_band,
      c.nis_count, c.outcomes_other);
}

// ------------------------------------------------------------- helpers ----

/// Central differences of f along direction i of the state; heading differenced with wrap.
template <typename F>
Eigen::Vector3d CentralPoseDiff(F f, double step) {
  const Eigen::Vector3d plus = f(step), minus = f(-step);
  Eigen::Vector3d d = (plus - minus) / (2.0 * step);
  d(2) = WrapAngle(plus(2) - minus(2)) / (2.0 * step);
  return d;
}

/// Checks F = ∂f/∂X and G = ∂f/∂d of the 6-state model (and the 3-state one, whose
/// Jacobians must equal the a = g = 0 restriction) against central differences.
void CheckJacobians(const Vector6& x, double d_l, double d_r, const char* where) {
  SCOPED_TRACE(where);
  // Step 1e-6: truncation ~h²·|f'''|/6 ≲ 1e-12·200 (f''' ~ 1/L²) and roundoff
  // ~ε·|f|/h ≲ 2e-16·4/1e-6 ≈ 1e-9 (|x| ≤ ~4 m); tolerance 1e-8 covers both.
  constexpr double kStep = 1e-6;
  constexpr double kTol = 1e-8;
  const Matrix6 f = Ekf::JacobianState(x, d_l, d_r, kGeometry);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d fd = CentralPoseDiff(
        [&](double h) {
          Vector6 xi = x;
          xi(i) += h;
          return Eigen::Vector3d(Ekf::PredictState(xi, d_l, d_r, kGeometry).head<3>());
        },
        kStep);
    for (int r = 0; r < 3; ++r) {
      EXPECT_TRUE(Near(f(r, i), fd(r), {.abs = kTol})) << "F(" << r << "," << i << ")";
    }
    // The bias rows of F are [0, I₃]: the biases are constant (docs/math.md §7.1).
    for (int r = 3; r < 6; ++r) EXPECT_TRUE(Near(f(r, i), r == i ? 1.0 : 0.0, {.abs = 0.0}));
  }
  const Ekf::Matrix62 g = Ekf::JacobianInput(x, d_l, d_r, kGeometry);
  for (int j = 0; j < 2; ++j) {
    const Eigen::Vector3d fd = CentralPoseDiff(
        [&](double h) {
          return Eigen::Vector3d(
              Ekf::PredictState(x, d_l + (j == 0 ? h : 0.0), d_r + (j == 1 ? h : 0.0), kGeometry)
                  .head<3>());
        },
        kStep);
    for (int r = 0; r < 3; ++r) {
      EXPECT_TRUE(Near(g(r, j), fd(r), {.abs = kTol})) << "G(" << r << "," << j << ")";
    }
    for (int r = 3; r < 6; ++r) EXPECT_TRUE(Near(g(r, j), 0.0, {.abs = 0.0}));
  }
  // The 3-state model (docs/math.md §7) at the same pose.
  const Eigen::Vector3d p = x.head<3>();
  const Eigen::Matrix3d a = Ekf::JacobianPoseState(p, d_l, d_r, kGeometry);
  const Ekf::Matrix32 w_ju = Ekf::JacobianPoseInput(p, d_l, d_r, kGeometry);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d fd = CentralPoseDiff(
        [&](double h) {
          Eigen::Vector3d pi = p;
          pi(i) += h;
          return Ekf::PredictPose(pi, d_l, d_r, kGeometry);
        },
        kStep);
    for (int r = 0; r < 3; ++r) {
      EXPECT_TRUE(Near(a(r, i), fd(r), {.abs = kTol})) << "A(" << r << "," << i << ")";
    }
  }
  for (int j = 0; j < 2; ++j) {
    const Eigen::Vector3d fd = CentralPoseDiff(
        [&](double h) {
          return Ekf::PredictPose(p, d_l + (j == 0 ? h : 0.0), d_r + (j == 1 ? h : 0.0), kGeometry);
        },
        kStep);
    for (int r = 0; r < 3; ++r) {
      EXPECT_TRUE(Near(w_ju(r, j), fd(r), {.abs = kTol})) << "WJu(" << r << "," << j << ")";
    }
  }
}

bool IsSymmetricPositiveDefinite(const Matrix6& p, int active) {
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      if (p(i, j) != p(j, i)) return false;  // Symmetrize makes P exactly symmetric
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(p.topLeftCorner(active, active));
  return eig.eigenvalues().minCoeff() > 0.0;
}

/// A filter that has been running with on-time fixes for `ticks` on the turning path.
struct Running {
  EkfParams params;
  TruthSim sim;
  Ekf ekf;
  int k = 0;
  explicit Running(std::uint64_t seed, EkfParams p = {})
      : params(p), sim(p, kTrueAl, kTrueAr, kTrueG, Pose2{}, seed), ekf(p, kGeometry, kTick_s) {
    ekf.Reset(Pose2{}, 0.0);
  }
  double now() const { return k * kTick_s; }
  /// Advances `n` ticks; a fix every 3rd tick when `fixes`.
  void Advance(int n, bool fixes, Twist2 (*path)(double) = TurningPath) {
    for (int i = 0; i < n; ++i) {
      const Twist2 u = path(now());
      ++k;
      ekf.Predict(now(), sim.Step(u.v, u.w, kTick_s));
      if (fixes && k % 3 == 0) ekf.Fuse(sim.Fix(now(), sim.pose()));
    }
  }
};

// ------------------------------------------------------------ χ²₃ gate ----

TEST(EkfTest, ChiSquareQuantileMatchesTables) {
  // Tables of χ²₃: 0.95 → 7.8147, 0.99 → 11.3449, 0.999 → 16.2662 (docs/math.md §7: 16.27).
  // Tolerance 5e-5: the tables' last digit; the bisection itself is good to ~1e-12.
  EXPECT_TRUE(Near(ChiSquare3Quantile(0.95), 7.8147, {.abs = 5e-5}));
  EXPECT_TRUE(Near(ChiSquare3Quantile(0.99), 11.3449, {.abs = 5e-5}));
  EXPECT_TRUE(Near(ChiSquare3Quantile(0.999), 16.2662, {.abs = 5e-5}));
  // The CDF at the quantile gives p back (bisection to 1e-13 relative, F' ≤ 0.25).
  for (double p : {0.5, 0.9, 0.999, 0.99999}) {
    EXPECT_TRUE(Near(ChiSquare3Cdf(ChiSquare3Quantile(p)), p, {.abs = 1e-11}));
  }
  // Closed form at x = 3 (the mean): erf(√1.5) − √(6/π)e^(−1.5) = 0.60837482...
  EXPECT_TRUE(Near(ChiSquare3Cdf(3.0), 0.608374823728911, {.abs = 1e-14}));
  const Ekf ekf(EkfParams{}, kGeometry, kTick_s);
  EXPECT_TRUE(Near(ekf.gate_threshold(), 16.27, {.abs = 0.005}));  // docs/math.md's rounding
}

TEST(EkfTest, ConstructorRejectsBadConfiguration) {
  EkfParams p;
  EXPECT_THROW(Ekf(p, kGeometry, 0.0), std::invalid_argument);
  EXPECT_THROW(Ekf(p, {0.025, 0.0}, kTick_s), std::invalid_argument);
  p.gate_probability = 1.0;
  EXPECT_THROW(Ekf(p, kGeometry, kTick_s), std::invalid_argument);
  p = {};
  p.vision_sigma_xy_m = 0.0;
  EXPECT_THROW(Ekf(p, kGeometry, kTick_s), std::invalid_argument);
  p = {};
  p.slip_k = -1.0;
  EXPECT_THROW(Ekf(p, kGeometry, kTick_s), std::invalid_argument);
  // Ring size: ceil(0.5/0.01) + 2 = 52 entries.
  EXPECT_EQ(Ekf(EkfParams{}, kGeometry, kTick_s).history_capacity(), 52);
}

// ----------------------------------------------------------- the model ----

TEST(EkfTest, PredictStateHandComputed) {
  // Straight, nominal: d_L = d_R = 0.01 → Δd = 0.01, Δh = 0: x = 0.01 m exactly (0.5·0.02).
  Vector6 x = Vector6::Zero();
  Vector6 next = Ekf::PredictState(x, 0.01, 0.01, kGeometry);
  EXPECT_TRUE(Near(next(0), 0.01, {.abs = kEps}));
  EXPECT_TRUE(Near(next(1), 0.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(next(2), 0.0, {.abs = 0.0}));
  // a_L = a_R = 0.1: d̃ = 0.011 each, x = 0.011 m (a few roundings of 0.011: 4 ulp).
  x(3) = x(4) = 0.1;
  next = Ekf::PredictState(x, 0.01, 0.01, kGeometry);
  EXPECT_TRUE(Near(next(0), 0.011, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(next(3), 0.1, {.abs = 0.0}));  // biases are carried unchanged
  // Spin with g = 0.5: Δd = 0, Δh = 1.5·(0.01 − (−0.01))/0.07 = 0.3/0.7 = 0.428571... rad.
  x = Vector6::Zero();
  x(5) = 0.5;
  next = Ekf::PredictState(x, -0.01, 0.01, kGeometry);
  EXPECT_TRUE(Near(next(2), 0.3 / 0.7, {.rel = 8 * kEps}));
  EXPECT_TRUE(Near(next(0), 0.0, {.abs = kEps}));
  // Arc: h = 0, d_L = 0.01, d_R = 0.03 → Δd = 0.02, Δh = 0.02/0.07 = 2/7, φ = 1/7:
  // x = 0.02 cos(1/7), y = 0.02 sin(1/7) (midpoint rule, docs/math.md §6 eq. 28).
  next = Ekf::PredictState(Vector6::Zero(), 0.01, 0.03, kGeometry);
  EXPECT_TRUE(Near(next(0), 0.02 * std::cos(1.0 / 7.0), {.abs = 1e-17}));
  EXPECT_TRUE(Near(next(1), 0.02 * std::sin(1.0 / 7.0), {.abs = 1e-17}));
  EXPECT_TRUE(Near(next(2), 2.0 / 7.0, {.rel = 8 * kEps}));
  // Heading wraps: h = π − 0.01 turning +0.02 rad lands at −π + 0.01.
  x = Vector6::Zero();
  x(2) = kPi - 0.01;
  next = Ekf::PredictState(x, -0.0007, 0.0007, kGeometry);  // Δh = 0.0014/0.07 = 0.02
  EXPECT_LT(next(2), 0.0);
  EXPECT_TRUE(AngleNear(next(2), -kPi + 0.01, {.abs = 1e-15}));
}

TEST(EkfTest, JacobiansMatchFiniteDifferences) {
  // Identity state, a typical tick (3 mm and 4 mm).
  CheckJacobians(Vector6::Zero(), 0.003, 0.004, "identity");
  // Near-zero and zero motion: W keeps its direction columns, A → I.
  CheckJacobians(Vector6::Zero(), 1e-12, -1e-12, "near zero");
  CheckJacobians(Vector6::Zero(), 0.0, 0.0, "zero");
  // Headings at the cut, with turns crossing it either way.
  for (double h : {kPi - 1e-9, -kPi + 1e-9, -kPi}) {
    Vector6 x = Vector6::Zero();
    x << 0.3, -0.2, h, 0.01, -0.02, 0.05;
    CheckJacobians(x, -0.002, 0.002, "h near ±π, CCW");
    CheckJacobians(x, 0.002, -0.002, "h near ±π, CW");
  }
  // Random states: |x|, |y| ≤ 2 m, any heading, biases of a few %, ticks up to 2 cm.
  std::mt19937_64 rng(0xeef0'0001);
  std::uniform_real_distribution<double> pos(-2.0, 2.0), head(-kPi, kPi), bias(-0.05, 0.05),
      dist(-0.02, 0.02);
  for (int i = 0; i < 200; ++i) {
    Vector6 x;
    x << pos(rng), pos(rng), head(rng), bias(rng), bias(rng), 2.0 * bias(rng);
    CheckJacobians(x, dist(rng), dist(rng), "random");
  }
}

TEST(EkfTest, PredictedCovarianceIsTheDenseProduct) {
  // The structured prediction (block form, A's sparse heading column) equals
  // docs/math.md §7.1's dense P⁻ = F P Fᵀ + G Σ_u Gᵀ + Q, for both models, from a
  // P with pose-bias correlations (after fixes on a turning path).
  for (EkfModel model : {EkfModel::kBias, EkfModel::kPose}) {
    EkfParams params;
    params.model = model;
    Ekf ekf(params, kGeometry, kTick_s);
    ekf.Reset(Pose2{0.1, -0.2, 0.3}, 0.0);
    for (int k = 1; k <= 60; ++k) {
      ekf.Predict(k * kTick_s, {0.002 + 0.0001 * k, 0.004});
      if (k % 7 == 0) ekf.Fuse({k * kTick_s, Pose2{ekf.state()(0) + 0.001, ekf.state()(1), ekf.state()(2)}});
    }
    const Vector6 x = ekf.state();
    const Matrix6 p = ekf.covariance();
    const double d_l = 0.003, d_r = -0.002;  // a turn
    ekf.Predict(61 * kTick_s, {d_l, d_r});
    const Matrix6 f = Ekf::JacobianState(x, d_l, d_r, kGeometry);
    const Ekf::Matrix62 g = Ekf::JacobianInput(x, d_l, d_r, kGeometry);
    const Eigen::Vector2d sigma_u = Ekf::InputVariance(params, d_l, d_r);
    Matrix6 expected = g * sigma_u.asDiagonal() * g.transpose();
    if (model == EkfModel::kBias) {
      expected += f * p * f.transpose();
      for (int i = 3; i < 6; ++i) expected(i, i) += params.bias_walk * params.bias_walk;
    } else {
      // The 3-state filter: the pose block only, F's pose block.
      expected.topLeftCorner<3, 3>() +=
          f.topLeftCorner<3, 3>() * p.topLeftCorner<3, 3>() * f.topLeftCorner<3, 3>().transpose();
      expected.bottomRows<3>().setZero();
      expected.rightCols<3>().setZero();
    }
    for (int i = 0; i < 3; ++i) expected(i, i) += params.process_noise * params.process_noise;
    const double scale = p.cwiseAbs().maxCoeff();
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) {
        EXPECT_TRUE(Near(ekf.covariance()(i, j), expected(i, j), {.abs = 1e-14 * scale}))
            << (model == EkfModel::kBias ? "bias" : "pose") << " P(" << i << "," << j << ")";
      }
    }
  }
}

TEST(EkfTest, PoseModelIsTheBiasModelAtZeroBias) {
  // docs/math.md §7.1 reduces to §7 at a = g = 0: the same f, A and W·J_u
  // (J_u = [[½, ½], [−1/L, 1/L]]).
  const Eigen::Vector3d p(0.4, -1.1, 2.5);
  Vector6 x = Vector6::Zero();
  x.head<3>() = p;
  const Eigen::Vector3d f3 = Ekf::PredictPose(p, 0.004, 0.006, kGeometry);
  const Vector6 f6 = Ekf::PredictState(x, 0.004, 0.006, kGeometry);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(Near(f3(i), f6(i), {.abs = 0.0}));  // same arithmetic
  // W·J_u at Δd = 0.005, φ = 2.5 + 0.002/0.07/2: row h = (−1/L, 1/L) = (−14.2857, 14.2857).
  const Ekf::Matrix32 g = Ekf::JacobianPoseInput(p, 0.004, 0.006, kGeometry);
  EXPECT_TRUE(Near(g(2, 0), -1.0 / 0.07, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(g(2, 1), 1.0 / 0.07, {.rel = 4 * kEps}));
  const double phi = 2.5 + 0.5 * 0.002 / 0.07;
  // Row x = ½cos φ ∓ ½Δd sin φ/L (from W·J_u); a few roundings of O(1): 1e-15.
  EXPECT_TRUE(
      Near(g(0, 0), 0.5 * std::cos(phi) + 0.5 * 0.005 * std::sin(phi) / 0.07, {.abs = 1e-15}));
  EXPECT_TRUE(
      Near(g(0, 1), 0.5 * std::cos(phi) - 0.5 * 0.005 * std::sin(phi) / 0.07, {.abs = 1e-15}));
}

TEST(EkfTest, ZeroLengthTickAddsOnlyTheNoiseFloor) {
  // T = 0, d = 0 at h = 0: W = [[1, 0], [0, 0], [0, 1]], J_u = [[½, ½], [−1/L, 1/L]], Σ_u = σ₀² I
  // (k_s d² = k_d|d| = 0). So Var Δd = σ₀²/2 and Var Δh = 2σ₀²/L²; Q ∝ T = 0:
  //   P_xx += σ₀²/2 = 4.5e-10, P_yy += 0, P_hh += 2·9e-10/0.0049 = 3.6735e-7; biases unchanged.
  Ekf ekf(EkfParams{}, kGeometry, kTick_s);
  ekf.Reset(Pose2{}, 1.0);
  const Matrix6 before = ekf.covariance();
  ekf.Predict(1.0, {0.0, 0.0});
  const Matrix6 after = ekf.covariance();
  const double s02 = 3e-5 * 3e-5;
  // Tolerances: 1e-20 m² is ~1e-16 of the 1e-4 m² entries (one rounding of the sum).
  EXPECT_TRUE(Near(after(0, 0) - before(0, 0), s02 / 2.0, {.abs = 1e-19}));
  EXPECT_TRUE(Near(after(1, 1) - before(1, 1), 0.0, {.abs = 1e-19}));
  EXPECT_TRUE(Near(after(2, 2) - before(2, 2), 2.0 * s02 / (0.07 * 0.07), {.abs = 1e-17}));
  EXPECT_TRUE(Near(after(5, 5), before(5, 5), {.abs = 0.0}));  // q_g²·0/0.01 = 0
  EXPECT_TRUE(IsFinite(ekf.pose()));
  EXPECT_TRUE(Near(ekf.pose().x, 0.0, {.abs = 0.0}));
  // A tick that runs backwards is a zero-length tick: time stays at 1.0 s.
  ekf.Predict(0.5, {0.0, 0.0});
  EXPECT_TRUE(Near(ekf.last_time_s(), 1.0, {.abs = 0.0}));
  // Non-finite odometry is made safe and counted.
  ekf.Predict(std::numeric_limits<double>::quiet_NaN(), {std::nan(""), 0.001});
  EXPECT_EQ(ekf.counters().nonfinite_odometry, 1);
  EXPECT_TRUE(IsFinite(ekf.pose()));
  EXPECT_TRUE(IsSymmetricPositiveDefinite(ekf.covariance(), 6));
}

TEST(EkfTest, ResetAndFirstFix) {
  // Reset: P = blkdiag(0.01², 0.01², 0.05², 0.005², 0.005², 0.02²) (docs/math.md §7, §7.1 P₀).
  Ekf ekf(EkfParams{}, kGeometry, kTick_s);
  ekf.Reset({1.0, 2.0, 3.5}, 5.0);  // h = 3.5 wraps to 3.5 − 2π
  EXPECT_TRUE(AngleNear(ekf.pose().h, 3.5, {.abs = 4 * kEps}));
  EXPECT_LT(ekf.pose().h, kPi);
  const double expected_diag[6] = {1e-4, 1e-4, 2.5e-3, 2.5e-5, 2.5e-5, 4e-4};
  for (int i = 0; i < 6; ++i) {
    EXPECT_TRUE(Near(ekf.covariance()(i, i), expected_diag[i], {.rel = 4 * kEps}));
  }
  EXPECT_FALSE(ekf.initialized_from_fix());
  // The first fix sets x̂_pose = z and P_pose = R_v = diag(0.005², 0.005², 0.02²), ungated,
  // even 10 m away.
  EXPECT_EQ(ekf.Fuse({5.0, {11.0, -3.0, 0.5}}), FixOutcome::kInitialized);
  EXPECT_TRUE(ekf.initialized_from_fix());
  EXPECT_TRUE(Near(ekf.pose().x, 11.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(ekf.pose().y, -3.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(ekf.pose().h, 0.5, {.abs = 0.0}));
  EXPECT_TRUE(Near(ekf.pose_covariance()(0, 0), 2.5e-5, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(ekf.pose_covariance()(2, 2), 4e-4, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(ekf.covariance()(0, 3), 0.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(ekf.covariance()(3, 3), 2.5e-5, {.rel = 4 * kEps}));  // bias prior kept
  // The pose model has no bias covariance at all.
  EkfParams pose_params;
  pose_params.model = EkfModel::kPose;
  Ekf pose_ekf(pose_params, kGeometry, kTick_s);
  EXPECT_TRUE(Near(pose_ekf.covariance().bottomRightCorner<3, 3>().norm(), 0.0, {.abs = 0.0}));
}

// ------------------------------------------------------- consistency ----

TEST(EkfTest, BiasModelConsistentOverFiftyRuns) {
  // docs/math.md §7 "NEES": over M = 50 runs the per-tick mean NEES lies in [2.36, 3.72] for 95 %
  // of ticks if consistent (ticks are correlated, so we ask ≥ 90 %); the mean NIS of N accepted
  // fixes is 3 ± 1.96·√(6/N) (N·NIS̄ ~ χ²_{3N}). Truth biases drawn from the prior.
  RunSpec spec;
  const Consistency c = MonteCarlo(spec, 50, 1000);
  Report("bias, on time", c);
  EXPECT_GE(c.band_fraction, 0.90);
  EXPECT_TRUE(Near(c.mean_nees, 3.0, {.abs = 0.36}));  // half the band width of one tick
  EXPECT_TRUE(Near(c.mean_nis, 3.0, {.abs = c.nis_half_band}));
  // A consistent filter rejects a valid fix with probability 0.001: ~0.001·N expected.
  EXPECT_LE(c.outcomes_other, 0.003 * c.nis_count + 3);
}

TEST(EkfTest, BiasModelConsistentWithTheTargetsBiases) {
  // The target's fixed miscalibration (+0.2 %, −0.2 %, 1 %) instead of prior draws: the prior
  // is wider than the truth's bias error, so NEES may sit low early, but must stay in band.
  // With M = 500 (three seed sets) the mean NEES is 2.80–2.86 here against 2.97–3.09 with prior
  // draws: the filter is slightly conservative, never overconfident. So: few ticks above the
  // band (≤ 2.5 %, the band's own upper tail), ≥ 80 % inside, mean NIS in its band.
  RunSpec spec;
  spec.random_biases = false;
  const Consistency c = MonteCarlo(spec, 50, 2000);
  Report("bias, target biases", c);
  std::printf("[bias, target biases] %.1f %% of ticks above the band\n", 100.0 * c.above_fraction);
  EXPECT_GE(c.band_fraction, 0.80);
  EXPECT_LE(c.above_fraction, 0.025);
  EXPECT_TRUE(Near(c.mean_nis, 3.0, {.abs = c.nis_half_band}));
}

TEST(EkfTest, BiasModelConsistentWithFiftyMsLatency) {
  // Fixes captured at t_{k−1} + 0.6 T (between ticks) and delivered 5 ticks (50 ms) later,
  // fused at capture time (docs/math.md §7.1 "Latency"): the same bands as on time.
  RunSpec spec;
  spec.delay_ticks = 5;
  spec.capture_fraction = 0.6;
  const Consistency c = MonteCarlo(spec, 50, 3000);
  Report("bias, 50 ms late", c);
  EXPECT_GE(c.band_fraction, 0.90);
  EXPECT_TRUE(Near(c.mean_nees, 3.0, {.abs = 0.36}));
  EXPECT_TRUE(Near(c.mean_nis, 3.0, {.abs = c.nis_half_band}));
}

TEST(EkfTest, PoseModelConsistentWithNominalGeometry) {
  // The 3-state filter of docs/math.md §7 on a robot whose geometry is nominal (its assumption).
  RunSpec spec;
  spec.model = EkfModel::kPose;
  const Consistency c = MonteCarlo(spec, 50, 4000);
  Report("pose, on time", c);
  EXPECT_GE(c.band_fraction, 0.90);
  EXPECT_TRUE(Near(c.mean_nis, 3.0, {.abs = c.nis_half_band}));
}

TEST(EkfTest, StraightPathKeepsTheUnobservablePrior) {
  // docs/math.md §7.1 "Observability": on a straight line g is (to first order) unobservable —
  // ∂Δh/∂g = (d̃_R − d̃_L)/L ≈ 0 — so P_gg keeps about its prior 0.02² = 4e-4, while a_L, a_R
  // shrink; NEES stays in band.
  RunSpec spec;
  spec.path = StraightPath;
  const Consistency c = MonteCarlo(spec, 50, 5000);
  Report("bias, straight", c);
  std::printf("[bias, straight] mean final P_gg %.3e (prior 4e-4)\n", c.mean_var_g);
  EXPECT_GE(c.band_fraction, 0.90);
  EXPECT_TRUE(Near(c.mean_var_g, 4e-4, {.rel = 0.1}));
}

TEST(EkfTest, BiasesConvergeOnATurningPath) {
  // 60 s on the turning path with the target's biases: each estimate within 3σ of the truth,
  // and σ well below the prior (0.005, 0.005, 0.02) — they are observable when turning.
  for (std::uint64_t seed : {11u, 12u, 13u, 14u, 15u}) {
    Running r(seed);
    r.Advance(6000, /*fixes=*/true);
    const std::array<double, 3> b = r.ekf.bias();
    const double truth[3] = {kTrueAl, kTrueAr, kTrueG};
    const double prior[3] = {0.005, 0.005, 0.02};
    for (int i = 0; i < 3; ++i) {
      const double sigma = std::sqrt(r.ekf.covariance()(3 + i, 3 + i));
      std::printf("[bias convergence seed %d] %s: %.5f (true %.5f) σ %.2e, |err|/σ %.2f\n",
                  static_cast<int>(seed),
                  i == 0   ? "a_L"
                  : i == 1 ? "a_R"
                           : "g",
                  b[i], truth[i], sigma, std::abs(b[i] - truth[i]) / sigma);
      EXPECT_TRUE(Near(b[i], truth[i], {.abs = 3.0 * sigma})) << "bias " << i;
      EXPECT_LT(sigma, 0.2 * prior[i]) << "bias " << i;
    }
  }
}

// -------------------------------------------------- gate and reinit ----

TEST(EkfTest, OutlierIsRejectedAndStateUnchanged) {
  Running r(21);
  r.Advance(150, true);
  const Pose2 before = r.ekf.pose();
  const Matrix6 p_before = r.ekf.covariance();
  const Vector6 x_before = r.ekf.state();
  // 1 m off in x: d² ≈ 1²/(P_xx + 0.005²) ≥ 1/5e-5 = 2e4 ≫ 16.27.
  PoseFix far = r.sim.Fix(r.now(), r.sim.pose());
  far.pose.x += 1.0;
  EXPECT_EQ(r.ekf.Fuse(far), FixOutcome::kRejected);
  EXPECT_GT(r.ekf.last_nis(), 1e4);
  EXPECT_EQ(r.ekf.counters().rejected, 1);
  // Kalman bypass: nothing is touched, so equality is exact (no arithmetic happened).
  for (int i = 0; i < 6; ++i) {
    EXPECT_TRUE(Near(r.ekf.state()(i), x_before(i), {.abs = 0.0}));
    for (int j = 0; j < 6; ++j) {
      EXPECT_TRUE(Near(r.ekf.covariance()(i, j), p_before(i, j), {.abs = 0.0}));
    }
  }
  EXPECT_TRUE(Near(r.ekf.pose().x, before.x, {.abs = 0.0}));
  // The same for a late outlier (found in the ring, fractional tick): still no change.
  far.t_s = r.now() - 0.045;
  EXPECT_EQ(r.ekf.Fuse(far), FixOutcome::kRejected);
  EXPECT_TRUE(Near(r.ekf.state()(0), x_before(0), {.abs = 0.0}));
  // A good fix afterwards is accepted and breaks the streak.
  EXPECT_EQ(r.ekf.Fuse(r.sim.Fix(r.now(), r.sim.pose())), FixOutcome::kAccepted);
}

TEST(EkfTest, KidnapReinitialisesOnTheThirdFarFix) {
  Running r(22);
  r.Advance(150, true);
  const std::array<double, 3> bias_before = r.ekf.bias();
  // The robot is carried 0.8 m away and turned by 1 rad: three fixes there.
  const Pose2 moved{r.sim.pose().x + 0.8, r.sim.pose().y - 0.3, WrapAngle(r.sim.pose().h + 1.0)};
  FixOutcome o[3];
  for (int i = 0; i < 3; ++i) {
    r.Advance(3, false);
    o[i] = r.ekf.Fuse({r.now(), moved});
  }
  EXPECT_EQ(o[0], FixOutcome::kRejected);
  EXPECT_EQ(o[1], FixOutcome::kRejected);
  EXPECT_EQ(o[2], FixOutcome::kReinitialized);
  EXPECT_EQ(r.ekf.counters().reinitialized, 1);
  EXPECT_EQ(r.ekf.counters().rejected, 2);
  // x̂_pose = z exactly, P_pose = R_v, cross terms 0, biases kept (docs/math.md §7.1).
  EXPECT_TRUE(Near(r.ekf.pose().x, moved.x, {.abs = 0.0}));
  EXPECT_TRUE(Near(r.ekf.pose().y, moved.y, {.abs = 0.0}));
  EXPECT_TRUE(Near(r.ekf.pose().h, moved.h, {.abs = 0.0}));
  EXPECT_TRUE(Near(r.ekf.pose_covariance()(0, 0), 2.5e-5, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(r.ekf.pose_covariance()(0, 2), 0.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(r.ekf.pose_covariance()(2, 2), 4e-4, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(r.ekf.covariance().topRightCorner<3, 3>().norm(), 0.0, {.abs = 0.0}));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(Near(r.ekf.bias()[i], bias_before[i], {.abs = 0.0}));
}

TEST(EkfTest, FirstFixAfterAThreeSecondGapIsAccepted) {
  // docs/math.md §7 "Gate": a 99 % gate rejected valid post-dropout fixes; 99.9 % must not. Over 20
  // seeds the first fix after 3 s without fixes is accepted, and P_pose has grown.
  int accepted = 0;
  double worst_nis = 0.0;
  for (std::uint64_t seed = 100; seed < 120; ++seed) {
    Running r(seed);
    r.Advance(150, true);
    const double trace_before = r.ekf.pose_covariance().trace();
    r.Advance(300, false);  // 3 s
    const double trace_after = r.ekf.pose_covariance().trace();
    EXPECT_GT(trace_after, 3.0 * trace_before);
    r.Advance(2, false);  // to the next fix tick
    const FixOutcome o = r.ekf.Fuse(r.sim.Fix(r.now(), r.sim.pose()));
    accepted += o == FixOutcome::kAccepted;
    worst_nis = std::max(worst_nis, r.ekf.last_nis());
  }
  std::printf("[gap] %d / 20 accepted, worst NIS %.2f (gate %.2f)\n", accepted, worst_nis,
              ChiSquare3Quantile(0.999));
  EXPECT_EQ(accepted, 20);
}

TEST(EkfTest, HeadingsAtTheCutNeverFlip) {
  // Along h ≈ π with a small wiggle ω = 0.02 cos(3t) (h = π − 0.004 + 0.0067 sin 3t crosses the
  // cut) and heading fixes (σ 0.02 rad) on both sides of it: the estimate follows the truth
  // within a few σ (a 2π flip would show as an error near 2π) and stays in [−π, π); fixes are
  // rejected no more often than the gate's 0.1 % allows (this seed: 2 of 500, both with
  // 3–3.6σ heading noise drawn by the camera model, not by the filter).
  EkfParams params;
  TruthSim sim(params, kTrueAl, kTrueAr, kTrueG, {0.0, 0.0, kPi - 0.004}, 31);
  Ekf ekf(params, kGeometry, kTick_s);
  ekf.Reset({0.0, 0.0, kPi - 0.004}, 0.0);
  int accepted = 0, fixes = 0, below = 0, above = 0;
  double worst = 0.0;
  for (int k = 1; k <= 1500; ++k) {
    const double t = k * kTick_s;
    ekf.Predict(t, sim.Step(0.3, 0.02 * std::cos(3.0 * (t - kTick_s)), kTick_s));
    if (k % 3 == 0) {
      const PoseFix fix = sim.Fix(t, sim.pose());
      (fix.pose.h < 0.0 ? below : above)++;
      const FixOutcome o = ekf.Fuse(fix);
      ++fixes;
      accepted += o == FixOutcome::kAccepted || o == FixOutcome::kInitialized;
    }
    const double h = ekf.pose().h;
    EXPECT_GE(h, -kPi);
    EXPECT_LT(h, kPi);
    worst = std::max(worst, std::abs(WrapAngle(h - sim.pose().h)));
  }
  EXPECT_GT(below, 50);  // fixes really were on both sides of the cut
  EXPECT_GT(above, 50);
  EXPECT_GE(accepted, fixes - 3);  // ≤ 0.6 %: 0.5 expected, 3 has probability ~1e-3 by chance
  EXPECT_LT(worst, 0.03);  // ≈ 5σ of the heading error (σ_h ≲ 6 mrad with fixes every 30 ms)
  // A single fix across the cut: x̂_h = π − 0.001, z_h = −π + 0.001 → ν_h = +0.002, not −2π.
  Ekf one(params, kGeometry, kTick_s);
  one.Reset({0.0, 0.0, kPi - 0.001}, 0.0);
  one.Fuse({0.0, {0.0, 0.0, kPi - 0.001}});  // initialise at π − 0.001
  EXPECT_EQ(one.Fuse({0.0, {0.0, 0.0, -kPi + 0.001}}), FixOutcome::kAccepted);
  // K_h = P_h/(P_h + σ_h²) = ½ (P_h = R_v,h after the init): x̂_h = π − 0.001 + 0.001 = π ≡ −π.
  EXPECT_TRUE(AngleNear(one.pose().h, kPi, {.abs = 1e-12}));
  EXPECT_LT(one.last_nis(), 1.0);  // d² = 0.002²/(2·0.02²) = 0.005
}

// ------------------------------------------------------ time stamps ----

TEST(EkfTest, FixesOutsideTheRingOrNonFiniteAreCountedAndIgnored) {
  Running r(41);
  r.Advance(100, true);  // now = 1.0 s; ring of 52 entries: oldest at 1.0 − 0.51 = 0.49 s
  EXPECT_TRUE(Near(r.ekf.oldest_time_s(), 0.49, {.abs = 1e-12}));
  const Vector6 x = r.ekf.state();
  const EkfCounters c0 = r.ekf.counters();
  PoseFix fix = r.sim.Fix(r.now(), r.sim.pose());
  fix.t_s = r.now() - 0.6;  // before the oldest entry
  EXPECT_EQ(r.ekf.Fuse(fix), FixOutcome::kTooOld);
  fix.t_s = r.now() + 0.005;  // half a tick in the future
  EXPECT_EQ(r.ekf.Fuse(fix), FixOutcome::kFromFuture);
  fix.t_s = std::nan("");
  EXPECT_EQ(r.ekf.Fuse(fix), FixOutcome::kNonFinite);
  fix.t_s = r.now();
  fix.pose.h = std::numeric_limits<double>::infinity();
  EXPECT_EQ(r.ekf.Fuse(fix), FixOutcome::kNonFinite);
  const EkfCounters& c = r.ekf.counters();
  EXPECT_EQ(c.too_old - c0.too_old, 1);
  EXPECT_EQ(c.from_future - c0.from_future, 1);
  EXPECT_EQ(c.nonfinite - c0.nonfinite, 2);
  EXPECT_EQ(c.accepted, c0.accepted);
  EXPECT_EQ(c.rejected, c0.rejected);
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(Near(r.ekf.state()(i), x(i), {.abs = 0.0}));
  // The oldest entry itself is still usable: a fix stamped 0.49 s.
  EXPECT_EQ(r.ekf.Fuse(r.sim.Fix(r.ekf.oldest_time_s(), r.sim.pose())),
            FixOutcome::kRejected);  // the truth moved 0.15 m since: a stale pose is rejected
  EXPECT_EQ(r.ekf.counters().too_old - c0.too_old, 1);
  // 33 accepted on-time fixes (ticks 3, 6, …, 99) counted so far (the first one initialised).
  EXPECT_EQ(c0.accepted, 33);
}

// One tick split by a fix: the filter that had the fix at its capture time (a short tick to t_c,
// the fix, the rest of the tick) against one that gets it 5 ticks later.
struct SplitTick {
  Vector6 x_on_time, x_late;
  Matrix6 p_on_time, p_late;
};

SplitTick CompareSplitTick(const EkfParams& params, double alpha) {
  TruthSim sim(params, kTrueAl, kTrueAr, kTrueG, Pose2{}, 51);
  Ekf on_time(params, kGeometry, kTick_s), late(params, kGeometry, kTick_s);
  on_time.Reset(Pose2{}, 0.0);
  late.Reset(Pose2{}, 0.0);
  std::vector<WheelPair<double>> inputs;
  std::vector<PoseFix> fixes;
  for (int k = 1; k <= 120; ++k) {
    const Twist2 u = TurningPath((k - 1) * kTick_s);
    inputs.push_back(sim.Step(u.v, u.w, kTick_s));
    fixes.push_back(sim.Fix((k - 1 + alpha) * kTick_s, sim.AtFraction(alpha)));
  }
  std::deque<PoseFix> pending;
  for (int k = 1; k <= 120; ++k) {
    const double t = k * kTick_s;
    const WheelPair<double> d = inputs[k - 1];
    const bool fix_tick = k % 3 == 0;
    const PoseFix& fix = fixes[k - 1];
    if (fix_tick) {
      // On time: Predict to t_c with α d, Fuse, Predict the remaining (1 − α) d to t.
      on_time.Predict(fix.t_s, {alpha * d.left, alpha * d.right});
      on_time.Fuse(fix);
      on_time.Predict(t, {(1.0 - alpha) * d.left, (1.0 - alpha) * d.right});
      pending.push_back(fix);
    } else {
      on_time.Predict(t, d);
    }
    late.Predict(t, d);
    if (!pending.empty() && pending.front().t_s < t - 5 * kTick_s) {
      late.Fuse(pending.front());
      pending.pop_front();
    }
  }
  while (!pending.empty()) {  // the last fixes, still late
    late.Fuse(pending.front());
    pending.pop_front();
  }
  return {on_time.state(), late.state(), on_time.covariance(), late.covariance()};
}

TEST(EkfTest, LateFixMatchesOnTimeFixWhenNoiseIsLinearInTravel) {
  // With k_s = σ₀ = 0 and k_d > 0, Σ_u(α d) = α k_d |d| = α Σ_u(d) exactly, and Q ∝ T: the
  // late filter's split tick (α of the input and noise, update, 1 − α) is the on-time filter's
  // short tick + fix + rest, so both agree to rounding. Tolerance: 120 ticks × 40 fixes of
  // O(1)-conditioned arithmetic on ~1 m values, 1e-11 m (≈ 5e4 ulp); covariances 1e-9 relative.
  EkfParams params;
  params.slip_k = 0.0;
  params.odometry_sigma0_m = 0.0;
  params.odometry_k_m = 2e-6;  // docs/math.md §7.1's alternative k_d
  for (double alpha : {0.3, 0.6, 1.0}) {
    SCOPED_TRACE(alpha);
    const SplitTick s = CompareSplitTick(params, alpha);
    for (int i = 0; i < 6; ++i) EXPECT_TRUE(Near(s.x_late(i), s.x_on_time(i), {.abs = 1e-11}));
    const double scale = s.p_on_time.norm();
    EXPECT_LT((s.p_late - s.p_on_time).norm(), 1e-9 * scale);
  }
}

TEST(EkfTest, LateFixNearlyMatchesOnTimeFixWithDefaultNoise) {
  // Defaults: the on-time filter's short ticks add Σ_u(αd) + Σ_u((1−α)d) against the late one's
  // α Σ_u(d) + (1−α) Σ_u(d); per wheel they differ by σ₀² − 2α(1−α) k_s² d² = 9e-10 − 1.7e-9
  // = −8e-10 m² in one tick of three (d ≈ 3 mm, α = 0.6). The heading's input noise per tick is
  // 2(k_s²d² + σ₀²)/L² ≈ 1.8e-6 rad², so the split changes the heading's process noise by ≈ 6 %
  // on average; a steady-state P scales like √(process noise) between fixes: ≈ 3 %. We ask the
  // variances within 5 % and the estimates within 2 % of σ (the gains differ by those 3 %, acting
  // on innovations of ~1σ, over a window of a few fixes).
  for (double alpha : {0.3, 0.6}) {
    SCOPED_TRACE(alpha);
    const SplitTick s = CompareSplitTick(EkfParams{}, alpha);
    for (int i = 0; i < 6; ++i) {
      const double sigma = std::sqrt(s.p_on_time(i, i));
      EXPECT_TRUE(Near(s.x_late(i), s.x_on_time(i), {.abs = 0.02 * sigma})) << i;
      EXPECT_TRUE(Near(s.p_late(i, i), s.p_on_time(i, i), {.rel = 0.05})) << i;
    }
  }
}

TEST(EkfTest, LateFixAtATickEqualsTheOnTimeFix) {
  // A fix captured exactly at tick j and fused 5 ticks later replays ticks j+1 … now with
  // the same operations as the on-time filter: identical to rounding (1e-12 m, 1e-12 rel).
  TruthSim sim(EkfParams{}, kTrueAl, kTrueAr, kTrueG, Pose2{}, 52);
  Ekf on_time(EkfParams{}, kGeometry, kTick_s), late(EkfParams{}, kGeometry, kTick_s);
  std::deque<PoseFix> pending;
  for (int k = 1; k <= 200; ++k) {
    const double t = k * kTick_s;
    const Twist2 u = TurningPath(t - kTick_s);
    const WheelPair<double> d = sim.Step(u.v, u.w, kTick_s);
    on_time.Predict(t, d);
    late.Predict(t, d);
    if (k % 3 == 0) {
      const PoseFix fix = sim.Fix(t, sim.pose());
      on_time.Fuse(fix);
      pending.push_back(fix);
    }
    if (!pending.empty() && pending.front().t_s <= t - 5 * kTick_s + 1e-9) {
      late.Fuse(pending.front());
      pending.pop_front();
    }
  }
  while (!pending.empty()) {
    late.Fuse(pending.front());
    pending.pop_front();
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_TRUE(Near(late.state()(i), on_time.state()(i), {.abs = 1e-12}));
    EXPECT_TRUE(Near(late.covariance()(i, i), on_time.covariance()(i, i), {.rel = 1e-12}));
  }
  EXPECT_EQ(late.counters().accepted, on_time.counters().accepted);
}

// ------------------------------------------------- robustness, real time ----

TEST(EkfTest, CovarianceStaysSymmetricPositiveDefinite) {
  // Long random runs of both models: random ticks (some of zero length or zero motion, some
  // fast turns), fixes on time and late, outliers, kidnaps. P must stay exactly symmetric
  // with positive eigenvalues (pose block for kPose, whose bias block is 0).
  for (EkfModel model : {EkfModel::kBias, EkfModel::kPose}) {
    EkfParams params;
    params.model = model;
    TruthSim sim(params, kTrueAl, kTrueAr, kTrueG, Pose2{}, 61);
    Ekf ekf(params, kGeometry, kTick_s);
    std::mt19937_64& rng = sim.rng();
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    double t = 0.0;
    int checked = 0;
    for (int k = 0; k < 20000; ++k) {
      const double u = uni(rng);
      const double tick = u < 0.05 ? 0.0 : kTick_s * (0.5 + uni(rng));
      const double v = u < 0.1 ? 0.0 : 0.6 * (uni(rng) - 0.3);
      const double w = 6.0 * (uni(rng) - 0.5);
      t += tick;
      ekf.Predict(t, sim.Step(v, w, tick));
      const double f = uni(rng);
      if (f < 0.3) {
        PoseFix fix = sim.Fix(t - (f < 0.1 ? 0.0 : 0.1 * f), sim.pose());  // some late, stale
        if (f < 0.02) fix.pose.x += 1.0;                                   // outliers, kidnaps
        ekf.Fuse(fix);
      }
      if (k % 50 == 0) {
        ASSERT_TRUE(IsSymmetricPositiveDefinite(ekf.covariance(), model == EkfModel::kBias ? 6 : 3))
            << "tick " << k;
        ++checked;
      }
    }
    EXPECT_EQ(checked, 400);
    EXPECT_TRUE(IsFinite(ekf.pose()));
  }
}

TEST(EkfTest, PredictAndFuseNeverAllocate) {
  // Every path of Predict and Fuse under the guard: on-time, late (inside a tick and at a tick),
  // too old, future, non-finite, rejected and re-initialising fixes, zero-length ticks.
  Running r(71);
  r.Advance(60, true);
  const WheelPair<double> d{0.003, 0.0031};
  int count = 0;
  {
    test::AllocationGuard guard;
    double t = r.now();
    for (int k = 0; k < 100; ++k) {
      t += kTick_s;
      r.ekf.Predict(t, d);
      r.ekf.Predict(t, {0.0, 0.0});              // zero-length tick
      r.ekf.Fuse({t, r.ekf.pose()});             // on time
      r.ekf.Fuse({t - 0.047, r.ekf.pose()});     // late, inside a tick
      r.ekf.Fuse({t - 0.05, r.ekf.pose()});      // late, at a tick
      r.ekf.Fuse({t - 1.0, r.ekf.pose()});       // too old
      r.ekf.Fuse({t + 1.0, r.ekf.pose()});       // future
      r.ekf.Fuse({std::nan(""), r.ekf.pose()});  // non-finite
    }
    for (int k = 0; k < 3; ++k) {  // kidnap: two rejections, then a re-initialisation
      t += kTick_s;
      r.ekf.Predict(t, d);
      r.ekf.Fuse({t, {r.ekf.pose().x + 2.0, 0.0, 0.0}});
    }
    count = guard.count_this_thread();
  }
  EXPECT_EQ(count, 0);
  EXPECT_EQ(r.ekf.counters().reinitialized, 1);  // every path above really ran
  EXPECT_EQ(r.ekf.counters().rejected, 2);
  EXPECT_EQ(r.ekf.counters().too_old, 100);
  EXPECT_EQ(r.ekf.counters().from_future, 100);
  EXPECT_EQ(r.ekf.counters().nonfinite, 100);
}

}  // namespace
}  // namespace diffctl
