// The dynamic plant: a differential-drive body driven by two DC motors
// through H-bridges (sim/dc_motor.h), docs/math.md §4, stepped at the physics rate
// with fixed-step RK4. Same wheel-angle interface as KinematicPlant
// (sim/kinematic_plant.h): the host calls SetDuty after each control cycle,
// Step every physics step, and reads pose(), wheel_angle_rad() (for the
// encoders), body_twist() and currents_A().
//
// Model (all with the TRUE parameters of the PlantSpec):
//   m = mass_scale·m₀, I = inertia_scale·I₀, R_j = wheel_radius_scale[j]·R₀
//   (j = L, R), L = track_width_scale·L₀; J_w, d_v, d_ω are the model's.
// Generalised velocities u = (v, ω); no lateral slip (A q̇ = 0, docs/math.md §4),
// so each wheel rolls at
//   ω_L = (v − ωL/2)/R_L,  ω_R = (v + ωL/2)/R_R,   i.e. ω_j = c_j·u,
//   c_L = (1/R_L, −L/(2R_L)),  c_R = (1/R_R, L/(2R_R)).
// Kinetic energy T = ½m v² + ½I ω² + ½J_w(ω_L² + ω_R²) = ½uᵀ M u with
//   M₁₁ = m + J_w(1/R_L² + 1/R_R²)
//   M₂₂ = I + J_w(L/2)²(1/R_L² + 1/R_R²)
//   M₁₂ = J_w(L/2)(1/R_R² − 1/R_L²)
// and, by virtual power (τ_j ω_j = τ_j c_j·u), generalised forces
//   Q = Σ_j τ_j c_jᵀ + (F_push,∥ − d_v v, −d_ω ω)ᵀ,
//   i.e. F = τ_L/R_L + τ_R/R_R and M = (L/2)(τ_R/R_R − τ_L/R_L).
// Lagrange's equations: M u̇ = Q (the CoM is on the axle, so there is no
// velocity-product term; λ = −m v ω only keeps the body from sliding
// sideways). With R_L = R_R = R this is docs/math.md §4's reduced form exactly:
// M₁₂ = 0, M₁₁ = m_e = m + 2J_w/R², M₂₂ = I_e = I + J_w L²/(2R²).
// Pose: ẋ = v cos h, ẏ = v sin h, ḣ = ω; wheel angles φ̇_j = ω_j; with
// L_a > 0 the currents i_j are states too (sim/dc_motor.h), else algebraic.
// RK4 state (x, y, h, v, ω, φ_L, φ_R[, i_L, i_R]), duty and push held over the
// step. cos/sin of the stage headings are rotations of the cached (cos h,
// sin h) by the small stage increment (series for |δ| < 0.05), so a step has
// no transcendental call when τ_c = 0 and σ = 0.
//
// Disturbances (docs/config.md, events):
// - Push: an external force at the CoM in the world frame; its component
//   along the heading enters F (m_e v̇ = F + F_push,∥ − d_v v); the lateral
//   component is taken by the wheels' no-slip constraint (it does no work and
//   causes no motion; a real robot would skid above μ·m·g, not modelled).
// - Blocked wheel j: the constraint ω_j = c_j·u = 0 is added (Lagrange
//   multiplier): u̇ = P M⁻¹Q with P = I − M⁻¹c_jᵀc_j/(c_j M⁻¹ c_jᵀ); with one
//   wheel held the body pivots about that wheel's contact point (v = ±ωL/2),
//   which still satisfies no lateral slip. At the onset the velocity is
//   projected the same way (a perfectly plastic impact in the kinetic-energy
//   metric). Approximations: the held wheel never skids (unbounded friction
//   at its contact), its motor is stalled (ω_j = 0, stall current flows, its
//   torque goes into the holder). Both blocked: u = 0.
// - Kidnap: SetPose moves the body; velocities, wheel angles and currents are
//   kept.
// Wheel slip (PlantSpec::wheel_slip_sigma = σ, as in KinematicPlant): after
// the RK4 step each wheel's ground travel R_j Δφ_j is scaled by (1 + σ n_j),
// n_j ~ N(0, 1) from a std::mt19937_64 seeded with DeriveSeed(seed, 1); the
// extra travel e_j = R_j Δφ_j σ n_j moves the pose by (e_L + e_R)/2 along the
// end-of-step heading and turns it by (e_R − e_L)/L. Slip is kinematic: it
// does not change v, ω or the wheel angles (the encoders see the rotation,
// not the travel).
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "core/params.h"
#include "core/types.h"
#include "sim/dc_motor.h"
#include "sim/noise.h"
#include "sim/scenario_spec.h"

