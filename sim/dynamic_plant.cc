#include "sim/dynamic_plant.h"

#include "core/mrac.h"

#include <cmath>
#include <stdexcept>

#include <string>
#include "sim/require.h"

namespace diffctl {
namespace {

constexpr const char* kOwner = "DynamicPlant: ";

// (cos δ, sin δ) by their Taylor series for |δ| < 0.05 (remainders below
// δ¹¹/11! ≈ 1e−22 in the worst case), else by the library. A physics step turns by ω·dt, far
// below 0.05 rad at any speed the motors reach at 1 kHz.
inline void SmallCosSin(double d, double* c, double* s) {
  // Horner with the reciprocals as constants (multiplications, no divisions
  // in the dependency chain: this runs three times a step), and only as many
  // terms as |δ| needs: below 2e−3 rad (ω < 4 rad/s at 1 kHz) the first
  // omitted terms are δ⁷/7! < 3e−23 and δ⁸/8! < 7e−27.
  constexpr double k2 = 1.0 / 2, k6 = 1.0 / 6, k12 = 1.0 / 12, k20 = 1.0 / 20, k30 = 1.0 / 30;
  const double d2 = d * d;
  if (std::abs(d) < 2e-3) {
    *s = d * (1.0 - d2 * k6 * (1.0 - d2 * k20));
    *c = 1.0 - d2 * k2 * (1.0 - d2 * k12 * (1.0 - d2 * k30));
  } else if (std::abs(d) < 0.05) {
    constexpr double k42 = 1.0 / 42, k56 = 1.0 / 56, k72 = 1.0 / 72, k90 = 1.0 / 90;
    *s = d * (1.0 - d2 * k6 * (1.0 - d2 * k20 * (1.0 - d2 * k42 * (1.0 - d2 * k72))));
    *c = 1.0 - d2 * k2 * (1.0 - d2 * k12 * (1.0 - d2 * k30 * (1.0 - d2 * k56 * (1.0 - d2 * k90))));
  } else {
    *c = std::cos(d);
    *s = std::sin(d);
  }
}

// (cos(h0 + δ), sin(h0 + δ)) from (c0, s0) = (cos h0, sin h0).
inline void Rotate(double c0, double s0, double d, double* c, double* s) {
  double cd = 1.0, sd = 0.0;
  SmallCosSin(d, &cd, &sd);
  *c = c0 * cd - s0 * sd;
  *s = s0 * cd + c0 * sd;
}

}  // namespace

std::array<double, 4> TrueMracTheta(const RobotParams& robot, const MotorParams& motor,
                                    const PlantSpec& spec) {
  // docs/math.md §5's θ* (core/mrac.h) of the true robot: scaled mass, inertia and
  // track, and the mean of the two true radii.
  RobotParams truth = robot;
  truth.mass_kg = spec.mass_scale * robot.mass_kg;
  truth.inertia_kgm2 = spec.inertia_scale * robot.inertia_kgm2;
  truth.wheel_radius_m =
      0.5 * (spec.wheel_radius_scale[0] + spec.wheel_radius_scale[1]) * robot.wheel_radius_m;
  truth.track_width_m = spec.track_width_scale * robot.track_width_m;
  return MracThetaFromModel(truth, motor);
}

DynamicPlant::DynamicPlant(const Pose2& initial, double dt_s, const RobotParams& robot,
                           const MotorParams& motor, const PlantSpec& spec, std::uint64_t seed)
    : dt_s_(dt_s), motor_(motor), slip_rng_(DeriveSeed(seed, 1)) {
  sim_require::Positive(kOwner, dt_s, "dt_s");
  sim_require::Positive(kOwner, robot.mass_kg, "robot.mass");
  sim_require::Positive(kOwner, robot.inertia_kgm2, "robot.inertia");
  sim_require::Positive(kOwner, robot.wheel_radius_m, "robot.wheel_radius");
  sim_require::Positive(kOwner, robot.track_width_m, "robot.track_width");
  sim_require::NonNegative(kOwner, robot.wheel_inertia_kgm2, "robot.wheel_inertia");
  sim_require::NonNegative(kOwner, robot.linear_damping_Nspm, "robot.linear_damping");
  sim_require::NonNegative(kOwner, robot.angular_damping_Nms, "robot.angular_damping");
  sim_require::Positive(kOwner, spec.mass_scale, "plant.mass_scale");
  sim_require::Positive(kOwner, spec.inertia_scale, "plant.inertia_scale");
  sim_require::Positive(kOwner, spec.wheel_radius_scale[0], "plant.wheel_radius_scale[0] (left)");
  sim_require::Positive(kOwner, spec.wheel_radius_scale[1], "plant.wheel_radius_scale[1] (right)");
  sim_require::Positive(kOwner, spec.track_width_scale, "plant.track_width_scale");
  sim_require::NonNegative(kOwner, spec.wheel_slip_sigma, "plant.wheel_slip_sigma");
  ValidateMotorParams(motor);
  inductive_ = motor.inductance_H > 0.0;
  if (inductive_) {
    sim_require::Require(dt_s * motor.resistance_ohm / motor.inductance_H <= 2.5, kOwner,
                         "dt_s·motor.resistance/motor.inductance (explicit RK4 on the current)",
                         "<= 2.5", dt_s * motor.resistance_ohm / motor.inductance_H);
  }
  // True geometry and mass matrix (file comment of dynamic_plant.h).
  r_l_ = spec.wheel_radius_scale[0] * robot.wheel_radius_m;
  r_r_ = spec.wheel_radius_scale[1] * robot.wheel_radius_m;
  track_ = spec.track_width_scale * robot.track_width_m;
  inv_r_l_ = 1.0 / r_l_;
  inv_r_r_ = 1.0 / r_r_;
  inv_ra_ = 1.0 / motor.resistance_ohm;
  const double jw = robot.wheel_inertia_kgm2;
  const double inv_l2 = 1.0 / (r_l_ * r_l_), inv_r2 = 1.0 / (r_r_ * r_r_);
  const double half = 0.5 * track_;
  m11_ = spec.mass_scale * robot.mass_kg + jw * (inv_l2 + inv_r2);
  m22_ = spec.inertia_scale * robot.inertia_kgm2 + jw * half * half * (inv_l2 + inv_r2);
  m12_ = jw * half * (inv_r2 - inv_l2);
  d_v_ = robot.linear_damping_Nspm;
  d_w_ = robot.angular_damping_Nms;
  slip_sigma_ = spec.wheel_slip_sigma;
  UpdateConstraint();
  SetPose(initial);
}

void DynamicPlant::SetDuty(const WheelPair<double>& duty_percent) {
  if (std::isnan(duty_percent.left) || std::isnan(duty_percent.right)) ++bad_inputs_;
  // Clamp to [−100, 100] %, NaN → 0; V = (DtC/100)·V_s. docs/math.md §4.
  duty_ = {ClampDuty(duty_percent.left), ClampDuty(duty_percent.right)};
  volt_ = {DutyToVoltage(duty_.left, motor_), DutyToVoltage(duty_.right, motor_)};
}

void DynamicPlant::SetPose(const Pose2& pose) {
  state_.x = pose.x;
  state_.y = pose.y;
  state_.h = WrapAngle(pose.h);
  pose_ = {state_.x, state_.y, state_.h};
  c_ = std::cos(state_.h);
  s_ = std::sin(state_.h);
  steps_since_sync_ = 0;
}

bool DynamicPlant::BlockWheel(int wheel, bool blocked) {
  if (wheel == 0) {
    blocked_.left = blocked;
  } else if (wheel == 1) {
    blocked_.right = blocked;
  } else {
    return false;
  }
  UpdateConstraint();
  ProjectVelocity();
  return true;
}

bool DynamicPlant::SetPushForce(std::array<double, 2> force_world_N) {
  if (!(std::isfinite(force_world_N[0]) && std::isfinite(force_world_N[1]))) {
    ++bad_inputs_;
    return false;
  }
  push_ = force_world_N;
  return true;
}

void DynamicPlant::UpdateConstraint() {
  // M⁻¹ of the symmetric 2×2 mass matrix.
  const double det = m11_ * m22_ - m12_ * m12_;
  const double i11 = m22_ / det, i22 = m11_ / det, i12 = -m12_ / det;
  if (blocked_.left && blocked_.right) {
    a11_ = a12_ = a21_ = a22_ = 0.0;
    return;
  }
  a11_ = i11;
  a12_ = a21_ = i12;
  a22_ = i22;
  if (!blocked_.left && !blocked_.right) return;
  // One wheel held, ω_j = c·u = 0: A = P M⁻¹ = M⁻¹ − k kᵀ/(c·k), k = M⁻¹cᵀ.
  const double half = 0.5 * track_;
  const double c1 = blocked_.left ? 1.0 / r_l_ : 1.0 / r_r_;
  const double c2 = blocked_.left ? -half / r_l_ : half / r_r_;
  const double k1 = i11 * c1 + i12 * c2, k2 = i12 * c1 + i22 * c2;
  const double s = c1 * k1 + c2 * k2;
  a11_ -= k1 * k1 / s;
  a12_ -= k1 * k2 / s;
  a21_ = a12_;
  a22_ -= k2 * k2 / s;
}

void DynamicPlant::ProjectVelocity() {
  if (blocked_.left && blocked_.right) {
    state_.v = state_.w = 0.0;
    return;
  }
  if (!blocked_.left && !blocked_.right) return;
  // u ← u − k (c·u)/(c·k): removes the held wheel's rate, keeping the
  // momentum the constraint does not touch (plastic impact).
  const double det = m11_ * m22_ - m12_ * m12_;
  const double i11 = m22_ / det, i22 = m11_ / det, i12 = -m12_ / det;
  const double half = 0.5 * track_;
  const double c1 = blocked_.left ? 1.0 / r_l_ : 1.0 / r_r_;
  const double c2 = blocked_.left ? -half / r_l_ : half / r_r_;
  const double k1 = i11 * c1 + i12 * c2, k2 = i12 * c1 + i22 * c2;
  const double g = (c1 * state_.v + c2 * state_.w) / (c1 * k1 + c2 * k2);
  state_.v -= k1 * g;
  state_.w -= k2 * g;
}

WheelPair<double> DynamicPlant::wheel_rate_radps() const {
  const double half = 0.5 * track_;
  return {blocked_.left ? 0.0 : (state_.v - half * state_.w) / r_l_,
          blocked_.right ? 0.0 : (state_.v + half * state_.w) / r_r_};
}

double DynamicPlant::kinetic_energy_J() const {
  const double v = state_.v, w = state_.w;
  return 0.5 * (m11_ * v * v + 2.0 * m12_ * v * w + m22_ * w * w);
}

// Inlined into Step (four calls a step; as a call it cost a third of the step).
[[gnu::always_inline]] inline DynamicPlant::State DynamicPlant::Rates(const State& s, double c,
                                                                     double sn, double* i_l,
                                        double* i_r, bool* limited) const {
  State d;
  // Wheel rates from the twist on the true geometry (no lateral slip).
  const double half = 0.5 * track_;
  const double w_l = blocked_.left ? 0.0 : (s.v - half * s.w) * inv_r_l_;
  const double w_r = blocked_.right ? 0.0 : (s.v + half * s.w) * inv_r_r_;
  // Armature currents, docs/math.md §4 (sim/dc_motor.h).
  if (inductive_) {
    d.i_l = CurrentDerivative(volt_.left, s.i_l, w_l, motor_, limited);
    d.i_r = CurrentDerivative(volt_.right, s.i_r, w_r, motor_, limited);
    *i_l = s.i_l;
    *i_r = s.i_r;
  } else {
    // i = clip((V − k_E N ω)/R_a), as QuasiStaticCurrent, without the division.
    const MotorCurrent cl = LimitCurrent((volt_.left - BackEmf(w_l, motor_)) * inv_ra_, motor_);
    const MotorCurrent cr = LimitCurrent((volt_.right - BackEmf(w_r, motor_)) * inv_ra_, motor_);
    *i_l = cl.current_A;
    *i_r = cr.current_A;
    *limited = *limited || cl.limited || cr.limited;
  }
  const double tau_l = WheelTorque(*i_l, w_l, motor_);
  const double tau_r = WheelTorque(*i_r, w_r, motor_);
  // Generalised forces Q = Σ τ_j c_jᵀ + push along the heading − damping.
  const double f_l = tau_l * inv_r_l_, f_r = tau_r * inv_r_r_;
  const double q_v = f_l + f_r + push_[0] * c + push_[1] * sn - d_v_ * s.v;
  const double q_w = half * (f_r - f_l) - d_w_ * s.w;
  // u̇ = A Q (A = M⁻¹, projected when a wheel is held).
  d.v = a11_ * q_v + a12_ * q_w;
  d.w = a21_ * q_v + a22_ * q_w;
  d.x = s.v * c;
  d.y = s.v * sn;
  d.h = s.w;
  d.phi_l = w_l;
  d.phi_r = w_r;
  return d;
}

namespace {
// s + a·k, field by field.
template <typename S>
inline S Axpy(const S& s, double a, const S& k) {
  S r;
  r.x = s.x + a * k.x;
  r.y = s.y + a * k.y;
  r.h = s.h + a * k.h;
  r.v = s.v + a * k.v;
  r.w = s.w + a * k.w;
  r.phi_l = s.phi_l + a * k.phi_l;
  r.phi_r = s.phi_r + a * k.phi_r;
  r.i_l = s.i_l + a * k.i_l;
  r.i_r = s.i_r + a * k.i_r;
  return r;
}
}  // namespace

void DynamicPlant::Step() {
  const State s0 = state_;
  const double dt = dt_s_;
  bool limited = false;
  double i_l = 0.0, i_r = 0.0;
  double c = c_, sn = s_;
  // Classic RK4; stage headings by rotating (cos h₀, sin h₀) by h − h₀.
  const State k1 = Rates(s0, c_, s_, &i_l, &i_r, &limited);
  const State s2 = Axpy(s0, 0.5 * dt, k1);
  Rotate(c_, s_, s2.h - s0.h, &c, &sn);
  const State k2 = Rates(s2, c, sn, &i_l, &i_r, &limited);
  const State s3 = Axpy(s0, 0.5 * dt, k2);
  Rotate(c_, s_, s3.h - s0.h, &c, &sn);
  const State k3 = Rates(s3, c, sn, &i_l, &i_r, &limited);
  const State s4 = Axpy(s0, dt, k3);
  Rotate(c_, s_, s4.h - s0.h, &c, &sn);
  const State k4 = Rates(s4, c, sn, &i_l, &i_r, &limited);
  State s;
  const double w6 = dt / 6.0;
  s.x = s0.x + w6 * (k1.x + 2.0 * (k2.x + k3.x) + k4.x);
  s.y = s0.y + w6 * (k1.y + 2.0 * (k2.y + k3.y) + k4.y);
  s.h = s0.h + w6 * (k1.h + 2.0 * (k2.h + k3.h) + k4.h);
  s.v = s0.v + w6 * (k1.v + 2.0 * (k2.v + k3.v) + k4.v);
  s.w = s0.w + w6 * (k1.w + 2.0 * (k2.w + k3.w) + k4.w);
  s.phi_l = s0.phi_l + w6 * (k1.phi_l + 2.0 * (k2.phi_l + k3.phi_l) + k4.phi_l);
  s.phi_r = s0.phi_r + w6 * (k1.phi_r + 2.0 * (k2.phi_r + k3.phi_r) + k4.phi_r);
  if (inductive_) {
    s.i_l = s0.i_l + w6 * (k1.i_l + 2.0 * (k2.i_l + k3.i_l) + k4.i_l);
    s.i_r = s0.i_r + w6 * (k1.i_r + 2.0 * (k2.i_r + k3.i_r) + k4.i_r);
    // The driver's limit holds: clip what RK4 overshot.
    const MotorCurrent cl = LimitCurrent(s.i_l, motor_);
    const MotorCurrent cr = LimitCurrent(s.i_r, motor_);
    s.i_l = cl.current_A;
    s.i_r = cr.current_A;
    limited = limited || cl.limited || cr.limited;
  }
  state_ = s;
  // Held wheels: remove the rounding drift off the constraint.
  if (blocked_.left || blocked_.right) ProjectVelocity();

  // Wheel slip on each wheel's ground travel (file comment of dynamic_plant.h).
  if (slip_sigma_ > 0.0) {
    const double e_l = r_l_ * (state_.phi_l - s0.phi_l) * slip_sigma_ * normal_(slip_rng_);
    const double e_r = r_r_ * (state_.phi_r - s0.phi_r) * slip_sigma_ * normal_(slip_rng_);
    double ce = 1.0, se = 0.0;
    Rotate(c_, s_, state_.h - s0.h, &ce, &se);
    const double dd = 0.5 * (e_l + e_r);
    state_.x += dd * ce;
    state_.y += dd * se;
    state_.h += (e_r - e_l) / track_;
  }

  // Currents at the end of the step.
  if (inductive_) {
    current_ = {state_.i_l, state_.i_r};
  } else {
    const WheelPair<double> rate = wheel_rate_radps();
    const MotorCurrent cl = QuasiStaticCurrent(volt_.left, rate.left, motor_);
    const MotorCurrent cr = QuasiStaticCurrent(volt_.right, rate.right, motor_);
    current_ = {cl.current_A, cr.current_A};
    limited = limited || cl.limited || cr.limited;
  }
  limited_ = limited;
  if (limited) ++limited_steps_;

  // Heading: rotate the cached (cos h, sin h), wrap, re-sync now and then.
  Rotate(c_, s_, state_.h - s0.h, &c, &sn);
  c_ = c;
  s_ = sn;
  if (state_.h >= kPi || state_.h < -kPi) state_.h = WrapAngle(state_.h);
  if (++steps_since_sync_ == 1024) {
    c_ = std::cos(state_.h);
    s_ = std::sin(state_.h);
    steps_since_sync_ = 0;
  }
  pose_ = {state_.x, state_.y, state_.h};
}

}  // namespace diffctl
