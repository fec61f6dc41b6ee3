#include "core/ekf.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace diffctl {
namespace {

using Vector6 = Ekf::Vector6;
using Matrix6 = Ekf::Matrix6;
using Matrix32 = Ekf::Matrix32;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kNoiseTick_s = 0.01;  // q's are stated per 10 ms (docs/math.md §7.1)
constexpr double kTimeMatch_s = 1e-9;  // a fix this close to a tick is fused at the tick
constexpr double kPosePrior[3] = {0.01, 0.01, 0.05};  // docs/math.md §7 P₀ σ's [m, m, rad]

/// The model evaluated at (X, d): the predicted state and the Jacobian blocks.
struct Linearization {
  Vector6 x_next;
  Matrix3d a;     // A = ∂pose'/∂pose
  Matrix3d w_jp;  // W·J_p = ∂pose'/∂(a_L, a_R, g)
  Matrix32 w_ju;  // W·J_u = ∂pose'/∂(d_L, d_R)
};

/// docs/math.md §7.1 "Prediction" (with a = g = 0 it is §7 / eq. 28).
Linearization Linearize(const Vector6& x, double d_l, double d_r, const DriveGeometry& geometry) {
  const double inv_track = 1.0 / geometry.track_width_m;
  const double scale_l = 1.0 + x(3), scale_r = 1.0 + x(4), turn = 1.0 + x(5);
  const double dt_l = scale_l * d_l, dt_r = scale_r * d_r;  // d̃_j = (1 + a_j) d_j
  const double dd = 0.5 * (dt_l + dt_r);                    // Δd
  const double dh = turn * (dt_r - dt_l) * inv_track;       // Δh = (1 + g)(d̃_R − d̃_L)/L
  const double phi = x(2) + 0.5 * dh;                       // φ = h + Δh/2
  const double c = std::cos(phi), s = std::sin(phi);

  Linearization lin;
  lin.x_next = x;
  lin.x_next(0) += dd * c;
  lin.x_next(1) += dd * s;
  lin.x_next(2) = WrapAngle(x(2) + dh);

  lin.a.setIdentity();
  lin.a(0, 2) = -dd * s;
  lin.a(1, 2) = dd * c;
  // W = ∂(x, y, h)/∂(Δd, Δh).
  Matrix32 w;
  w << c, -0.5 * dd * s, s, 0.5 * dd * c, 0.0, 1.0;
  // J_p = ∂(Δd, Δh)/∂(a_L, a_R, g).
  Eigen::Matrix<double, 2, 3> jp;
  jp << 0.5 * d_l, 0.5 * d_r, 0.0, -turn * d_l * inv_track, turn * d_r * inv_track,
      (dt_r - dt_l) * inv_track;
  // J_u = ∂(Δd, Δh)/∂(d_L, d_R).
  Eigen::Matrix2d ju;
  ju << 0.5 * scale_l, 0.5 * scale_r, -turn * scale_l * inv_track, turn * scale_r * inv_track;
  lin.w_jp = w * jp;
  lin.w_ju = w * ju;
  return lin;
}

/// P ← ½(P + Pᵀ), element-wise (no aliasing, exactly symmetric afterwards).
void Symmetrize(Matrix6* p) {
  for (int i = 0; i < 6; ++i) {
    for (int j = i + 1; j < 6; ++j) {
      const double m = 0.5 * ((*p)(i, j) + (*p)(j, i));
      (*p)(i, j) = m;
      (*p)(j, i) = m;
    }
  }
}

Vector6 ToVector6(const Vector3d& pose) {
  Vector6 x = Vector6::Zero();
  x.head<3>() = pose;
  return x;
}

}  // namespace

// ------------------------------------------------------------------ χ²₃ ----

double ChiSquare3Cdf(double x) {
  if (!(x > 0.0)) return 0.0;
  // F(x) = erf(√(x/2)) − √(2x/π) e^(−x/2): the regularised γ(3/2, x/2).
  return std::erf(std::sqrt(0.5 * x)) - std::sqrt(2.0 * x / std::numbers::pi) * std::exp(-0.5 * x);
}

