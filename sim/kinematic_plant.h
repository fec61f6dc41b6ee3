// The ideal unicycle plant: the commanded (v, ω) is applied exactly, held
// constant between commands (zero-order hold), stepped at the physics rate.
// Each step is the exact arc of MATH.md §2's kinematics.
#pragma once

#include "core/types.h"

namespace diffctl {

class KinematicPlant {
 public:
  /// `dt_s`: the physics step, 1 / runtime.physics_rate.
  KinematicPlant(const Pose2& initial, double dt_s);

  /// The twist applied from the next step on.
  void SetCommand(const Twist2& twist);
  /// Advances one physics step along the exact arc.
  void Step();
  /// Moves the robot (kidnap); the next step starts there.
  void SetPose(const Pose2& pose);

  const Pose2& pose() const { return pose_; }
  const Twist2& twist() const { return twist_; }
  double dt_s() const { return dt_s_; }

 private:
  Pose2 pose_;
  Twist2 twist_;
  double dt_s_;
  // Per-command constants of one step: chord length and the rotations by
  // half and all of ω·dt, so that a step costs a few multiply-adds.
  double chord_m_ = 0.0;
  double cos_half_ = 1.0, sin_half_ = 0.0, cos_full_ = 1.0, sin_full_ = 0.0;
  double dh_ = 0.0;
  double c_ = 1.0, s_ = 0.0;  // cos h, sin h
  int steps_since_sync_ = 0;
};

}  // namespace diffctl
