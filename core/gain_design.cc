#include "core/gain_design.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/kinematics.h"
#include "core/mrac.h"
#include "core/pose_error.h"

namespace diffctl {
namespace {

constexpr double kStepHeading_rad = 0.3;  // the heading error the turn rate must absorb
constexpr double kNoiseShare = 0.1;       // the share of the turn rate the pose noise may take
constexpr double kSettleY_m = 0.005, kSettleH_rad = 0.05;

// printf into a std::string (configuration time only; core/ uses no
// formatting library). std::string arguments are passed as C strings.
inline const char* Arg(const std::string& s) { return s.c_str(); }
inline const char* Arg(const char* s) { return s; }
inline double Arg(double x) { return x; }
template <typename... A>
std::string Printf(const char* format, const A&... args) {
  char buffer[512];
  const int n = std::snprintf(buffer, sizeof buffer, format, Arg(args)...);
  return std::string(buffer, n < 0 ? 0 : std::min<std::size_t>(static_cast<std::size_t>(n), sizeof buffer - 1));
}

// Positive root of a x² + b x − c = 0 (a, b, c ≥ 0); +inf when a = b = 0.
double PositiveRoot(double a, double b, double c) {
  if (a <= 0.0) return b > 0.0 ? c / b : std::numeric_limits<double>::infinity();
  return (-b + std::sqrt(b * b + 4.0 * a * c)) / (2.0 * a);
}

}  // namespace

TrackingGains GainsAt(const GainSchedule& s, double v_r_mps) {
  if (s.mode == GainMode::kManual) return s.manual;
  const double v = std::max(std::isfinite(v_r_mps) ? std::abs(v_r_mps) : 0.0, s.v_min_mps);
  TrackingGains g;
  g.kx = s.kx;
  g.ky = s.omega_n * s.omega_n / (v * v);
  // Chapter form: ω_c = ω_r + K_y v_r y_e + K_h sin h_e, so K_h = 2ζω_n.
  // Kanayama form: ω_c = ω_r + v_r(K_y y_e + K_θ sin h_e), so K_θ = 2ζω_n/|v_r|.
  g.kh = s.law == TrackingLawForm::kKanayama ? 2.0 * s.zeta * s.omega_n / v
                                             : 2.0 * s.zeta * s.omega_n;
  return g;
}

GainDesign DesignGains(const Params& p, const GainContext& context) {
  GainDesign d;
  const ControllerParams& c = p.controller;
  GainSchedule& s = d.schedule;
  s.mode = c.gains;
  s.law = c.law;
  s.manual = {c.kx, c.ky, c.kh};
  // v_min: below half the travel speed K_y stays at its value there, so a
  // lateral error met at low speed (starting, stopping) asks no sharper
  // curvature than at half speed; never below 5 cm/s.
  d.auto_v_min = !c.schedule_speed_min_mps.has_value();
  s.v_min_mps = c.schedule_speed_min_mps.value_or(std::max(0.05, 0.5 * p.planner.speed_mps));
  d.design_speed_mps = p.planner.speed_mps;

  // What the motors allow (docs/math.md §4), and what the limits allow of it.
  const MotorParams& m = p.motor;
  const RobotParams& r = p.robot;
  const MracTheta theta = MracThetaFromModel(r, m);
  Capability& cap = d.capability;
  const double current = std::min(m.supply_voltage_V / m.resistance_ohm, m.current_limit_A);
  cap.stall_torque_Nm = m.efficiency * m.gear_ratio * m.torque_constant_NmpA * current;
  cap.no_load_wheel_radps = m.back_emf_constant_Vspr > 0.0
                                ? m.supply_voltage_V / (m.back_emf_constant_Vspr * m.gear_ratio)
                                : std::numeric_limits<double>::infinity();
  const double R = r.wheel_radius_m, L = r.track_width_m;
  cap.accel_motor_mps2 = 2.0 * cap.stall_torque_Nm / (R * theta[0]);
  cap.angular_accel_motor_radps2 = L * cap.stall_torque_Nm / (R * theta[2]);
  cap.turn_rate_motor_radps = 2.0 * R * cap.no_load_wheel_radps / L;
  cap.accel_avail_mps2 = std::min(p.limits.accel_max_mps2, cap.accel_motor_mps2);
  cap.angular_accel_avail_radps2 =
      std::min(p.limits.angular_accel_max_radps2, cap.angular_accel_motor_radps2);
  cap.turn_rate_avail_radps =
      std::min(p.limits.w_max_radps,
               2.0 * R * std::min(p.limits.wheel_speed_max_radps, cap.no_load_wheel_radps) / L);

  // ζ and ω_n.
  const bool inner = !context.ideal_actuation;
  d.auto_damping = !c.damping.has_value();
  // ζ = 1 on either plant. docs/math.md §10 P9 has 0.9 on the ideal plant; here
  // that overshoots the 10 cm / 0.3 rad step by 2.4 mm (the turn-rate clamp
  // adds to the linear 0.2 mm), ζ = 1 settles as fast without (docs/tuning.md).
  s.zeta = c.damping.value_or(1.0);
  d.auto_bandwidth = !c.bandwidth.has_value();
  const double T = c.period_s;
  auto bound = [&](std::string name, double w, std::string why) {
    d.bounds.push_back({std::move(name), w, std::move(why)});
  };
  if (inner) {
    bound("inner loop", c.reference_bandwidth / 5.0,
          Printf("a_m/5 = %.4g/5: the MRAC reference model (controller.reference_bandwidth) "
                 "stays five times faster than the tracking",
                 c.reference_bandwidth));
  }
  bound("control period", 0.12 / T,
        Printf("0.12/T_c = 0.12/%.4g s: sampled every controller.period, the loop keeps its "
               "phase margin",
               T));
  bound("turn rate", cap.turn_rate_avail_radps / (2.0 * s.zeta * kStepHeading_rad),
        Printf("Ω/(2ζ·0.3 rad) = %.4g/(2·%.3g·0.3): a 0.3 rad heading error fits the "
                    "turn rate",
                    cap.turn_rate_avail_radps, s.zeta));
  if (inner) {
    bound("angular acceleration", std::sqrt(cap.angular_accel_avail_radps2 / kStepHeading_rad),
          Printf("√(α/0.3 rad) = √(%.4g/0.3): and its angular acceleration",
                      cap.angular_accel_avail_radps2));
  }
  if (context.noisy_pose) {
    const double v = std::max(d.design_speed_mps, s.v_min_mps);
    const double sxy = p.ekf.vision_sigma_xy_m, sh = p.ekf.vision_sigma_h_rad;
    bound("pose noise",
          PositiveRoot(sxy / v, 2.0 * s.zeta * sh, kNoiseShare * cap.turn_rate_avail_radps),
          Printf("ω_n²σ_xy/v + 2ζω_nσ_h ≤ 0.1 Ω with σ_xy = %.3g m, σ_h = %.3g rad, "
                      "v = %.3g m/s: camera noise takes at most a tenth of the turn rate",
                      sxy, sh, v));
  }
  if (d.auto_bandwidth) {
    const auto smallest = std::min_element(
        d.bounds.begin(), d.bounds.end(),
        [](const BandwidthBound& a, const BandwidthBound& b) { return a.omega_n < b.omega_n; });
    s.omega_n = smallest->omega_n;
    d.binding = smallest->name;
  } else {
    s.omega_n = *c.bandwidth;
  }
  d.auto_kx = !c.longitudinal_bandwidth.has_value();
  s.kx = c.longitudinal_bandwidth.value_or(inner ? s.omega_n / 3.0 : 0.6 / T);
  d.gains_at_design_speed = GainsAt(s, d.design_speed_mps);

  // Do the planner's ramps, the reference model and the motors agree?
  const double a_r = p.planner.accel_mps2.value_or(p.limits.accel_max_mps2 / 1.2);
  const double alpha_r = p.planner.turn_accel_radps2.value_or(p.limits.angular_accel_max_radps2 / 1.2);
  if (p.limits.accel_max_mps2 > cap.accel_motor_mps2) {
    d.notes.push_back(Printf(
        "limits.accel_max = %.3g m/s² exceeds what the motors give at stall, %.3g m/s²: "
        "references will saturate the drive",
        p.limits.accel_max_mps2, cap.accel_motor_mps2));
  } else if (p.limits.accel_max_mps2 < 0.25 * cap.accel_motor_mps2) {
    d.notes.push_back(Printf(
        "limits.accel_max = %.3g m/s² is below a quarter of what the motors give, %.3g m/s²",
        p.limits.accel_max_mps2, cap.accel_motor_mps2));
  }
  if (p.limits.angular_accel_max_radps2 > cap.angular_accel_motor_radps2) {
    d.notes.push_back(Printf(
        "limits.angular_accel_max = %.3g rad/s² exceeds what the motors give, %.3g rad/s²",
        p.limits.angular_accel_max_radps2, cap.angular_accel_motor_radps2));
  }
  if (a_r > p.limits.accel_max_mps2 / 1.2 + 1e-12 || alpha_r > p.limits.angular_accel_max_radps2 / 1.2 + 1e-12) {
    d.notes.push_back(
        "the planner's ramps (planner.accel, planner.turn_accel) leave less than 1.2× headroom "
        "below limits.accel_max and limits.angular_accel_max, which the reference model needs "
        "to follow them");
  }
  return d;
}

StepPrediction PredictStep(const Params& p, const GainDesign& d, double v, double y0, double h0,
                           double duration_s) {
  StepPrediction out;
  out.speed_mps = v;
  out.y0_m = y0;
  out.h0_rad = h0;
  out.duration_s = duration_s;
  const TrackingGains g = GainsAt(d.schedule, v);
  const double T = p.controller.period_s;
  const double sign0 = y0 > 0.0 ? 1.0 : (y0 < 0.0 ? -1.0 : (h0 > 0.0 ? 1.0 : -1.0));

  // Linear model: ÿ + K_h' ẏ + K_y v² y = 0 with ẏ = v h (robot's offset y, heading h).
  const double kh_lin = d.schedule.law == TrackingLawForm::kKanayama ? g.kh * std::abs(v) : g.kh;
  {
    double y = y0, yd = v * h0;
    const double dt = 1e-4;
    const int n = static_cast<int>(std::ceil(duration_s / dt));
    for (int k = 0; k <= n; ++k) {
      const double t = k * dt;
      const double h = v != 0.0 ? yd / v : 0.0;
      if (std::abs(y) > kSettleY_m || std::abs(h) > kSettleH_rad) out.settle_s = t;
      out.overshoot_m = std::max(out.overshoot_m, -sign0 * y);
      // ω_c − ω_r = −(K_y v y + K_h h) in the robot's offset coordinates.
      out.peak_turn_radps = std::max(out.peak_turn_radps, std::abs(g.ky * v * y + kh_lin * h));
      // Semi-implicit Euler on the linear ODE (dt ≪ 1/ω_n).
      const double ydd = -kh_lin * yd - g.ky * v * v * y;
      yd += dt * ydd;
      y += dt * yd;
    }
    out.turn_margin = out.peak_turn_radps > 0.0 ? d.capability.turn_rate_avail_radps / out.peak_turn_radps
                                                : std::numeric_limits<double>::infinity();
  }

  // Sampled: the ideal unicycle at T_c with the law and its clamps.
  {
    const DriveGeometry geometry = p.robot.geometry();
    Pose2 robot{0.0, y0, h0};
    double sum_y2 = 0.0;
    const int n = static_cast<int>(std::ceil(duration_s / T));
    for (int k = 0; k < n; ++k) {
      const double t = k * T;
      if (std::abs(robot.y) > kSettleY_m || std::abs(WrapAngle(robot.h)) > kSettleH_rad) {
        out.sampled_settle_s = t;
      }
      out.sampled_overshoot_m = std::max(out.sampled_overshoot_m, -sign0 * robot.y);
      sum_y2 += robot.y * robot.y;
      const Pose2 ref{v * t, 0.0, 0.0};
      const PoseError e = ComputePoseError(robot, ref);
      const Twist2 raw = TrackingLaw(p.controller.law, g, e, {v, 0.0});
      const LimitedTwist lim = LimitTwist(p.limits, geometry, raw);
      if (lim.clamped || lim.wheel_saturated) ++out.sampled_saturated_cycles;
      robot = IntegrateUnicycle(robot, lim.twist, T);
    }
    out.sampled_rms_y_m = n > 0 ? std::sqrt(sum_y2 / n) : 0.0;
  }
  return out;
}

std::vector<std::string> DescribeDesign(const GainDesign& d) {
  std::vector<std::string> lines;
  const GainSchedule& s = d.schedule;
  const Capability& c = d.capability;
  if (s.mode == GainMode::kManual) {
    lines.push_back(Printf("gains: manual, K_x = %.4g 1/s, K_y = %.4g 1/m², K_h = %.4g",
                                s.manual.kx, s.manual.ky, s.manual.kh));
    return lines;
  }
  lines.push_back(Printf(
      "motors: stall torque %.3g N·m a wheel, no-load wheel speed %.3g rad/s; they give "
      "%.3g m/s², %.3g rad/s², %.3g rad/s",
      c.stall_torque_Nm, c.no_load_wheel_radps, c.accel_motor_mps2, c.angular_accel_motor_radps2,
      c.turn_rate_motor_radps));
  lines.push_back(Printf(
      "available (limits and motors): %.3g m/s², %.3g rad/s², turn rate %.3g rad/s",
      c.accel_avail_mps2, c.angular_accel_avail_radps2, c.turn_rate_avail_radps));
  for (const BandwidthBound& b : d.bounds) {
    lines.push_back(Printf("  ω_n ≤ %7.3f rad/s  %-21s %s%s", b.omega_n, b.name, b.why,
                                d.auto_bandwidth && b.name == d.binding ? "  <- binding" : ""));
  }
  lines.push_back(Printf("ω_n = %.4g rad/s (%s), ζ = %.3g (%s), K_x = %.4g 1/s (%s), "
                              "v_min = %.3g m/s (%s)",
                              s.omega_n, d.auto_bandwidth ? "auto: " + d.binding : "configured",
                              s.zeta, d.auto_damping ? "auto" : "configured", s.kx,
                              d.auto_kx ? "auto" : "configured", s.v_min_mps,
                              d.auto_v_min ? "auto" : "configured"));
  lines.push_back(Printf(
      "at the planner's %.3g m/s: K_y = ω_n²/v² = %.5g 1/m², %s = %.4g, K_x = %.4g 1/s",
      d.design_speed_mps, d.gains_at_design_speed.ky,
      s.law == TrackingLawForm::kKanayama ? "K_θ = 2ζω_n/v" : "K_h = 2ζω_n", d.gains_at_design_speed.kh,
      d.gains_at_design_speed.kx));
  for (const std::string& note : d.notes) lines.push_back("note: " + note);
  return lines;
}

}  // namespace diffctl