double ChiSquare3Quantile(double p) {
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("ChiSquare3Quantile: p must be in (0, 1)");
  // F is increasing; F(1000) = 1 to double precision, so the root is in [0, 1000].
  double lo = 0.0, hi = 1000.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquare3Cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// ------------------------------------------------------- construction ----

Ekf::Ekf(const EkfParams& params, const DriveGeometry& geometry, double period_s)
    : params_(params), geometry_(geometry) {
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!(std::isfinite(period_s) && period_s > 0.0))
    throw std::invalid_argument("Ekf: period_s must be finite and positive");
  if (!(std::isfinite(geometry.track_width_m) && geometry.track_width_m > 0.0))
    throw std::invalid_argument("Ekf: track width must be finite and positive");
  if (!(std::isfinite(params.vision_sigma_xy_m) && params.vision_sigma_xy_m > 0.0 &&
        std::isfinite(params.vision_sigma_h_rad) && params.vision_sigma_h_rad > 0.0))
    throw std::invalid_argument("Ekf: vision sigmas must be finite and positive");
  if (!(finite_nonneg(params.slip_k) && finite_nonneg(params.odometry_k_m) &&
        finite_nonneg(params.odometry_sigma0_m) && finite_nonneg(params.process_noise) &&
        finite_nonneg(params.bias_walk) && finite_nonneg(params.bias_prior[0]) &&
        finite_nonneg(params.bias_prior[1]) && finite_nonneg(params.bias_prior[2])))
    throw std::invalid_argument("Ekf: noise terms and bias priors must be finite and >= 0");
  if (!finite_nonneg(params.history_s))
    throw std::invalid_argument("Ekf: history_s must be finite and >= 0");
  const double entries = std::ceil(params.history_s / period_s) + 2.0;
  if (entries > kMaxHistoryEntries) {
    throw std::invalid_argument(
        "Ekf: ekf.history_s / controller.period gives a history ring over " +
        std::to_string(kMaxHistoryEntries) + " entries (the replay of a late fix costs one "
        "prediction an entry)");
  }
  gate_d2_ = ChiSquare3Quantile(params.gate_probability);  // throws outside (0, 1)
  vision_var_ << params.vision_sigma_xy_m * params.vision_sigma_xy_m,
      params.vision_sigma_xy_m * params.vision_sigma_xy_m,
      params.vision_sigma_h_rad * params.vision_sigma_h_rad;
  ring_.resize(static_cast<std::size_t>(entries));
  Reset(Pose2{}, 0.0);
}

void Ekf::Reset(const Pose2& pose, double t_s) {
  Entry& e = ring_[0];
  e.x = Vector6::Zero();
  e.x << pose.x, pose.y, WrapAngle(pose.h), 0.0, 0.0, 0.0;
  e.p = Matrix6::Zero();
  for (int i = 0; i < 3; ++i) e.p(i, i) = kPosePrior[i] * kPosePrior[i];
  if (params_.model == EkfModel::kBias) {
    for (int i = 0; i < 3; ++i) e.p(3 + i, 3 + i) = params_.bias_prior[i] * params_.bias_prior[i];
  }
  e.t_s = std::isfinite(t_s) ? t_s : 0.0;
  e.d_left_m = e.d_right_m = 0.0;
  head_ = 0;
  size_ = 1;
  stale_age_ = 0;
  rejection_streak_ = 0;
  initialized_from_fix_ = false;
  last_nis_ = 0.0;
}

// --------------------------------------------------------- prediction ----

Vector6 Ekf::PredictState(const Vector6& x, double d_l, double d_r, const DriveGeometry& geometry) {
  return Linearize(x, d_l, d_r, geometry).x_next;
}

Matrix6 Ekf::JacobianState(const Vector6& x, double d_l, double d_r,
                           const DriveGeometry& geometry) {
  const Linearization lin = Linearize(x, d_l, d_r, geometry);
  Matrix6 f = Matrix6::Identity();  // F = [[A, W·J_p], [0, I₃]]
  f.topLeftCorner<3, 3>() = lin.a;
  f.topRightCorner<3, 3>() = lin.w_jp;
  return f;
}

Ekf::Matrix62 Ekf::JacobianInput(const Vector6& x, double d_l, double d_r,
                                 const DriveGeometry& geometry) {
  Matrix62 g = Matrix62::Zero();  // G = [W·J_u; 0]
  g.topRows<3>() = Linearize(x, d_l, d_r, geometry).w_ju;
  return g;
}

Vector3d Ekf::PredictPose(const Vector3d& pose, double d_l, double d_r,
                          const DriveGeometry& geometry) {
  return Linearize(ToVector6(pose), d_l, d_r, geometry).x_next.head<3>();
}

