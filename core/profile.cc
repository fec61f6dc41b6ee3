#include "core/profile.h"

#include <algorithm>
#include <cmath>

namespace diffctl {

TrapezoidProfile::TrapezoidProfile(double distance, double v0, double v_max, double accel)
    : distance_(std::max(0.0, distance)), v0_(std::max(0.0, v0)) {
  const double d = distance_;
  if (d <= 0.0 && v0_ <= 0.0) return;  // nothing to do: duration 0
  // Stopping from v0 at `accel` needs v0²/2A; if that overshoots, brake harder.
  if (v0_ * v0_ / (2.0 * accel) >= d) {
    v_peak_ = v0_;
    a3_ = d > 0.0 ? v0_ * v0_ / (2.0 * d) : accel;
    t1_ = t2_ = 0.0;
    s1_ = s2_ = 0.0;
    t3_ = d > 0.0 ? 2.0 * d / v0_ : v0_ / a3_;
    return;
  }
  a3_ = accel;
  // Peak of a triangle: v_p² = A·d + v0²/2 (accelerate, then brake, same |a|).
  v_peak_ = std::min(v_max, std::sqrt(accel * d + 0.5 * v0_ * v0_));
  if (v0_ > v_max) v_peak_ = v_max;  // slow down to v_max first
  a1_ = v_peak_ >= v0_ ? accel : -accel;
  t1_ = std::abs(v_peak_ - v0_) / accel;
  s1_ = (v_peak_ * v_peak_ - v0_ * v0_) / (2.0 * a1_);
  const double s_brake = v_peak_ * v_peak_ / (2.0 * accel);
  const double cruise = std::max(0.0, d - s1_ - s_brake);
  t2_ = t1_ + (v_peak_ > 0.0 ? cruise / v_peak_ : 0.0);
  s2_ = s1_ + cruise;
  t3_ = t2_ + v_peak_ / accel;
}

ProfileState TrapezoidProfile::At(double t) const {
  if (t <= 0.0) return {0.0, v0_, t1_ > 0.0 ? a1_ : (t3_ > 0.0 ? -a3_ : 0.0)};
  if (t < t1_) return {v0_ * t + 0.5 * a1_ * t * t, v0_ + a1_ * t, a1_};
  if (t < t2_) return {s1_ + v_peak_ * (t - t1_), v_peak_, 0.0};
  if (t < t3_) {
    // Written backwards from the end so that s(t3) = distance and v(t3) = 0 exactly.
    const double r = t3_ - t;
    return {distance_ - 0.5 * a3_ * r * r, a3_ * r, -a3_};
  }
  return {distance_, 0.0, 0.0};
}

RampProfile::RampProfile(double v0, double v_target, double accel) : v0_(v0), v_target_(v_target) {
  const double dv = v_target - v0;
  a_ = dv >= 0.0 ? accel : -accel;
  t1_ = std::abs(dv) / accel;
  s1_ = v0 * t1_ + 0.5 * a_ * t1_ * t1_;
}

ProfileState RampProfile::At(double t) const {
  if (t <= 0.0) return {0.0, v0_, t1_ > 0.0 ? a_ : 0.0};
  if (t < t1_) return {v0_ * t + 0.5 * a_ * t * t, v0_ + a_ * t, a_};
  return {s1_ + v_target_ * (t - t1_), v_target_, 0.0};
}

}  // namespace diffctl
