// Extended Kalman filter fusing wheel odometry with camera pose fixes:
// the bias-augmented 6-state filter (default, docs/math.md §7.1) or the 3-state
// pose filter (`ekf.model: pose`, docs/math.md §7), with a Mahalanobis gate,
// re-initialisation after a kidnap and latency-compensated fusion of fixes
// stamped with their capture time (docs/math.md §7.1 "Latency", §9).
//
// Real time: every buffer (the history ring) is allocated in the
// constructor; Predict and Fuse never allocate, never throw and do no I/O.
// Bad inputs are detected, counted and made safe (MuJoCo habit).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/kinematics.h"
#include "core/params.h"
#include "core/types.h"

namespace diffctl {

/// A camera pose stamped with its capture time (the PoseSource's sample).
struct PoseFix {
  double t_s = 0.0;  // [s] capture time
  Pose2 pose;        // measured pose z = (x, y, h)
  // The source's own σ of this fix [m, rad]; NaN (or not > 0): the
  // configured ekf.vision_sigma_xy / vision_sigma_h.
  double sigma_xy_m = NAN;
  double sigma_h_rad = NAN;
  double arrival_s = NAN;  // [s] when it reached us, on the t_s clock (NaN: not measured)
};

/// What Fuse did with a fix.
enum class FixOutcome : std::uint8_t {
  kAccepted,       // inside the gate, fused
  kInitialized,    // the first fix: x̂_pose = z, P_pose = R_v (docs/math.md §7 "Initialisation")
  kRejected,       // outside the gate: Kalman bypass, state unchanged
  kReinitialized,  // the n-th consecutive rejection: pose block re-initialised from z
  kTooOld,         // captured before the oldest entry of the history ring: ignored
  kFromFuture,     // captured after the last Predict: ignored
  kNonFinite,      // NaN/Inf time or pose: ignored
};

/// Event counts since construction (Reset keeps them).
struct EkfCounters {
  std::int64_t accepted = 0;  // kAccepted and kInitialized (the fix was used)
  std::int64_t rejected = 0;
  std::int64_t reinitialized = 0;
  std::int64_t too_old = 0;
  std::int64_t from_future = 0;
  std::int64_t nonfinite = 0;           // fixes with a non-finite time or pose
  std::int64_t nonfinite_odometry = 0;  // Predict calls with a non-finite time or distance
};

/// CDF of the χ² distribution with 3 degrees of freedom:
///   F(x) = erf(√(x/2)) − √(2x/π)·e^(−x/2) for x ≥ 0, 0 below.
double ChiSquare3Cdf(double x);

/// The p-quantile of χ²₃ by bisection on ChiSquare3Cdf to ~1e-12 (p in (0, 1)).
/// χ²₃(0.999) = 16.266, χ²₃(0.99) = 11.345 (docs/math.md §7 "Gate").
double ChiSquare3Quantile(double p);

/// The EKF. State X = (x, y, h, a_L, a_R, g) (docs/math.md §7.1 "State"); with
/// EkfModel::kPose the biases stay exactly 0 with zero covariance, which makes
/// the pose block the 3-state filter of §7.
class Ekf {
 public:
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  using Matrix62 = Eigen::Matrix<double, 6, 2>;
  using Matrix32 = Eigen::Matrix<double, 3, 2>;

  /// `geometry`: the nominal wheel radius R and track L the odometry uses; `period_s`: the
  /// control period (sizes the history ring: ceil(params.history_s / period_s) + 2 entries).
  /// Throws std::invalid_argument on a non-positive period or track, non-positive vision
  /// sigmas, negative noise terms, gate_probability outside (0, 1) or a ring over 1e6 entries.
  Ekf(const EkfParams& params, const DriveGeometry& geometry, double period_s);

  /// Starts at `pose` with P_pose = diag(0.01², 0.01², 0.05²) (docs/math.md §7
  /// "otherwise"), biases 0 with their prior P_bias = diag(bias_prior²) (docs/math.md
  /// §7.1 "P₀"; 0 for kPose), at time t_s; clears the ring and the rejection
  /// streak. Until a first fix arrives `initialized_from_fix()` is false; the
  /// first fix sets x̂_pose = z, P_pose = R_v.
  void Reset(const Pose2& pose, double t_s);

