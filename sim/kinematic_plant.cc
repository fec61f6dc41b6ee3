#include "sim/kinematic_plant.h"

#include <cmath>

#include "core/kinematics.h"

namespace diffctl {

KinematicPlant::KinematicPlant(const Pose2& initial, double dt_s) : dt_s_(dt_s) {
  SetPose(initial);
}

void KinematicPlant::SetPose(const Pose2& pose) {
  pose_ = {pose.x, pose.y, WrapAngle(pose.h)};
  c_ = std::cos(pose_.h);
  s_ = std::sin(pose_.h);
  steps_since_sync_ = 0;
}

void KinematicPlant::SetCommand(const Twist2& twist) {
  twist_ = twist;
  dh_ = twist.w * dt_s_;
  chord_m_ = twist.v * dt_s_ * Sinc(0.5 * dh_);  // MATH.md §2, exact arc (kinematics.h)
  cos_half_ = std::cos(0.5 * dh_);
  sin_half_ = std::sin(0.5 * dh_);
  cos_full_ = std::cos(dh_);
  sin_full_ = std::sin(dh_);
}

void KinematicPlant::Step() {
  // Chord along h + ω·dt/2, then turn by ω·dt.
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
}

}  // namespace diffctl
