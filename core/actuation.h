// Force/moment ↔ wheel torques and the torque → duty map with its
// proportional clamp. docs/math.md §4 (eq. 17 inverted, eq. 18–24, "Clamp").
#pragma once

#include "core/kinematics.h"
#include "core/params.h"
#include "core/types.h"

namespace diffctl {

/// Body force along the heading and moment about the axle midpoint.
struct ForceMoment {
  double force_N = 0.0;    // F [N]
  double moment_Nm = 0.0;  // M [N·m], CCW positive
};

/// Eq. 17 inverted (docs/math.md §4): τ_R = RF/2 + RM/L, τ_L = RF/2 − RM/L [N·m at the wheel].
WheelPair<double> WheelTorquesFromForceMoment(double F_N, double M_Nm,
                                              const DriveGeometry& geometry);

/// The inverse (docs/math.md §4 reduced form): F = (τ_L + τ_R)/R, M = L(τ_R − τ_L)/(2R).
ForceMoment ForceMomentFromWheelTorques(const WheelPair<double>& torque_Nm,
                                        const DriveGeometry& geometry);

/// Driver gain k_ap = 100/I_max [%/A] (docs/math.md §4: 250 %/A for I_max = 0.4 A).
double DutyPerAmp(const MotorParams& motor);

/// Combined map DtC = k_ap·k_i·τ_w/(Nη) [%/(N·m) at the wheel] (docs/math.md eq. 18–24:
/// τ_m = τ_w/(Nη), I = k_i τ_m, DtC = k_ap I). 32 817 %/(N·m) for the defaults.
double DutyPerWheelTorque(const MotorParams& motor);

/// Wheel torque at which the duty reaches ±100 %: 100/DutyPerWheelTorque [N·m].
double WheelTorqueAtFullDuty(const MotorParams& motor);

/// The duties of one tick.
struct DutyCommand {
  WheelPair<double> duty_pct;  // DtC_L, DtC_R in [−100, 100] [%]
  double scale = 1.0;          // factor the clamp applied to both wheels (1: none)
  bool saturated = false;      // the clamp was active (or a fault zeroed the output)
  bool fault = false;          // a non-finite torque or gain: duties are 0
};

/// Torque → duty per wheel (DutyPerWheelTorque), then the proportional clamp:
/// if max_j |DtC_j| > 100 both duties are scaled by 100/max, which keeps F:M,
/// and the tick is flagged saturated (docs/math.md §4 "Clamp"). A non-finite input
/// (or map gain) gives duty 0 on both wheels with `fault` (and `saturated`)
/// set. Never throws, never allocates.
DutyCommand DutiesFromWheelTorques(const WheelPair<double>& torque_Nm, const MotorParams& motor);

}  // namespace diffctl