namespace diffctl {

/// docs/math.md §5's θ* = (m_e/g, (d_v + 2(b_e+b_w)/R²)/g, I_e/g,
/// (d_ω + (b_e+b_w)L²/(2R²))/g) of the TRUE plant, with b_e = ηN²k_M k_E/R_a
/// (sim/dc_motor.h) and map gain g = 1: the nominal torque→duty map
/// (docs/math.md §4, DtC = 32 817·τ_w) is exactly the inverse of the default
/// motor below the current limit, so a commanded τ_w is the delivered one.
/// (A different true motor or map is a g ≠ 1; divide by it.) m, I, L are the
/// true (scaled) values; R is the mean of the two true radii (exact when the
/// radius scales are equal; with unequal radii the plant is not diagonal in
/// (v, ω), see sim/dynamic_plant.h, and θ* is this first-order value).
std::array<double, 4> TrueMracTheta(const RobotParams& robot, const MotorParams& motor,
                                    const PlantSpec& spec);

// The same θ* of the model robot (unit scales) is core/mrac.h's MracThetaFromModel.

class DynamicPlant {
 public:
  /// `initial`: the true starting pose (the caller passes spec.initial_pose
  /// or its own); `dt_s`: the physics step, 1 / runtime.physics_rate; `robot`,
  /// `motor`: the model values, scaled by `spec` into the true robot (see the
  /// file comment); `seed`: the scenario seed (slip stream DeriveSeed(seed, 1)).
  /// spec.model is not read. Starts at rest, duty 0, nothing blocked.
  /// Throws std::invalid_argument unless dt_s, m, I, R, L, the scales are
  /// finite and > 0, J_w, d_v, d_ω, σ are finite and ≥ 0, the motor passes
  /// ValidateMotorParams, and, when L_a > 0, dt·R_a/L_a ≤ 2.5 (explicit RK4
  /// on the current is unstable beyond ≈ 2.78; use L_a = 0 or a smaller dt).
  DynamicPlant(const Pose2& initial, double dt_s, const RobotParams& robot,
               const MotorParams& motor, const PlantSpec& spec, std::uint64_t seed);

  /// Duty [%] per wheel from the next step on, clamped to [−100, 100]; a NaN
  /// duty becomes 0 (made safe) and is counted in bad_inputs().
  void SetDuty(const WheelPair<double>& duty_percent);
  /// Advances one physics step dt (RK4, duty and push held).
  void Step();
  /// Moves the robot (kidnap); velocities, wheel angles, currents are kept.
  void SetPose(const Pose2& pose);
  /// Holds wheel `wheel` (0 = left, 1 = right) still (`blocked`) or frees it.
  /// Returns false (and does nothing) for another index.
  bool BlockWheel(int wheel, bool blocked);
  /// External force at the CoM [N], world frame, held until changed; {0, 0}
  /// ends a push. A non-finite force is ignored (returns false, counted).
  bool SetPushForce(std::array<double, 2> force_world_N);