Matrix3d Ekf::JacobianPoseState(const Vector3d& pose, double d_l, double d_r,
                                const DriveGeometry& geometry) {
  return Linearize(ToVector6(pose), d_l, d_r, geometry).a;
}

Matrix32 Ekf::JacobianPoseInput(const Vector3d& pose, double d_l, double d_r,
                                const DriveGeometry& geometry) {
  return Linearize(ToVector6(pose), d_l, d_r, geometry).w_ju;
}

Eigen::Vector2d Ekf::InputVariance(const EkfParams& params, double d_l, double d_r) {
  const double ks2 = params.slip_k * params.slip_k;
  const double s02 = params.odometry_sigma0_m * params.odometry_sigma0_m;
  return {ks2 * d_l * d_l + params.odometry_k_m * std::abs(d_l) + s02,
          ks2 * d_r * d_r + params.odometry_k_m * std::abs(d_r) + s02};
}

void Ekf::Propagate(const Entry& in, double d_l, double d_r, double tick_s, double fraction,
                    Entry* out) const {
  // The fraction of the tick's input; Σ_u of the whole tick and Q scaled by the fraction,
  // so that the two parts of a split tick add up to the unsplit one.
  const Linearization lin = Linearize(in.x, fraction * d_l, fraction * d_r, geometry_);
  const Eigen::Vector2d sigma_u = fraction * InputVariance(params_, d_l, d_r);
  const double walk = fraction * tick_s / kNoiseTick_s;  // q² per 10 ms, linear in T
  const double q_pose = params_.process_noise * params_.process_noise * walk;

  // A = I + a₀₂e₀e₂ᵀ + a₁₂e₁e₂ᵀ (only the heading column is off the
  // identity), so A X adds multiples of X's heading row to rows x and y and
  // X Aᵀ multiples of X's heading column to columns x and y: 12 products
  // instead of a dense 3×3 product's 27.
  const double a02 = lin.a(0, 2), a12 = lin.a(1, 2);
  auto a_times = [&](Matrix3d m) {  // A m
    m.row(0) += a02 * m.row(2);
    m.row(1) += a12 * m.row(2);
    return m;
  };
  auto times_at = [&](Matrix3d m) {  // m Aᵀ
    m.col(0) += a02 * m.col(2);
    m.col(1) += a12 * m.col(2);
    return m;
  };
  const Matrix3d& b = lin.w_jp;
  const Matrix32& g = lin.w_ju;
  const Matrix3d p_pp = in.p.topLeftCorner<3, 3>();
  // G Σ_u Gᵀ + Q_pose.
  Matrix3d p_pp_next = g * sigma_u.asDiagonal() * g.transpose();
  p_pp_next.diagonal().array() += q_pose;
  if (params_.model == EkfModel::kBias) {
    // Block form of F P Fᵀ with F = [[A, B], [0, I]] (docs/math.md §7.1 "Cost"):
    //   P⁻_pb = A P_pb + B P_bb,  P⁻_pp = (A P_pp + B P_bp) Aᵀ + P⁻_pb Bᵀ,  P⁻_bb = P_bb + Q_bias.
    const Matrix3d p_pb = in.p.topRightCorner<3, 3>();
    const Matrix3d p_bb = in.p.bottomRightCorner<3, 3>();
    Matrix3d p_pb_next = a_times(p_pb);
    p_pb_next.noalias() += b * p_bb;
    Matrix3d m = a_times(p_pp);
    m.noalias() += b * p_pb.transpose();
    p_pp_next += times_at(m);
    p_pp_next.noalias() += p_pb_next * b.transpose();
    out->p.topRightCorner<3, 3>() = p_pb_next;
    out->p.bottomLeftCorner<3, 3>() = p_pb_next.transpose();
    out->p.bottomRightCorner<3, 3>() = p_bb;
    out->p.bottomRightCorner<3, 3>().diagonal().array() +=
        params_.bias_walk * params_.bias_walk * walk;
  } else {
    // docs/math.md §7: P⁻ = A P Aᵀ + W J_u Σ_u J_uᵀ Wᵀ (+ Q₀); the bias blocks stay 0.
    p_pp_next += times_at(a_times(p_pp));
    out->p.topRightCorner<3, 3>().setZero();
    out->p.bottomLeftCorner<3, 3>().setZero();
    out->p.bottomRightCorner<3, 3>().setZero();
  }
  out->p.topLeftCorner<3, 3>() = p_pp_next;
  Symmetrize(&out->p);
  out->x = lin.x_next;
}

