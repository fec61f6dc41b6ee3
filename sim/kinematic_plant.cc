#include "sim/kinematic_plant.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace diffctl {
namespace {

void RequirePositive(double value, const char* what) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string("KinematicPlant: ") + what +
                                " must be finite and > 0, got " + std::to_string(value));
  }
}

}  // namespace

KinematicPlant::KinematicPlant(const Pose2& initial, double dt_s) : dt_s_(dt_s) {
  SetPose(initial);
}

KinematicPlant::KinematicPlant(const Pose2& initial, double dt_s, const DriveGeometry& model,
                               const PlantSpec& spec, std::uint64_t seed)
    : dt_s_(dt_s), slip_rng_(DeriveSeed(seed, 1)) {
  RequirePositive(dt_s, "dt_s");
  RequirePositive(model.wheel_radius_m, "model wheel_radius");
  RequirePositive(model.track_width_m, "model track_width");
  RequirePositive(spec.wheel_radius_scale[0], "plant.wheel_radius_scale[0] (left)");
  RequirePositive(spec.wheel_radius_scale[1], "plant.wheel_radius_scale[1] (right)");
  RequirePositive(spec.track_width_scale, "plant.track_width_scale");
  if (!(std::isfinite(spec.wheel_slip_sigma) && spec.wheel_slip_sigma >= 0.0)) {
    throw std::invalid_argument(
        "KinematicPlant: plant.wheel_slip_sigma must be finite and >= 0, got " +
        std::to_string(spec.wheel_slip_sigma));
  }
  wheels_ = true;
  model_ = model;
  radius_true_ = {spec.wheel_radius_scale[0] * model.wheel_radius_m,
                  spec.wheel_radius_scale[1] * model.wheel_radius_m};
  track_true_m_ = spec.track_width_scale * model.track_width_m;
  unit_scales_ = spec.wheel_radius_scale[0] == 1.0 && spec.wheel_radius_scale[1] == 1.0 &&
                 spec.track_width_scale == 1.0;
  slip_sigma_ = spec.wheel_slip_sigma;
  slip_ = slip_sigma_ > 0.0;
  SetPose(initial);
}

void KinematicPlant::SetPose(const Pose2& pose) {
  pose_ = {pose.x, pose.y, WrapAngle(pose.h)};
  c_ = std::cos(pose_.h);
  s_ = std::sin(pose_.h);
  steps_since_sync_ = 0;
}

void KinematicPlant::SetArc(double dd_m, double dh_rad) {
  dh_ = dh_rad;
  chord_m_ = dd_m * Sinc(0.5 * dh_);  // docs/math.md §2, exact arc (kinematics.h)
  cos_half_ = std::cos(0.5 * dh_);
  sin_half_ = std::sin(0.5 * dh_);
  cos_full_ = std::cos(dh_);
  sin_full_ = std::sin(dh_);
}

void KinematicPlant::SetCommand(const Twist2& twist) {
  twist_ = twist;
  if (!wheels_) {
    // Ideal: the twist itself, one step = (v·dt, ω·dt).
    step_twist_ = twist;
    SetArc(twist.v * dt_s_, twist.w * dt_s_);
    return;
  }
  // Fold the steps on the previous rates into the base angle.
  wheel_angle_base_ = wheel_angle_rad();
  steps_since_command_ = 0;
  // What the motor controller does: wheel rates from the model geometry. docs/math.md §1.
  wheel_rate_ = WheelRatesFromTwist(model_, twist);
  wheel_step_rad_ = {wheel_rate_.left * dt_s_, wheel_rate_.right * dt_s_};
  // Ground travel of each wheel in one step on the true radii, before slip.
  wheel_step_travel_ = {radius_true_.left * wheel_step_rad_.left,
                        radius_true_.right * wheel_step_rad_.right};
  if (unit_scales_) {
    // True geometry = model: the wheels reproduce the twist; use it directly so
    // that the motion is bit-identical to the ideal plant's.
    step_twist_ = twist;
    SetArc(twist.v * dt_s_, twist.w * dt_s_);
  } else {
    // Δd = (t_L + t_R)/2, Δh = (t_R − t_L)/L_true. docs/math.md §6.
    const double dd = 0.5 * (wheel_step_travel_.left + wheel_step_travel_.right);
    const double dh = (wheel_step_travel_.right - wheel_step_travel_.left) / track_true_m_;
    step_twist_ = {dd / dt_s_, dh / dt_s_};
    SetArc(dd, dh);
  }
  wheel_travel_ = wheel_step_travel_;
}

void KinematicPlant::Step() {
  if (slip_) {
    StepSlip();
    return;
  }
  // Chord along h + Δh/2, then turn by Δh.
  pose_.x += chord_m_ * (c_ * cos_half_ - s_ * sin_half_);
  pose_.y += chord_m_ * (s_ * cos_half_ + c_ * sin_half_);
  const double c = c_ * cos_full_ - s_ * sin_full_;
  s_ = s_ * cos_full_ + c_ * sin_full_;
  c_ = c;
  pose_.h += dh_;
  if (pose_.h >= kPi || pose_.h < -kPi) pose_.h = WrapAngle(pose_.h);
  // Re-derive (cos h, sin h) from h now and then so rounding cannot drift.
  if (++steps_since_sync_ == 1024) {
    c_ = std::cos(pose_.h);
    s_ = std::sin(pose_.h);
    steps_since_sync_ = 0;
  }
  body_twist_ = step_twist_;
  if (wheels_) ++steps_since_command_;
}

void KinematicPlant::StepSlip() {
  // Each wheel's travel t_j = R_true,j·Δφ_j·(1 + σ n_j), n_j ~ N(0, 1).
  const double n_left = normal_(slip_rng_);
  const double n_right = normal_(slip_rng_);
  const double t_left = wheel_step_travel_.left * (1.0 + slip_sigma_ * n_left);
  const double t_right = wheel_step_travel_.right * (1.0 + slip_sigma_ * n_right);
  // Body: Δd = (t_L + t_R)/2, Δh = (t_R − t_L)/L_true, exact arc (docs/math.md §2).
  const double dd = 0.5 * (t_left + t_right);
  const double dh = (t_right - t_left) / track_true_m_;
  const double chord = dd * Sinc(0.5 * dh);
  const double mid = pose_.h + 0.5 * dh;
  pose_.x += chord * std::cos(mid);
  pose_.y += chord * std::sin(mid);
  pose_.h = WrapAngle(pose_.h + dh);
  ++steps_since_command_;
  wheel_travel_ = {t_left, t_right};
  body_twist_ = {dd / dt_s_, dh / dt_s_};
}

}  // namespace diffctl