  /// One control tick ending at t_s with the tick's nominal wheel distances d_L, d_R [m]
  /// (docs/math.md §6: d_j = R Δφ_j): X̂⁻ = f(X̂, d), P⁻ = F P Fᵀ + G Σ_u Gᵀ + Q (docs/math.md §7.1
  /// "Prediction"; §7 for kPose), stored as the ring's newest entry. T = t_s − last time
  /// (0 if t_s is earlier: time never runs backwards). A non-finite t_s counts as T = 0, a
  /// non-finite distance as 0 m; both are counted in counters().nonfinite_odometry.
  void Predict(double t_s, const WheelPair<double>& wheel_distance_m);

  /// Fuses a fix captured at fix.t_s ≤ the last Predict time, latency-compensated
  /// (docs/math.md §7.1 "Latency"): for t_c in (t_{j−1}, t_j], predicts from ring
  /// entry j−1 with the fraction
  /// α = (t_c − t_{j−1})/(t_j − t_{j−1}) of tick j's input, input noise and process noise,
  /// gates and updates there, predicts the remaining 1 − α, then re-predicts ticks j+1 … now
  /// from their stored inputs, overwriting the ring. A fix within 1 ns of a tick is fused at
  /// that tick. Gate: d² = νᵀS⁻¹ν ≤ χ²₃(gate_probability), ν = z − x̂⁻ (heading wrapped),
  /// S = P_pose + R_v. Update K = P Hᵀ S⁻¹, X̂ += Kν (h wrapped), Joseph form
  /// P = (I − KH) P (I − KH)ᵀ + K R_v Kᵀ, symmetrised. After reinit_after_rejections
  /// consecutive rejections (≤ 0: never) the pose block is re-initialised from z.
  /// Re-prediction replays odometry only: a fix fused earlier at a later capture time than
  /// this one (out-of-order arrival) is superseded.
  FixOutcome Fuse(const PoseFix& fix);

  /// Fuse without the re-prediction of the later ticks: several fixes of one
  /// cycle share one replay, done by Settle() (or the next Predict or Fuse).
  /// Work per cycle is then bounded by the ring, whatever the number of fixes:
  /// at most history_capacity() predictions plus O(log capacity) and one
  /// update per fix. Read the state only after Settle().
  FixOutcome FuseDeferred(const PoseFix& fix);
  /// Replays the ticks after the oldest fix fused since the last Settle.
  void Settle();

  /// Largest history ring (ceil(history_s / period_s) + 2 entries): the
  /// replay of a late fix costs one prediction an entry, ~0.1–0.2 µs each.
  static constexpr int kMaxHistoryEntries = 4096;

  /// x̂ pose, h wrapped to [−π, π).
  Pose2 pose() const;
  /// P pose block (3×3).
  Eigen::Matrix3d pose_covariance() const;
  /// Bias estimates (a_L, a_R, g); zeros for kPose.
  std::array<double, 3> bias() const;
  /// Full P (pose model: pose block, the rest 0).
  const Matrix6& covariance() const;
  /// Full state X̂.
  const Vector6& state() const;
  /// d² of the last gated fix (accepted, rejected or re-initialising); 0 before any.
  double last_nis() const { return last_nis_; }
  /// Time of the last Predict (or Reset) [s].
  double last_time_s() const;
  /// Capture time of the oldest ring entry a fix may still be fused at [s].
  double oldest_time_s() const;
  /// True once a fix has initialised the pose.
  bool initialized_from_fix() const { return initialized_from_fix_; }
  const EkfCounters& counters() const { return counters_; }
  /// The gate threshold χ²₃(gate_probability) computed in the constructor.
  double gate_threshold() const { return gate_d2_; }
  /// Ring capacity, ceil(history_s / period_s) + 2 entries.
  int history_capacity() const { return static_cast<int>(ring_.size()); }
  EkfModel model() const { return params_.model; }

  /// NEES of a true pose: eᵀ P_pose⁻¹ e with e = truth − x̂ (heading wrapped).
  /// docs/math.md §7 "NEES".
  double Nees(const Pose2& truth) const;

  // ---- The prediction model as pure functions (docs/math.md §7.1 "Prediction") ----

