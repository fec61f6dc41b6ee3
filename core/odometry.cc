#include "core/odometry.h"

#include <cmath>

namespace diffctl {

double CountsPerWheelRev(const EncoderParams& encoder, double gear_ratio) {
  return static_cast<double>(encoder.pulses_per_rev) * static_cast<double>(encoder.quadrature) *
         gear_ratio;
}

DisplacementReader::DisplacementReader(const DriveGeometry& geometry, double counts_per_wheel_rev)
    : geometry_(geometry), counts_per_rev_(counts_per_wheel_rev) {}

void DisplacementReader::Reset(const EncoderReading& reading) { last_ = reading; }

WheelMotion DisplacementReader::Update(const EncoderReading& reading) {
  WheelMotion m;
  m.dt_s = reading.t_s - last_.t_s;
  const std::int64_t dn_l = reading.counts.left - last_.counts.left;
  const std::int64_t dn_r = reading.counts.right - last_.counts.right;
  last_ = reading;
  const double rad_per_count = kTwoPi / counts_per_rev_;
  m.angle_rad = {static_cast<double>(dn_l) * rad_per_count,
                 static_cast<double>(dn_r) * rad_per_count};
  m.distance_m = {geometry_.wheel_radius_m * m.angle_rad.left,
                  geometry_.wheel_radius_m * m.angle_rad.right};
  m.dd_m = 0.5 * (m.distance_m.left + m.distance_m.right);
  m.dh_rad = (m.distance_m.right - m.distance_m.left) / geometry_.track_width_m;
  if (m.dt_s > 0.0) {
    m.rate_radps = {m.angle_rad.left / m.dt_s, m.angle_rad.right / m.dt_s};
    m.rpm = {60.0 * static_cast<double>(dn_l) / (counts_per_rev_ * m.dt_s),
             60.0 * static_cast<double>(dn_r) / (counts_per_rev_ * m.dt_s)};
    m.twist = {m.dd_m / m.dt_s, m.dh_rad / m.dt_s};
  }
  return m;
}

Pose2 IntegrateOdometry(const Pose2& p, double dd_m, double dh_rad) {
  const double mid = p.h + 0.5 * dh_rad;
  return {p.x + dd_m * std::cos(mid), p.y + dd_m * std::sin(mid), WrapAngle(p.h + dh_rad)};
}

}  // namespace diffctl
