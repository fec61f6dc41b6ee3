// The lockstep host (docs/architecture.md §4): one thread, simulated time, deterministic
// for a given scenario and seed. The plant steps at runtime.physics_rate, the
// control cycle runs every controller.period and the supervisor every
// supervisor.period, on one integer grid of physics steps.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "config/scenario.h"
#include "core/gain_design.h"
#include "core/control_cycle.h"
#include "runtime/drive.h"

namespace diffctl {

/// Receives every control cycle of a run (log writer, telemetry).
class CycleSink {
 public:
  virtual ~CycleSink() = default;
  /// `true_pose`: the plant's pose at the cycle's start time;
  /// `cross_track_m`: the metric's sample of this cycle, NaN when none.
  virtual void OnCycle(const CycleRecord& record, const Pose2& true_pose, double cross_track_m) = 0;
  /// The same with the drive's link health of that cycle (a motor board's;
  /// null without one). By default the link is not recorded.
  virtual void OnCycle(const CycleRecord& record, const Pose2& true_pose, double cross_track_m,
                       const LinkHealth* /*link*/) {
    OnCycle(record, true_pose, cross_track_m);
  }
  /// After the last cycle, before RunLockstep stops its clock (a sink that
  /// works in the background completes its work here, so the run's wall
  /// time includes it). May throw.
  virtual void Finish() {}
};

/// One arrival reported by the supervisor.
struct ArrivalEvent {
  double t_s = 0.0;
  int index = 0;
  double distance_m = 0.0;    // d the supervisor saw (estimate)
  double true_error_m = 0.0;  // true distance to the target at that time
  bool passed = false;
};

/// The metrics of a run (the summary, docs/log.md).
struct RunSummary {
  // Tracking.
  double rms_cross_track_m = 0.0;
  double max_cross_track_m = 0.0;
  std::int64_t cross_track_samples = 0;
  double rms_error_x_m = 0.0, rms_error_y_m = 0.0, rms_error_h_rad = 0.0;
  double final_position_error_m = 0.0;
  double final_heading_error_rad = 0.0;
  // Estimation (estimate vs truth, every control cycle).
  double ekf_rmse_xy_m = 0.0;
  double ekf_rmse_h_rad = 0.0;
  double ekf_max_error_xy_m = 0.0;
  double ekf_max_error_blackout_m = 0.0;     // within vision_blackout events (+ 0.1 s)
  std::optional<double> ekf_nees_mean;       // mean NEES of the pose (docs/math.md §7)
  std::array<double, 3> final_bias{};        // a_L, a_R, g at the end
  double final_position_sigma_m = 0.0;       // √(P_xx + P_yy) at the end
  std::array<double, 3> final_bias_sigma{};  // σ of a_L, a_R, g at the end
  std::int64_t vision_accepted = 0;          // fixes fused (incl. (re)initialisations)
  std::int64_t vision_rejected = 0;          // gated out, too old, from the future, non-finite
  std::int64_t vision_reinitialized = 0;
  std::int64_t camera_captured = 0, camera_dropped = 0, camera_delivered = 0;
  // Run.
  std::int64_t cycles = 0;
  std::int64_t physics_steps = 0;
  std::int64_t supervisor_steps = 0;
  double wall_s = 0.0;
  double sim_s = 0.0;
  double realtime_factor = 0.0;
  // Counters.
  std::int64_t commands_accepted = 0;
  std::int64_t commands_rejected = 0;
  std::int64_t nonfinite_warnings = 0;
  std::int64_t saturated_cycles = 0;       // velocity clamps or wheel-speed saturation
  std::int64_t duty_saturated_cycles = 0;  // the duty clamp (docs/math.md §4)
  std::int64_t adapted_cycles = 0;         // cycles in which θ̂ was updated
  std::int64_t current_limited_cycles = 0; // the driver's current limit was active (dynamic plant)
  double max_abs_duty_pct = 0.0;
  double max_current_A = 0.0;
  std::array<double, 4> final_theta{};     // θ̂₁..θ̂₄ at the end
  std::int64_t points_achieved = 0;
  std::int64_t points_missed = 0;
  std::int64_t arrivals = 0;
  std::int64_t pass_bys = 0;
  std::int64_t aborts = 0;
  std::int64_t retries = 0;  // legs re-planned from the estimate by the supervisor
  std::int64_t unconfirmed_targets = 0;
  std::string final_mode;
  Pose2 final_pose;  // true
  std::vector<ArrivalEvent> arrival_events;
  std::vector<std::string> rejections;  // messages of rejected commands
  std::vector<std::string> gain_design; // the outer gains and how they were chosen (DescribeDesign)
};

/// Optional hooks of a run; none of them changes its results (the summary
/// but wall_s and realtime_factor is the same bit for bit with and without).
struct LockstepOptions {
  /// Called on the run's thread with the simulated time done [s] and the
  /// run's total (the scenario's duration on the physics grid): after every
  /// `progress_every_cycles`-th control cycle, and once after the last cycle
  /// (after the sink's Finish) with sim_s == total_s; sim_s increases
  /// strictly from call to call. Empty: never called, at no cost. May throw
  /// (the run stops, the exception propagates).
  std::function<void(double sim_s, double total_s)> progress;
  std::int64_t progress_every_cycles = 100;  // values below 1 count as 1
};

/// Runs a scenario in lockstep. `sink` may be null. Throws ConfigError when
/// the scenario's periods are not on the physics grid.
RunSummary RunLockstep(const Scenario& scenario, CycleSink* sink);
RunSummary RunLockstep(const Scenario& scenario, CycleSink* sink, const LockstepOptions& options);

/// What the scenario's gains drive (core/gain_design.h): the ideal unicycle
/// when plant.model is kinematic, a noisy pose unless plant.perfect_state or
/// the camera is off.
GainContext GainContextOf(const Scenario& scenario);

}  // namespace diffctl
