#include "sim/camera.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace diffctl {
namespace {

constexpr double kTimeEps_s = 1e-9;  // grid and delivery comparisons: 1 ns
constexpr double kMaxRingFrames = 1 << 20;

void Require(bool ok, const char* what, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("Camera: vision.") + what + ", got " +
                                std::to_string(value));
  }
}

bool FiniteNonNegative(double x) { return std::isfinite(x) && x >= 0.0; }

}  // namespace

Camera::Camera(const VisionSpec& spec, std::uint64_t seed)
    : spec_(spec), noise_rng_(DeriveSeed(seed, 2)), drop_rng_(DeriveSeed(seed, 3)) {
  if (!spec.enabled) return;
  Require(std::isfinite(spec.rate_hz) && spec.rate_hz > 0.0, "rate_hz must be finite and > 0",
          spec.rate_hz);
  Require(FiniteNonNegative(spec.sigma_xy_m), "sigma_xy must be finite and >= 0", spec.sigma_xy_m);
  Require(FiniteNonNegative(spec.sigma_h_rad), "sigma_h must be finite and >= 0", spec.sigma_h_rad);
  Require(FiniteNonNegative(spec.latency_s), "latency_s must be finite and >= 0", spec.latency_s);
  Require(spec.drop_probability >= 0.0 && spec.drop_probability <= 1.0,
          "drop_probability must be in [0, 1]", spec.drop_probability);
  period_s_ = 1.0 / spec.rate_hz;
  // Frames in flight: at most ceil(rate·latency) + 1 wait for their delivery
  // time; the margin covers a consumer that polls late.
  const double in_flight = std::ceil(spec.rate_hz * spec.latency_s) + 1.0 + kRingMargin;
  Require(in_flight <= kMaxRingFrames, "rate_hz × latency_s needs more than 2^20 ring frames",
          spec.rate_hz * spec.latency_s);
  ring_.resize(static_cast<std::size_t>(in_flight));
}

double Camera::next_capture_s() const {
  return spec_.enabled ? static_cast<double>(next_k_) / spec_.rate_hz : INFINITY;
}

bool Camera::InBlackout(double t_s) const {
  for (int i = 0; i < num_blackouts_; ++i) {
    if (t_s >= blackouts_[i].t0_s && t_s < blackouts_[i].t1_s) return true;
  }
  return false;
}

void Camera::Blackout(double t0_s, double t1_s) {
  if (!(t1_s > t0_s)) return;  // empty (or NaN) interval
  if (num_blackouts_ < kMaxBlackouts) {
    blackouts_[num_blackouts_++] = {t0_s, t1_s};
    return;
  }
  // Full: replace the interval that ends first (most likely already over).
  int first = 0;
  for (int i = 1; i < kMaxBlackouts; ++i) {
    if (blackouts_[i].t1_s < blackouts_[first].t1_s) first = i;
  }
  blackouts_[first] = {t0_s, t1_s};
}

void Camera::InjectOutlier(const std::array<double, 3>& offset) {
  for (int i = 0; i < 3; ++i) outlier_[i] += offset[i];
  outlier_pending_ = true;
}

void Camera::Step(double t_s, const Pose2& truth) {
  if (!spec_.enabled || !std::isfinite(t_s)) return;
  // The pose of the previous step, to interpolate the truth at the grid time.
  const bool had_previous = has_previous_;
  const double t_previous = previous_t_s_;
  const Pose2 previous = previous_pose_;
  has_previous_ = true;
  previous_t_s_ = t_s;
  previous_pose_ = truth;
  // Latest grid point reached: k = floor((t + 1 ns)·rate); none new unless
  // (t + 1 ns)·rate ≥ next_k (the same test without the floor, every step).
  const double grid = (t_s + kTimeEps_s) * spec_.rate_hz;
  if (grid < static_cast<double>(next_k_)) return;
  const double k_real = std::floor(grid);
  if (k_real < static_cast<double>(next_k_) || k_real > 9.0e18) return;
  const auto k = static_cast<std::int64_t>(k_real);
  next_k_ = k + 1;
  const double t_capture = static_cast<double>(k) / spec_.rate_hz;  // exact grid time

  // Every grid point draws its noise and its drop uniform (see the header).
  const double n_x = normal_(noise_rng_);
  const double n_y = normal_(noise_rng_);
  const double n_h = normal_(noise_rng_);
  const double u_drop = Uniform01(drop_rng_);

  if (InBlackout(t_capture)) {
    ++counters_.blacked_out;
    return;
  }
  ++counters_.captured;
  if (u_drop < spec_.drop_probability) {
    ++counters_.dropped;
    return;
  }

  // The truth at the grid time itself, linear between the two physics steps
  // around it (without it the frame would lag its stamp by up to one step).
  Pose2 at = truth;
  if (had_previous && t_capture > t_previous && t_capture < t_s) {
    const double a = (t_capture - t_previous) / (t_s - t_previous);
    at = {previous.x + a * (truth.x - previous.x), previous.y + a * (truth.y - previous.y),
          previous.h + a * WrapAngle(truth.h - previous.h)};
  }
  Frame frame;
  frame.sample.t_capture_s = t_capture;
  frame.sample.pose = {at.x + spec_.sigma_xy_m * n_x, at.y + spec_.sigma_xy_m * n_y,
                       at.h + spec_.sigma_h_rad * n_h};
  if (outlier_pending_) {
    frame.sample.pose.x += outlier_[0];
    frame.sample.pose.y += outlier_[1];
    frame.sample.pose.h += outlier_[2];
    outlier_ = {};
    outlier_pending_ = false;
    ++counters_.outliers;
  }
  frame.sample.pose.h = WrapAngle(frame.sample.pose.h);
  frame.t_deliver_s = t_capture + spec_.latency_s;

  const std::size_t cap = ring_.size();
  if (size_ == cap) {
    // Full: the oldest frame gives way to the newest.
    head_ = head_ + 1 == cap ? 0 : head_ + 1;
    --size_;
    ++counters_.overflowed;
  }
  std::size_t tail = head_ + size_;
  if (tail >= cap) tail -= cap;
  ring_[tail] = frame;
  ++size_;
}

bool Camera::Pop(double t_now_s, CameraSample* out) {
  if (size_ == 0) return false;
  const Frame& oldest = ring_[head_];
  if (!(oldest.t_deliver_s <= t_now_s + kTimeEps_s)) return false;
  *out = oldest.sample;
  head_ = head_ + 1 == ring_.size() ? 0 : head_ + 1;
  --size_;
  ++counters_.delivered;
  return true;
}

}  // namespace diffctl
