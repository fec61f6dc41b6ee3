#include "core/tracking_law.h"

#include <algorithm>
#include <cmath>

namespace diffctl {

namespace {

// The pure-pursuit goal in the robot frame: the reference pose (x_e, y_e,
// h_e), carried a distance s along its arc of curvature k.
Twist2 PurePursuit(const TrackingGains& g, const PoseError& e, const Twist2& r, double v) {
  if (std::abs(r.v) < 1e-9) return {v, r.w + g.kh * std::sin(e.h)};
  const double s = std::copysign(g.lookahead_m + g.lookahead_time_s * std::abs(r.v), r.v);
  const double k = r.w / r.v;
  // Along the arc in the reference's frame: (sin ks / k, (1 − cos ks) / k).
  const double ks = k * s;
  const double ax = std::abs(ks) < 1e-6 ? s : std::sin(ks) / k;
  const double ay = std::abs(ks) < 1e-6 ? 0.5 * k * s * s : (1.0 - std::cos(ks)) / k;
  const double c = std::cos(e.h), sn = std::sin(e.h);
  const double gx = e.x + c * ax - sn * ay;
  const double gy = e.y + sn * ax + c * ay;
  const double d2 = gx * gx + gy * gy;
  if (d2 < 1e-12) return {v, r.w};
  return {v, v * 2.0 * gy / d2};
}

}  // namespace

Twist2 TrackingLaw(TrackingLawForm form, const TrackingGains& g, const PoseError& e,
                   const Twist2& r) {
  const double v = r.v * std::cos(e.h) + g.kx * e.x;
  if (form == TrackingLawForm::kPurePursuit) return PurePursuit(g, e, r, v);
  const double w = form == TrackingLawForm::kKanayama
                       ? r.w + r.v * (g.ky * e.y + g.kh * std::sin(e.h))
                       : r.w + g.ky * r.v * e.y + g.kh * std::sin(e.h);
  return {v, w};
}

LimitedTwist LimitTwist(const LimitsParams& limits, const DriveGeometry& geometry,
                        const Twist2& cmd) {
  LimitedTwist out{cmd, false, false};
  const double wheel_max_mps = geometry.wheel_radius_m * limits.wheel_speed_max_radps;
  const double half_track = geometry.track_width_m / 2.0;
  if (limits.saturation == WheelSaturation::kKeepCurvature) {
    // One factor for every limit: the fastest wheel moves at |v| + |ω|L/2.
    double scale = 1.0;
    if (std::abs(cmd.v) > limits.v_max_mps)
      scale = std::min(scale, limits.v_max_mps / std::abs(cmd.v));
    if (std::abs(cmd.w) > limits.w_max_radps)
      scale = std::min(scale, limits.w_max_radps / std::abs(cmd.w));
    out.clamped = scale < 1.0;
    const double fastest_wheel_mps = std::abs(cmd.v) + std::abs(cmd.w) * half_track;
    // Compare factors, not fastest·scale with the limit: when v_max = Rω_w,max
    // the product can round above the limit and flag a saturation that is not.
    if (fastest_wheel_mps > 0.0 && wheel_max_mps / fastest_wheel_mps < scale) {
      scale = wheel_max_mps / fastest_wheel_mps;
      out.wheel_saturated = true;
    }
    out.twist = {cmd.v * scale, cmd.w * scale};
    return out;
  }
  // keep_turn_rate: output clamps first, then the wheels, turn rate first.
  double v = std::clamp(cmd.v, -limits.v_max_mps, limits.v_max_mps);
  double w = std::clamp(cmd.w, -limits.w_max_radps, limits.w_max_radps);
  out.clamped = v != cmd.v || w != cmd.w;
  if (std::abs(v) + std::abs(w) * half_track > wheel_max_mps) {
    const double w_lim = wheel_max_mps / half_track;  // 2Rω_w,max/L
    w = std::clamp(w, -w_lim, w_lim);
    // ≥ 0: with ω at w_lim the difference can round to −1 ulp, and std::clamp
    // with lo > hi is undefined (in practice it flipped the sign of v).
    const double v_lim = std::max(0.0, wheel_max_mps - std::abs(w) * half_track);
    v = std::clamp(v, -v_lim, v_lim);
    out.wheel_saturated = true;
  }
  out.twist = {v, w};
  return out;
}

}  // namespace diffctl