void Ekf::Predict(double t_s, const WheelPair<double>& wheel_distance_m) {
  Settle();
  const Entry& last = ring_[head_];
  double d_l = wheel_distance_m.left, d_r = wheel_distance_m.right;
  if (!std::isfinite(t_s) || !std::isfinite(d_l) || !std::isfinite(d_r)) {
    ++counters_.nonfinite_odometry;
    if (!std::isfinite(t_s)) t_s = last.t_s;
    if (!std::isfinite(d_l)) d_l = 0.0;
    if (!std::isfinite(d_r)) d_r = 0.0;
  }
  if (t_s < last.t_s) t_s = last.t_s;  // time never runs backwards
  const int next = head_ + 1 == static_cast<int>(ring_.size()) ? 0 : head_ + 1;
  Entry& out = ring_[next];
  Propagate(last, d_l, d_r, t_s - last.t_s, 1.0, &out);
  out.t_s = t_s;
  out.d_left_m = d_l;
  out.d_right_m = d_r;
  head_ = next;
  if (size_ < static_cast<int>(ring_.size())) ++size_;
}

// ------------------------------------------------------------- fusion ----

int Ekf::Index(int age) const {
  const int n = static_cast<int>(ring_.size());
  const int i = head_ - age;
  return i < 0 ? i + n : i;
}

FixOutcome Ekf::Correct(const Vector3d& z, const Vector3d& var, Entry* e) {
  auto reinitialize = [&] {
    // x̂_pose = z, P_pose = R_v, pose-bias cross terms 0, biases kept (docs/math.md §7.1).
    e->x.head<3>() = z;
    e->x(2) = WrapAngle(z(2));
    e->p.topLeftCorner<3, 3>() = var.asDiagonal();
    e->p.topRightCorner<3, 3>().setZero();
    e->p.bottomLeftCorner<3, 3>().setZero();
    rejection_streak_ = 0;
  };
  if (!initialized_from_fix_) {
    // docs/math.md §7 "Initialisation": from the first fix, ungated.
    reinitialize();
    initialized_from_fix_ = true;
    ++counters_.accepted;
    return FixOutcome::kInitialized;
  }
  // Innovation ν = z − x̂⁻ (heading wrapped), S = P_pose + R_v, d² = νᵀS⁻¹ν (docs/math.md §7).
  Vector3d nu = z - e->x.head<3>();
  nu(2) = WrapAngle(nu(2));
  Matrix3d s = e->p.topLeftCorner<3, 3>();
  s.diagonal() += var;
  const Matrix3d s_inv = s.inverse();
  const double d2 = nu.dot(s_inv * nu);
  last_nis_ = d2;
  if (!(d2 <= gate_d2_)) {
    // Kalman bypass; a streak of rejections means the robot has been moved.
    ++rejection_streak_;
    if (params_.reinit_after_rejections > 0 &&
        rejection_streak_ >= params_.reinit_after_rejections) {
      reinitialize();
      ++counters_.reinitialized;
      return FixOutcome::kReinitialized;
    }
    ++counters_.rejected;
    return FixOutcome::kRejected;
  }
  rejection_streak_ = 0;
  // K = P Hᵀ S⁻¹ with H = [I₃ 0]: P Hᵀ is P's first three columns (docs/math.md §7.1 "Update").
  const Eigen::Matrix<double, 6, 3> k = e->p.leftCols<3>() * s_inv;
  e->x.noalias() += k * nu;
  e->x(2) = WrapAngle(e->x(2));
  // Joseph form (I − KH) P (I − KH)ᵀ + K R_v Kᵀ, using H = [I₃ 0]:
  //   D = (I − KH) P = P − K (HP);  D (I − KH)ᵀ = D − (D Hᵀ) Kᵀ.
  Matrix6 dp = e->p;
  dp.noalias() -= k * e->p.topRows<3>();
  e->p = dp;
  e->p.noalias() -= dp.leftCols<3>() * k.transpose();
  e->p.noalias() += k * var.asDiagonal() * k.transpose();
  Symmetrize(&e->p);
  ++counters_.accepted;
  return FixOutcome::kAccepted;
}

void Ekf::Replay(int from_age, int to_age) {
  // Ticks after the corrected one, replayed from their stored inputs (docs/math.md §7.1 "Latency").
  for (int age = from_age - 1; age >= to_age; --age) {
    const Entry& prev = ring_[Index(age + 1)];
    Entry& cur = ring_[Index(age)];
    Propagate(prev, cur.d_left_m, cur.d_right_m, cur.t_s - prev.t_s, 1.0, &cur);
  }
}

