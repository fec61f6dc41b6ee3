// Parameters of the robot and of every controller part, with docs/math.md's
// defaults. These are plain values: the config/ layer fills them from YAML and
// validates ranges (docs/config.md lists every key with unit and range); core/
// only reads them. `std::nullopt` marks a value derived from the others
// ("auto" in YAML); Resolve*() functions compute it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/kinematics.h"

namespace diffctl {

/// The robot body. docs/math.md §4 "Robot defaults (assumed)".
struct RobotParams {
  double mass_kg = 0.6;               // m
  double inertia_kgm2 = 6e-4;         // I about the axle midpoint
  double wheel_radius_m = 0.025;      // R
  double track_width_m = 0.07;        // L, full distance between the wheels
  double wheel_inertia_kgm2 = 2e-6;   // J_w = J_wheel + N² J_rotor, per wheel (assumed)
  double linear_damping_Nspm = 0.2;   // d_v
  double angular_damping_Nms = 2e-4;  // d_ω

  DriveGeometry geometry() const { return {wheel_radius_m, track_width_m}; }
};

/// DC motor + gearbox + H-bridge per wheel. docs/math.md §4 "Motor defaults".
struct MotorParams {
  double supply_voltage_V = 12.0;             // V_s
  double gear_ratio = 3.71;                   // N, motor turns per wheel turn
  double torque_constant_NmpA = 2.0534e-3;    // k_M of the true motor
  double back_emf_constant_Vspr = 2.0534e-3;  // k_E [V·s/rad]
  double resistance_ohm = 30.0;               // R_a
  double inductance_H = 0.0;                  // L_a (0: current follows voltage at once)
  double current_limit_A = 0.4;               // I_max of the driver
  double current_constant_ApNm = 487.0;       // k_i at the motor shaft (0.487 A/mN·m)
  double efficiency = 1.0;                    // η
  double viscous_friction_Nms = 0.0;          // b_w at the wheel
  double coulomb_friction_Nm = 0.0;           // τ_c at the wheel
};

/// Quadrature encoder on the motor shaft. docs/math.md §6.
struct EncoderParams {
  int pulses_per_rev = 512;  // per motor revolution, before quadrature
  int quadrature = 4;        // edges counted per pulse (1, 2 or 4)
};

enum class WheelSaturation { kKeepTurnRate, kKeepCurvature };

/// What the robot may be asked to do. docs/math.md §2 clamps, §9 wheel saturation.
struct LimitsParams {
  double v_max_mps = 0.5;                 // |v_c| ≤ v_max
  double w_max_radps = 6.0;               // |ω_c| ≤ ω_max
  double wheel_speed_max_radps = 20.0;    // |ω_wheel| ≤ this (0.5 m/s at R = 25 mm)
  double accel_max_mps2 = 0.3;            // what the motors can give (rac: F_max/m ≈ 0.4)
  double angular_accel_max_radps2 = 8.0;  // likewise for rotation
  WheelSaturation saturation = WheelSaturation::kKeepTurnRate;
};

enum class TrackingLawForm { kChapter, kKanayama, kPurePursuit };
enum class GainMode { kManual, kBandwidth };

/// Outer (kinematic) and inner (MRAC) control. docs/math.md §2, §5.
struct ControllerParams {
  double period_s = 0.052;  // T_c
  TrackingLawForm law = TrackingLawForm::kChapter;
  GainMode gains = GainMode::kBandwidth;  // core/gain_design.h
  double kx = 1.0;                      // K_x [1/s]
  double ky = 36.0;                     // K_y [1/m²] (kanayama form: K_y [1/m²] too)
  double kh = 2.4;                      // K_h [1/s] (kanayama form: K_θ [1/m])
  double lookahead_m = 0.05;            // pure_pursuit: L = lookahead + lookahead_time·|v_r|
  double lookahead_time_s = 0.5;
  std::optional<double> bandwidth;               // ω_n [rad/s]; nullopt = auto
  std::optional<double> damping;                 // ζ; nullopt = auto
  std::optional<double> longitudinal_bandwidth;  // K_x under `bandwidth` gains [1/s]; nullopt = auto
  std::optional<double> schedule_speed_min_mps;  // v_min: K_y = ω_n²/max(|v_r|, v_min)²; nullopt = auto
  bool adaptive = true;                 // MRAC on/off
  std::optional<double> hold_integral;  // K_i [1/s²] of ∫x_e in hold; nullopt = auto (K_x²/2); 0 = off
  bool calibrated_speeds = true;        // MRAC's measured v, ω with the filter's wheel/track calibration
  double reference_bandwidth = 6.0;     // a_m [1/s]
  double kv = 2.4;                      // K_v [N·s/m]
  double kw = 2.4e-3;                   // K_ω [N·m·s]
  std::array<double, 4> epsilon{110.0, 6.0, 0.01, 1.3e-3};  // adaptation gains ε₁..ε₄
  double adaptation_filter_s = 0.05;  // τ_f: e and φ low-passed alike for adaptation; 0 = off
  std::optional<std::array<double, 4>> theta_min;  // nullopt = [0.25, 0.25·0, ...]×nominal
  std::optional<std::array<double, 4>> theta_max;  // nullopt = 4×nominal
};

enum class PlannerMode { kGhost, kChapter };

/// Virtual points and ghost profiles. docs/math.md §3, §9, §10 P1–P2.
struct PlannerParams {
  PlannerMode mode = PlannerMode::kGhost;
  double spacing_m = 0.05;                   // Δs between virtual points
  std::optional<double> accel_mps2;          // A_r; nullopt = limits.accel_max / 1.2
  std::optional<double> turn_rate_radps;     // Ω;   nullopt = limits.w_max / 1.2 (ghost mode)
  std::optional<double> turn_accel_radps2;   // α;   nullopt = limits.angular_accel_max / 1.2
  double turn_in_place_threshold_rad = 0.5;  // |θ_v| above this: turn first
  double speed_mps = 0.3;                    // v_f of set_point / set_trajectory legs
  double leash_m = 0.1;                      // x_l: the ghost waits beyond it
  int max_path_points = 20000;               // capacity for follow_path (allocated once)
  double path_tolerance_m = 0.005;           // follow_path fits within this of every point
  int path_slots = 4;                        // follow_path plans (and set_trajectory lists) per source
  int max_trajectory_points = 1000;          // capacity for set_trajectory
};

/// Distance-to-target supervision. docs/math.md §3.
struct SupervisorParams {
  double period_s = 0.1;               // T_s
  double arrival_tolerance_m = 0.016;  // d_arr, default per point
  double tolerance_x_m = 0.016;        // virtual point "achieved" window
  double tolerance_y_m = 0.010;
  double tolerance_h_rad = 0.5;
  double pass_by_distance_m = 0.05;     // passed-by arrival only this close
  double heading_tolerance_rad = 0.05;  // final turn to h_T done within this
  double arrival_timeout_s = 10.0;      // after the ghost reached a target; 0 = never abort
  double command_timeout_s = 0.5;       // velocity-command watchdog; 0 disables
};

enum class EkfModel { kBias, kPose };

/// Extended Kalman filter. docs/math.md §7, §7.1.
struct EkfParams {
  EkfModel model = EkfModel::kBias;
  double slip_k = 0.02;             // k_s
  double odometry_k_m = 0.0;        // k_d
  double odometry_sigma0_m = 3e-5;  // σ₀
  double process_noise = 1e-6;      // q_a = q_g per 10 ms
  std::array<double, 3> bias_prior{0.005, 0.005, 0.02};
  double bias_walk = 1e-6;
  double vision_sigma_xy_m = 0.005;
  double vision_sigma_h_rad = 0.02;
  double gate_probability = 0.999;
  int reinit_after_rejections = 3;
  double history_s = 0.5;
};

enum class SchedulingPolicy { kFifo, kOther };
enum class OverrunPolicy { kWarn, kHalt };

/// Real-time host (docs/realtime.md) and the simulator's physics rate.
struct RuntimeParams {
  SchedulingPolicy policy = SchedulingPolicy::kFifo;
  std::array<int, 5> priorities{80, 70, 60, 50,
                                20};  // control, supervisor, vision, script, log
  int cpu_affinity = -1;              // -1: no pinning
  bool lock_memory = true;
  double physics_rate_hz = 1000;  // simulator plant step rate
  OverrunPolicy overrun_policy = OverrunPolicy::kWarn;
  int overrun_halt_after = 5;
};

/// The command server (docs/protocol.md): limits of each client connection.
struct ServerParams {
  int max_connections = 32;
  double rate_limit_hz = 200.0;  // sustained requests a second per connection
  double rate_burst = 100.0;     // requests a connection may send at once
  double idle_timeout_s = 300.0; // no byte for this long: the connection is closed
  double line_timeout_s = 10.0;  // a started line not ended within this: error, closed
  int max_line_bytes = 1 << 20;  // a request line (a WebSocket message) at most this long
};

/// The motor board on a serial link (docs/board.md). An empty port: the
/// simulated robot.
struct BoardParams {
  std::string port;                  // /dev/ttyUSB0, /dev/ttyACM0, a pty
  int baud = 1'000'000;              // UART only (USB CDC-ACM and ptys ignore it)
  double watchdog_s = 0.2;           // the board stops the motors without a DUTY this long
  double stream_period_s = 0.002;    // the board sends STATE this often
  bool invert_left_encoder = false;  // the board negates that wheel's counts
  bool invert_right_encoder = false;
  bool invert_left_motor = false;    // the board negates that wheel's duty
  bool invert_right_motor = false;
  bool brake = false;                // stopped motors shorted (brake), else coasting
};

enum class PoseSourceType { kSim, kNone, kSslVision, kUdp };
enum class SslTeam { kYellow, kBlue };

/// Where absolute poses come from (docs/pose-sources.md).
struct PoseSourceParams {
  PoseSourceType type = PoseSourceType::kSim;
  std::string listen;                 // address:port; empty: the type's default
  std::string interface;              // a multicast group is joined on this local address; empty: any
  SslTeam team = SslTeam::kYellow;    // ssl_vision
  int robot_id = 0;                   // ssl_vision; udp: datagrams with another "id" are dropped
  double min_confidence = 0.5;        // ssl_vision
  std::vector<int> cameras;           // ssl_vision camera ids used; empty: all
  double max_rate_hz = 400;           // fixes a second passed on; more are dropped (a flood)
};

/// The playing field: set_point targets must lie inside it.
struct FieldParams {
  double x_min_m = -2.5;
  double x_max_m = 2.5;
  double y_min_m = -2.0;
  double y_max_m = 2.0;
};

/// Every parameter of one robot + controller (docs/config.md).
struct Params {
  RobotParams robot;
  MotorParams motor;
  EncoderParams encoder;
  LimitsParams limits;
  ControllerParams controller;
  PlannerParams planner;
  SupervisorParams supervisor;
  EkfParams ekf;
  RuntimeParams runtime;
  ServerParams server;
  FieldParams field;
  BoardParams board;
  PoseSourceParams pose_source;
};

/// Planner ramps after "auto" is resolved from the limits (docs/math.md §10 P1).
struct PlannerRamps {
  double accel_mps2;         // A_r
  double turn_rate_radps;    // Ω
  double turn_accel_radps2;  // α
};
PlannerRamps ResolvePlannerRamps(const Params& params);

}  // namespace diffctl
