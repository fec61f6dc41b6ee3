// The metrics of a lockstep run (the summary, docs/log.md): accumulated every
// control cycle against the simulated truth, turned into a RunSummary at the end.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "config/scenario.h"
#include "core/control_cycle.h"
#include "core/polyline.h"
#include "core/spline.h"
#include "core/supervisor.h"
#include "runtime/lockstep.h"
#include "sim/camera.h"
#include "sim/dynamic_plant.h"

namespace diffctl {

class RunMetrics {
 public:
  /// The cross-track metric on a follow_path is measured against the fitted
  /// path, sampled every kPathSpacing_m.
  static constexpr double kPathSpacing_m = 0.002;

  /// Allocates for the longest follow_path of `scenario`; keeps no reference to it.
  explicit RunMetrics(const Scenario& scenario);

  /// The fitted path of the follow_path now driven; null: none (its plan was
  /// refused or not prepared), so that no path sample is taken.
  void SetPath(const PathSpline* path);

  /// A command was rejected with `message`.
  void OnRejection(std::string message) { summary_.rejections.push_back(std::move(message)); }

  /// The cycle's output was applied: `duty_pct` and, on the dynamic plant,
  /// its driver's state (null on the kinematic one).
  void OnDrive(const WheelPair<double>& duty_pct, const DynamicPlant* dynamic);

  /// One control cycle at `t_s` against `truth`; `ekf` is the cycle's filter
  /// (its estimate, not the record's, which is the truth with perfect state).
  /// Returns the cycle's cross-track sample [m], NaN when there is none.
  double OnCycle(double t_s, const CycleRecord& r, const Ekf& ekf, const Pose2& truth);

  void OnArrival(const ArrivalEvent& event) { summary_.arrival_events.push_back(event); }
  void CountSupervisorStep() { ++summary_.supervisor_steps; }
  void CountPhysicsStep() { ++summary_.physics_steps; }

  /// The summary at the end of the run, from the accumulated metrics and the
  /// final state; `wall_s` the run's wall time, `sim_s` its simulated time.
  /// Call once: the accumulated lists move into the result.
  RunSummary Summarize(const ControlCycle& cycle, const Supervisor& supervisor,
                       const CameraCounters& camera, const Pose2& truth, double wall_s,
                       double sim_s);

 private:
  // Root-mean-square accumulator.
  struct Rms {
    double sum2 = 0.0;
    std::int64_t n = 0;
    void Add(double x) {
      sum2 += x * x;
      ++n;
    }
    double value() const;
  };

  double CrossTrack(const Reference& reference, const Pose2& truth);

  RunSummary summary_;  // the fields accumulated during the run
  Rms cross_track_, err_x_, err_y_, err_h_, est_xy_, est_h_;
  double nees_sum_ = 0.0;
  std::int64_t nees_n_ = 0;
  // The vision blackouts (and 0.1 s after each), left out of the estimate's metrics.
  std::vector<std::pair<double, double>> blackouts_;  // [t0, t1) [s]
  int max_samples_ = 2;
  PolylineTracker polyline_;
  std::vector<Waypoint> samples_;
  bool on_polyline_ = false;
};

}  // namespace diffctl