void Ekf::Settle() {
  if (stale_age_ > 0) Replay(stale_age_, 0);
  stale_age_ = 0;
}

FixOutcome Ekf::Fuse(const PoseFix& fix) {
  const FixOutcome outcome = FuseDeferred(fix);
  Settle();
  return outcome;
}

FixOutcome Ekf::FuseDeferred(const PoseFix& fix) {
  if (!std::isfinite(fix.t_s) || !IsFinite(fix.pose)) {
    ++counters_.nonfinite;
    return FixOutcome::kNonFinite;
  }
  const double t_c = fix.t_s;
  if (t_c > ring_[head_].t_s + kTimeMatch_s) {
    ++counters_.from_future;
    return FixOutcome::kFromFuture;
  }
  const int oldest_age = size_ - 1;
  if (t_c < ring_[Index(oldest_age)].t_s - kTimeMatch_s) {
    ++counters_.too_old;
    return FixOutcome::kTooOld;
  }
  const Vector3d z(fix.pose.x, fix.pose.y, fix.pose.h);
  // R_v: the source's σ of this fix where it gives one, else the configured.
  Vector3d var = vision_var_;
  if (std::isfinite(fix.sigma_xy_m) && fix.sigma_xy_m > 0.0) {
    var(0) = var(1) = fix.sigma_xy_m * fix.sigma_xy_m;
  }
  if (std::isfinite(fix.sigma_h_rad) && fix.sigma_h_rad > 0.0) var(2) = fix.sigma_h_rad * fix.sigma_h_rad;
  // Newest entry k with t_k ≤ t_c + 1 ns: the ring's times fall with age, so
  // a binary search for the smallest such age.
  int lo = 0, hi = oldest_age;
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (ring_[Index(mid)].t_s > t_c + kTimeMatch_s) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  const int age = lo;
  // The entry the fix is fused at must hold the fixes fused before it.
  if (stale_age_ > age) {
    Replay(stale_age_, age);
    stale_age_ = age;
  }
  const Entry& at = ring_[Index(age)];
  if (age == 0 || t_c - at.t_s <= kTimeMatch_s) {
    // At a tick: correct that entry in place; the later ticks wait for Settle.
    const FixOutcome outcome = Correct(z, var, &ring_[Index(age)]);
    if (outcome != FixOutcome::kRejected) stale_age_ = age;
    return outcome;
  }
  // Inside tick j = the entry one newer: α of its input, correct, the remaining 1 − α.
  Entry& tick = ring_[Index(age - 1)];
  const double tick_s = tick.t_s - at.t_s;
  const double alpha = (t_c - at.t_s) / tick_s;  // in (0, 1): t_k + 1 ns < t_c < t_j − 1 ns
  Propagate(at, tick.d_left_m, tick.d_right_m, tick_s, alpha, &scratch_);
  const FixOutcome outcome = Correct(z, var, &scratch_);
  if (outcome == FixOutcome::kRejected) return outcome;
  const double t_j = tick.t_s;
  Propagate(scratch_, tick.d_left_m, tick.d_right_m, tick_s, 1.0 - alpha, &tick);
  tick.t_s = t_j;
  stale_age_ = age - 1;
  return outcome;
}

// ---------------------------------------------------------- accessors ----

Pose2 Ekf::pose() const {
  const Vector6& x = ring_[head_].x;
  return {x(0), x(1), WrapAngle(x(2))};
}

Eigen::Matrix3d Ekf::pose_covariance() const { return ring_[head_].p.topLeftCorner<3, 3>(); }

std::array<double, 3> Ekf::bias() const {
  const Vector6& x = ring_[head_].x;
  return {x(3), x(4), x(5)};
}

const Matrix6& Ekf::covariance() const { return ring_[head_].p; }

const Vector6& Ekf::state() const { return ring_[head_].x; }

double Ekf::last_time_s() const { return ring_[head_].t_s; }

double Ekf::oldest_time_s() const { return ring_[Index(size_ - 1)].t_s; }

double Ekf::Nees(const Pose2& truth) const {
  const Vector6& x = ring_[head_].x;
  const Vector3d e(truth.x - x(0), truth.y - x(1), WrapAngle(truth.h - x(2)));
  return e.dot(ring_[head_].p.topLeftCorner<3, 3>().ldlt().solve(e));
}

}  // namespace diffctl
