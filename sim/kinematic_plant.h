// The kinematic plant: the commanded (v, ω) is held constant between
// commands (zero-order hold) and stepped at the physics rate; each step is an
// exact arc of docs/math.md §2's kinematics.
//
// Two flavours:
// - ideal (the 2-argument constructor): the commanded twist is applied
//   exactly; no wheels are modelled.
// - imperfect (the 5-argument constructor): the command is turned into wheel
//   rates with the MODEL geometry, as the motor controller would
//   (ω_{R,L} = (v ± ωL/2)/R, docs/math.md §1); the wheels roll on the TRUE
//   geometry (radii and track scaled by the PlantSpec), with optional
//   multiplicative slip on each wheel's travel. The true wheel angles are
//   kept for the encoders (sim/encoders.h).
// Without slip a step costs a few multiply-adds (the arc is precomputed per
// command); with slip each step draws two normals and evaluates one arc.
#pragma once

#include <cstdint>
#include <random>

#include "core/kinematics.h"
#include "core/types.h"
#include "sim/noise.h"
#include "sim/scenario_spec.h"

namespace diffctl {

class KinematicPlant {
 public:
  /// Ideal unicycle. `dt_s`: the physics step, 1 / runtime.physics_rate.
  /// wheel_angle_rad() and wheel_travel_m() stay zero (no wheels modelled).
  KinematicPlant(const Pose2& initial, double dt_s);

  /// Imperfect differential drive. `model`: the geometry the controller
  /// believes (R, L); the true one is R_true,j = wheel_radius_scale[j]·R
  /// ([left, right]) and L_true = track_width_scale·L. `spec.wheel_slip_sigma`
  /// σ: each wheel's ground travel per step is R_true,j·Δφ_j·(1 + σ·n_j),
  /// n_j ~ N(0, 1), drawn from a std::mt19937_64 seeded with
  /// DeriveSeed(seed, 1) (sim/noise.h), only when σ > 0. `spec.model`,
  /// mass/inertia scales and `spec.initial_pose` are not used here (the
  /// caller passes `initial`). With unit scales and σ = 0 the motion is
  /// bit-identical to the ideal plant's (same fast path).
  /// Throws std::invalid_argument unless dt_s, R, L and the scales are finite
  /// and > 0 and σ is finite and ≥ 0.
  KinematicPlant(const Pose2& initial, double dt_s, const DriveGeometry& model,
                 const PlantSpec& spec, std::uint64_t seed);

  /// The twist commanded from the next step on (imperfect: through the wheel
  /// rates ω_{R,L} = (v ± ωL/2)/R of the model geometry).
  void SetCommand(const Twist2& twist);
  /// Advances one physics step along the exact arc.
  void Step();
  /// Moves the robot (kidnap); the next step starts there. The wheel angles
  /// are not touched.
  void SetPose(const Pose2& pose);

  /// True pose of the axle midpoint.
  const Pose2& pose() const { return pose_; }
  /// The commanded twist (what SetCommand was given).
  const Twist2& twist() const { return twist_; }
  /// True body twist of the last step: (Δd/dt, Δh/dt); zero before the first step.
  Twist2 body_twist() const { return body_twist_; }
  /// True wheel angles Σ ω_j·dt [rad]; forward rolling positive. Kept as the
  /// angle at the last SetCommand plus (steps since)·ω_j·dt, so rounding does
  /// not accumulate step by step (a few ulps after any number of steps).
  WheelPair<double> wheel_angle_rad() const {
    const auto n = static_cast<double>(steps_since_command_);
    return {wheel_angle_base_.left + n * wheel_step_rad_.left,
            wheel_angle_base_.right + n * wheel_step_rad_.right};
  }
  /// Commanded wheel rates ω_j [rad/s] (model geometry).
  WheelPair<double> wheel_rate_radps() const { return wheel_rate_; }
  /// Ground travel of each wheel in one step [m]: with slip, that of the last
  /// step; without, the (constant) per-step travel of the current command.
  WheelPair<double> wheel_travel_m() const { return wheel_travel_; }
  /// True geometry (R_true per wheel is wheel_radius_true_m()).
  double track_width_true_m() const { return track_true_m_; }
  WheelPair<double> wheel_radius_true_m() const { return radius_true_; }
  /// True when a step is the precomputed arc (no slip).
  bool fast_path() const { return !slip_; }
  double dt_s() const { return dt_s_; }

 private:
  // Precomputes one step's arc: distance dd_m along the arc, turn dh_rad.
  void SetArc(double dd_m, double dh_rad);
  void StepSlip();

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

  // Wheels (imperfect plant only).
  bool wheels_ = false;      // wheel angles are tracked
  bool unit_scales_ = true;  // true geometry == model geometry: motion from the twist
  bool slip_ = false;        // σ > 0: per-step noisy travel
  DriveGeometry model_;
  WheelPair<double> radius_true_;  // [m]
  double track_true_m_ = 0.0;      // [m]
  double slip_sigma_ = 0.0;
  WheelPair<double> wheel_rate_;          // [rad/s] commanded
  WheelPair<double> wheel_step_rad_;      // ω_j·dt
  WheelPair<double> wheel_step_travel_;   // R_true,j·ω_j·dt, before slip [m]
  WheelPair<double> wheel_angle_base_;    // [rad] at the last SetCommand
  std::int64_t steps_since_command_ = 0;  // steps on the current wheel rates
  WheelPair<double> wheel_travel_;        // last step [m]
  Twist2 step_twist_;                     // true twist of a no-slip step
  Twist2 body_twist_;                     // true twist of the last step
  std::mt19937_64 slip_rng_;
  StandardNormal normal_;
};

}  // namespace diffctl