  /// f(X, d): d̃_j = (1 + a_j) d_j, Δd = (d̃_L + d̃_R)/2, Δh = (1 + g)(d̃_R − d̃_L)/L,
  /// φ = h + Δh/2, x += Δd cos φ, y += Δd sin φ, h = wrap(h + Δh); biases unchanged.
  static Vector6 PredictState(const Vector6& x, double d_left_m, double d_right_m,
                              const DriveGeometry& geometry);
  /// F = ∂f/∂X = [[A, W·J_p], [0, I₃]] with A = [[1, 0, −Δd sin φ], [0, 1, Δd cos φ], [0, 0, 1]],
  /// W = [[cos φ, −½Δd sin φ], [sin φ, ½Δd cos φ], [0, 1]],
  /// J_p = [[d_L/2, d_R/2, 0], [−(1 + g) d_L/L, (1 + g) d_R/L, (d̃_R − d̃_L)/L]].
  static Matrix6 JacobianState(const Vector6& x, double d_left_m, double d_right_m,
                               const DriveGeometry& geometry);
  /// G = ∂f/∂(d_L, d_R) = [W·J_u; 0₃ₓ₂],
  /// J_u = [[(1 + a_L)/2, (1 + a_R)/2], [−(1 + g)(1 + a_L)/L, (1 + g)(1 + a_R)/L]].
  static Matrix62 JacobianInput(const Vector6& x, double d_left_m, double d_right_m,
                                const DriveGeometry& geometry);
  /// The 3-state model of docs/math.md §7 (eq. 28, midpoint rule): f with a = g = 0.
  static Eigen::Vector3d PredictPose(const Eigen::Vector3d& pose, double d_left_m, double d_right_m,
                                     const DriveGeometry& geometry);
  /// A = ∂f/∂(x, y, h) of the 3-state model (docs/math.md §7).
  static Eigen::Matrix3d JacobianPoseState(const Eigen::Vector3d& pose, double d_left_m,
                                           double d_right_m, const DriveGeometry& geometry);
  /// W·J_u = ∂f/∂(d_L, d_R) of the 3-state model, J_u = [[½, ½], [−1/L, 1/L]] (docs/math.md §7).
  static Matrix32 JacobianPoseInput(const Eigen::Vector3d& pose, double d_left_m, double d_right_m,
                                    const DriveGeometry& geometry);
  /// Σ_u diagonal: k_s² d_j² + k_d |d_j| + σ₀² per wheel [m²] (docs/math.md §7.1).
  static Eigen::Vector2d InputVariance(const EkfParams& params, double d_left_m, double d_right_m);

 private:
  /// One ring entry: the posterior at t_s after tick k, and tick k's input.
  struct Entry {
    Matrix6 p = Matrix6::Zero();
    Vector6 x = Vector6::Zero();
    double t_s = 0.0;
    double d_left_m = 0.0;  // tick k's nominal distances (from t_{k−1} to t_k)
    double d_right_m = 0.0;
  };

  /// `out` = prediction of `in` over `fraction` of a tick of length T with distances d
  /// (the input scaled by `fraction`, Σ_u(d) and Q by `fraction`). `in` may alias `out`.
  void Propagate(const Entry& in, double d_left_m, double d_right_m, double tick_s, double fraction,
                 Entry* out) const;
  /// Gate-and-update of `e` with z; returns the outcome and updates counters and the streak.
  FixOutcome Correct(const Eigen::Vector3d& z, const Eigen::Vector3d& var, Entry* e);
  /// Re-predicts the entries from age `from_age` − 1 down to `to_age` from their inputs.
  void Replay(int from_age, int to_age);
  int Index(int age) const;  // ring index of the entry `age` ticks before the newest

  EkfParams params_;
  DriveGeometry geometry_;
  Eigen::Vector3d vision_var_;  // diag R_v [m², m², rad²]
  double gate_d2_ = 0.0;        // χ²₃(gate_probability)
  std::vector<Entry> ring_;     // allocated once in the constructor
  Entry scratch_;               // the fractional-tick state of a late fix
  int head_ = 0;                // newest entry
  int size_ = 0;                // valid entries (1 … capacity)
  int rejection_streak_ = 0;
  bool initialized_from_fix_ = false;
  double last_nis_ = 0.0;
  int stale_age_ = 0;  // entries younger than this wait for Settle's replay (0: none)
  EkfCounters counters_;
};

}  // namespace diffctl