  /// True pose of the axle midpoint.
  const Pose2& pose() const { return pose_; }
  /// True body twist (v, ω) at the end of the last step (state, not Δ/dt).
  Twist2 body_twist() const { return {state_.v, state_.w}; }
  /// True wheel angles ∫ω_j dt [rad], forward rolling positive (encoders).
  WheelPair<double> wheel_angle_rad() const { return {state_.phi_l, state_.phi_r}; }
  /// True wheel rates ω_j = c_j·u [rad/s] at the end of the last step (0 when held).
  WheelPair<double> wheel_rate_radps() const;
  /// Armature currents [A] at the end of the last step, |i_j| ≤ current_limit.
  WheelPair<double> currents_A() const { return current_; }
  /// Was the driver's current limit active on either wheel in the last step
  /// (at any RK4 stage or at its end)?
  bool current_limited() const { return limited_; }
  /// Steps so far in which current_limited() was true.
  std::int64_t current_limited_steps() const { return limited_steps_; }
  /// The held duty [%] after clamping.
  WheelPair<double> duty_percent() const { return duty_; }
  WheelPair<bool> blocked() const { return blocked_; }
  std::array<double, 2> push_force_N() const { return push_; }
  /// Non-finite duties or forces rejected so far.
  int bad_inputs() const { return bad_inputs_; }
  /// Kinetic energy ½uᵀMu [J] (wheels included).
  double kinetic_energy_J() const;

  /// Mass matrix entries of the true plant (see the file comment):
  /// M₁₁ [kg], M₂₂ [kg·m²], M₁₂ [kg·m]; m_e and I_e when the radii are equal.
  double effective_mass_kg() const { return m11_; }
  double effective_inertia_kgm2() const { return m22_; }
  double mass_coupling_kgm() const { return m12_; }
  WheelPair<double> wheel_radius_true_m() const { return {r_l_, r_r_}; }
  double track_width_true_m() const { return track_; }
  double dt_s() const { return dt_s_; }

 private:
  struct State {
    double x = 0.0, y = 0.0, h = 0.0;  // pose [m, m, rad] (h unwrapped within a step)
    double v = 0.0, w = 0.0;           // body twist [m/s, rad/s]
    double phi_l = 0.0, phi_r = 0.0;   // wheel angles [rad]
    double i_l = 0.0, i_r = 0.0;       // currents [A] (states only when L_a > 0)
  };
  // Time derivative of `s` whose heading has cos/sin (c, sn). Writes the
  // currents used and ORs the limit flag.
  State Rates(const State& s, double c, double sn, double* i_l, double* i_r, bool* limited) const;
  // Recomputes the acceleration map A = P M⁻¹ for the blocked set.
  void UpdateConstraint();
  // Projects u onto the constraint (plastic impact) when a wheel is held.
  void ProjectVelocity();

  // Parameters (true plant).
  double dt_s_;
  MotorParams motor_;
  double r_l_, r_r_, track_;
  double inv_r_l_, inv_r_r_;  // 1/R_j [1/m]
  double inv_ra_;             // 1/R_a [1/Ω]
  double m11_, m22_, m12_;
  double d_v_, d_w_;
  bool inductive_ = false;  // L_a > 0: currents are states
  double slip_sigma_ = 0.0;
  // Acceleration map u̇ = A Q (M⁻¹, projected when a wheel is held).
  double a11_ = 0.0, a12_ = 0.0, a21_ = 0.0, a22_ = 0.0;

  // Inputs.
  WheelPair<double> duty_;
  WheelPair<double> volt_;  // [V]
  WheelPair<bool> blocked_;
  std::array<double, 2> push_{};

  // State.
  State state_;
  Pose2 pose_;
  double c_ = 1.0, s_ = 0.0;  // cos h, sin h of pose_
  int steps_since_sync_ = 0;
  WheelPair<double> current_;
  bool limited_ = false;
  std::int64_t limited_steps_ = 0;
  int bad_inputs_ = 0;
  std::mt19937_64 slip_rng_;
  StandardNormal normal_;
};

}  // namespace diffctl
