// One-dimensional motion profiles in closed form, for the planner's ghost
// (docs/math.md §10 P2): a trapezoid that reaches a distance with zero speed
// exactly, and a ramp to a constant speed. Evaluated at any time, so the
// ghost can also be looked at one tick ahead (feed-forward, P3).
#pragma once

namespace diffctl {

/// Position, speed and acceleration of a 1-D profile at one time.
struct ProfileState {
  double s = 0.0;  // [m] or [rad]
  double v = 0.0;  // [m/s] or [rad/s]
  double a = 0.0;  // [m/s²] or [rad/s²]
};

/// Travels `distance` ≥ 0 starting at speed v0 ≥ 0 (towards the goal) and
/// ending at rest, with |v| ≤ v_max and |a| ≤ accel: accelerate (or slow) to
/// the peak speed, cruise, brake. When v0 is too fast to stop within the
/// distance at `accel`, it brakes harder, at v0²/(2·distance), in one phase.
class TrapezoidProfile {
 public:
  TrapezoidProfile() = default;
  TrapezoidProfile(double distance, double v0, double v_max, double accel);

  ProfileState At(double t_s) const;
  double duration_s() const { return t3_; }
  double distance() const { return distance_; }
  double peak_speed() const { return v_peak_; }

 private:
  double distance_ = 0.0;
  double v0_ = 0.0;
  double v_peak_ = 0.0;
  double a1_ = 0.0;                        // signed acceleration of phase 1 (v0 → v_peak)
  double a3_ = 0.0;                        // deceleration magnitude of phase 3 (v_peak → 0)
  double t1_ = 0.0, t2_ = 0.0, t3_ = 0.0;  // phase end times [s]
  double s1_ = 0.0, s2_ = 0.0;             // distance at t1, t2
};

/// From speed v0 to v_target at |a| = accel, then constant; unbounded travel.
class RampProfile {
 public:
  RampProfile() = default;
  RampProfile(double v0, double v_target, double accel);

  ProfileState At(double t_s) const;
  double ramp_duration_s() const { return t1_; }

 private:
  double v0_ = 0.0;
  double v_target_ = 0.0;
  double a_ = 0.0;   // signed
  double t1_ = 0.0;  // end of the ramp [s]
  double s1_ = 0.0;
};

}  // namespace diffctl
