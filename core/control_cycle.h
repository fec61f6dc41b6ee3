// One control cycle (docs/architecture.md §2), called by both hosts: the lockstep
// simulator and the real-time node. Allocation-free, lock-free, no I/O;
// memory is allocated in the constructor.
//
// The cycle reads encoder counts and camera fixes, estimates the pose with the
// EKF (odometry alone while the camera is blind), and outputs the desired
// (v_d, ω_d) and, through the MRAC and the duty map, the wheel duties: a
// kinematic plant takes the first, the dynamic plant and real motors the
// second. It never sees the true pose, unless a simulation asks for perfect
// state (CycleInput::pose_override).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include "core/commands.h"
#include "core/ekf.h"
#include "core/gain_design.h"
#include "core/message.h"
#include "core/mrac.h"
#include "core/odometry.h"
#include "core/params.h"
#include "core/planner.h"
#include "core/supervisor.h"
#include "core/tracking_law.h"
#include "core/types.h"

namespace diffctl {

struct CycleInput {
  double t_s = 0.0;                   // the cycle's start time
  EncoderReading encoders;            // Drive::Read: accumulated counts and their time
  std::span<const PoseFix> fixes;     // camera poses delivered since the last cycle
  std::span<const Command> commands;  // received since the last cycle, oldest first
  bool halt = false;                  // the halt flag: honoured first, whatever is queued
  HaltReason halt_reason = HaltReason::kCommand;   // why, when halt
  const SupervisorDecision* supervisor = nullptr;  // decision of the last supervisor step
  // Simulation only (plant.perfect_state): the pose the controller uses
  // instead of the EKF's estimate; the EKF still runs (ekf() has its estimate).
  const Pose2* pose_override = nullptr;
};

/// Everything one cycle used and produced (a log row, a telemetry frame).
struct CycleRecord {
  double t_s = 0.0;
  Pose2 estimate;
  std::array<double, 6> covariance{};  // p_xx, p_xy, p_xh, p_yy, p_yh, p_hh of the estimate
  bool has_covariance = false;
  std::array<double, 3> bias{};  // a_L, a_R, g (docs/math.md §7.1)
  bool has_bias = false;         // ekf.model: bias
  Twist2 measured;               // (v, ω) from the encoders over the last interval
  int fixes_fused = 0;           // camera fixes accepted (or re-initialising) this cycle
  int fixes_rejected = 0;        // gated out, too old, from the future, non-finite
  double nis = NAN;              // d² of the last fix gated this cycle (NaN: none)
  Reference reference;
  PoseError error;
  Twist2 desired;               // (v_d, ω_d) after clamps and wheel saturation
  WheelPair<double> torque_Nm;  // τ_L, τ_R from the MRAC's F and M (docs/math.md §4 eq. 17)
  WheelPair<double> duty_pct;   // duties after the proportional clamp, [-100, 100]
  MracTheta theta{};            // θ̂₁..θ̂₄ (docs/math.md §5)
  bool duty_saturated = false;  // the duty clamp was active
  bool adapted = false;         // θ̂ was updated this cycle
  MotionMode mode = MotionMode::kIdle;
  HaltReason halt_reason = HaltReason::kNone;  // when mode is halted
  bool clamped = false;
  bool wheel_saturated = false;
  bool fault = false;  // a non-finite value made this cycle output zero
};

struct CycleCounters {
  std::int64_t cycles = 0;
  std::int64_t commands_accepted = 0;
  std::int64_t commands_rejected = 0;
  std::int64_t nonfinite_warnings = 0;
  std::int64_t saturated_cycles = 0;       // a velocity clamp or wheel-speed saturation
  std::int64_t duty_saturated_cycles = 0;  // the duty clamp
  std::int64_t adapted_cycles = 0;
  std::int64_t watchdog_stops = 0;  // velocity commands not renewed in time
};

class ControlCycle {
 public:
  /// `context` says what the gains drive (core/gain_design.h): by default an
  /// MRAC inner loop and a camera, as on a real robot.
  explicit ControlCycle(const Params& params, const GainContext& context = {});

  /// Before the first Step: where the robot is believed to start (until a
  /// camera fix says otherwise) and the encoders' reading there. Step
  /// without Start starts at the origin with the first reading.
  void Start(const Pose2& initial_estimate, const EncoderReading& encoders);

  /// One cycle: steps 2–7 of docs/architecture.md §2, in that order (the
  /// host does step 1, Drive::Read, step 8, Drive::Write, and step 9, passing
  /// the returned record on): Estimate, TakeCommands, Track, Actuate. Never
  /// allocates, never throws. A non-finite value anywhere makes the output
  /// zero, counts a warning, and the next cycle starts clean.
  const CycleRecord& Step(const CycleInput& in);

  /// The snapshot the supervisor reads.
  SupervisorInput supervisor_input() const;

  const Planner& planner() const { return planner_; }
  const CycleRecord& record() const { return record_; }
  const CycleCounters& counters() const { return counters_; }
  /// Why the last rejected command was rejected.
  const Message& last_rejection() const { return last_rejection_; }
  /// The gains of the last cycle (scheduled with its reference speed).
  const TrackingGains& gains() const { return gains_; }
  /// The gain design, resolved at construction.
  const GainDesign& gain_design() const { return design_; }
  const Ekf& ekf() const { return ekf_; }
  const MracParams& mrac_params() const { return mrac_params_; }

 private:
  // What Estimate hands the later steps of the cycle.
  struct Estimated {
    WheelMotion motion;  // the encoders' interval
    Pose2 pose;          // what the controller uses: the last good estimate when !ok
    bool ok = false;     // time, interval and estimate usable
  };

  // The steps of Step, in order.
  // Encoders → odometry → EKF predict and fuse; records the estimate.
  Estimated Estimate(const CycleInput& in);
  // Halt, the queued commands, the watchdog, then the supervisor's decision.
  void TakeCommands(const CycleInput& in, const Pose2& estimate);
  // An unusable time or estimate: zero output, and the filter restarted.
  void DropCycle(const CycleInput& in);
  // Planner step, pose error, tracking law and clamps into (v_d, ω_d).
  void Track(const CycleInput& in, const Pose2& estimate);
  // MRAC and duty map into torques and duties; a non-finite result faults.
  void Actuate(const CycleInput& in, const Estimated& e);

  // The encoders' (v, ω) the MRAC follows, with the filter's calibration when asked.
  Twist2 EncoderSpeeds(const CycleInput& in, const WheelMotion& motion) const;
  // Zero output and a reset planner after a non-finite value in Track or Actuate.
  void Fault(const Pose2& estimate, const Twist2& measured);
  // The v_c the hold integral adds this cycle (controller.hold_integral).
  double HoldIntegral(const CycleRecord& r, bool reference_stationary);
  void ApplyCommand(const Command& command, const Pose2& estimate, double t_s);

  Params params_;
  GainDesign design_;
  TrackingGains gains_;
  DriveGeometry geometry_;
  DisplacementReader reader_;
  Ekf ekf_;
  bool started_ = false;
  MracParams mrac_params_;
  MracState mrac_;
  Planner planner_;
  CycleRecord record_;
  CycleCounters counters_;
  Message last_rejection_;
  Pose2 last_estimate_;
  Twist2 prev_accel_;
  bool reference_stationary_ = false;  // this cycle's reference is at rest (set by Track)
  double hold_integral_m_s_ = 0.0;  // ∫ x_e dt in hold [m·s] (controller.hold_integral)
  // The command watchdog: a watched velocity command holds until lease_until_.
  bool lease_active_ = false;
  double lease_until_s_ = 0.0;
};

}  // namespace diffctl
