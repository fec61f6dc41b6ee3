#include "runtime/run_metrics.h"

#include <algorithm>
#include <cmath>

#include "core/pose_error.h"

namespace diffctl {
namespace {

// The most samples the fitted path of any of the scenario's follow_path needs.
int MaxPathSamples(const Scenario& scenario) {
  int max_samples = 2;
  for (const TimedCommand& c : scenario.commands) {
    if (c.command.type != CommandType::kFollowPath) continue;
    double chord_m = 0.0;
    for (std::size_t i = 1; i < c.command.points.size(); ++i) {
      chord_m += std::hypot(c.command.points[i].x_m - c.command.points[i - 1].x_m,
                            c.command.points[i].y_m - c.command.points[i - 1].y_m);
    }
    // The fitted path is at most a little longer than its chords.
    max_samples = std::max(
        max_samples, static_cast<int>(std::ceil(1.5 * chord_m / RunMetrics::kPathSpacing_m)) + 2);
  }
  return max_samples;
}

}  // namespace

double RunMetrics::Rms::value() const {
  return n > 0 ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0;
}

RunMetrics::RunMetrics(const Scenario& scenario)
    : max_samples_(MaxPathSamples(scenario)),
      polyline_(max_samples_),
      samples_(static_cast<std::size_t>(max_samples_)) {
  for (const EventSpec& e : scenario.events) {
    if (e.type == EventType::kVisionBlackout) {
      blackouts_.emplace_back(e.t_s, e.t_s + e.duration_s + 0.1);
    }
  }
}

void RunMetrics::SetPath(const PathSpline* path) {
  on_polyline_ = false;
  if (path == nullptr) return;
  const double length = path->length_m();
  const int n =
      std::clamp(static_cast<int>(std::ceil(length / kPathSpacing_m)) + 1, 2, max_samples_);
  int hint = 0;
  for (int i = 0; i < n; ++i) {
    const Pose2 q = path->Evaluate(length * i / (n - 1), &hint).pose;
    samples_[static_cast<std::size_t>(i)] = {q.x, q.y, 0.0, false, 0.0};
  }
  on_polyline_ = polyline_.Set({samples_.data(), static_cast<std::size_t>(n)});
}

void RunMetrics::OnDrive(const WheelPair<double>& duty_pct, const DynamicPlant* dynamic) {
  if (dynamic != nullptr) {
    if (dynamic->current_limited()) ++summary_.current_limited_cycles;
    summary_.max_current_A = std::max({summary_.max_current_A, std::abs(dynamic->currents_A().left),
                                       std::abs(dynamic->currents_A().right)});
  }
  summary_.max_abs_duty_pct =
      std::max({summary_.max_abs_duty_pct, std::abs(duty_pct.left), std::abs(duty_pct.right)});
}

// The true pose's offset from the reference: from its line for a line, points
// or hold, from the fitted path on a follow_path; NaN otherwise.
double RunMetrics::CrossTrack(const Reference& reference, const Pose2& truth) {
  switch (reference.kind) {
    case ReferenceKind::kLine:
    case ReferenceKind::kPoints:
    case ReferenceKind::kHold: {
      const double psi = reference.pose.h;
      return -std::sin(psi) * (truth.x - reference.pose.x) +
             std::cos(psi) * (truth.y - reference.pose.y);
    }
    case ReferenceKind::kPath:
      return on_polyline_ ? polyline_.Update(truth.x, truth.y) : NAN;
    default:
      return NAN;
  }
}

double RunMetrics::OnCycle(double t_s, const CycleRecord& r, const Ekf& ekf, const Pose2& truth) {
  summary_.vision_accepted += r.fixes_fused;
  summary_.vision_rejected += r.fixes_rejected;
  const double xt = CrossTrack(r.reference, truth);
  if (std::isfinite(xt)) {
    cross_track_.Add(xt);
    summary_.max_cross_track_m = std::max(summary_.max_cross_track_m, std::abs(xt));
  }
  if (r.reference.track) {
    err_x_.Add(r.error.x);
    err_y_.Add(r.error.y);
    err_h_.Add(r.error.h);
  }
  const Pose2 filtered = ekf.pose();
  const double e_xy = std::hypot(filtered.x - truth.x, filtered.y - truth.y);
  est_xy_.Add(e_xy);
  est_h_.Add(WrapAngle(truth.h - filtered.h));
  summary_.ekf_max_error_xy_m = std::max(summary_.ekf_max_error_xy_m, e_xy);
  for (const auto& [t0, t1] : blackouts_) {
    if (t_s >= t0 && t_s < t1) {
      summary_.ekf_max_error_blackout_m = std::max(summary_.ekf_max_error_blackout_m, e_xy);
    }
  }
  const double nees = ekf.Nees(truth);
  if (std::isfinite(nees)) {
    nees_sum_ += nees;
    ++nees_n_;
  }
  return xt;
}

RunSummary RunMetrics::Summarize(const ControlCycle& cycle, const Supervisor& supervisor,
                                 const CameraCounters& camera, const Pose2& truth, double wall_s,
                                 double sim_s) {
  RunSummary summary = std::move(summary_);
  summary.gain_design = DescribeDesign(cycle.gain_design());
  summary.wall_s = wall_s;
  summary.sim_s = sim_s;
  summary.realtime_factor = wall_s > 0.0 ? sim_s / wall_s : 0.0;
  summary.rms_cross_track_m = cross_track_.value();
  summary.cross_track_samples = cross_track_.n;
  summary.rms_error_x_m = err_x_.value();
  summary.rms_error_y_m = err_y_.value();
  summary.rms_error_h_rad = err_h_.value();
  summary.ekf_rmse_xy_m = est_xy_.value();
  summary.ekf_rmse_h_rad = est_h_.value();
  if (nees_n_ > 0) summary.ekf_nees_mean = nees_sum_ / static_cast<double>(nees_n_);

  const Ekf& ekf = cycle.ekf();
  summary.final_bias = ekf.bias();
  const Eigen::Matrix3d p_end = ekf.pose_covariance();
  summary.final_position_sigma_m = std::sqrt(p_end(0, 0) + p_end(1, 1));
  for (int i = 0; i < 3; ++i)
    summary.final_bias_sigma[i] = std::sqrt(ekf.covariance()(3 + i, 3 + i));
  summary.vision_reinitialized = ekf.counters().reinitialized;
  summary.camera_captured = camera.captured;
  summary.camera_dropped = camera.dropped;
  summary.camera_delivered = camera.delivered;

  summary.final_pose = truth;
  summary.final_theta = cycle.record().theta;
  const TargetStatus& target = cycle.planner().target();
  if (target.active) {
    summary.final_position_error_m =
        std::hypot(target.target.x_m - truth.x, target.target.y_m - truth.y);
    const double h_goal = target.target.has_heading ? target.target.h_rad : target.direction_rad;
    summary.final_heading_error_rad = std::abs(WrapAngle(h_goal - truth.h));
  } else {
    const Pose2& ref = cycle.record().reference.pose;
    summary.final_position_error_m = std::hypot(ref.x - truth.x, ref.y - truth.y);
    summary.final_heading_error_rad = std::abs(WrapAngle(ref.h - truth.h));
  }
  const CycleCounters& c = cycle.counters();
  summary.cycles = c.cycles;
  summary.commands_accepted = c.commands_accepted;
  summary.commands_rejected = c.commands_rejected;
  summary.nonfinite_warnings = c.nonfinite_warnings;
  summary.saturated_cycles = c.saturated_cycles;
  summary.duty_saturated_cycles = c.duty_saturated_cycles;
  summary.adapted_cycles = c.adapted_cycles;
  summary.points_achieved = cycle.planner().counters().achieved;
  summary.points_missed = cycle.planner().counters().missed;
  const SupervisorCounters& s = supervisor.counters();
  summary.arrivals = s.arrivals;
  summary.pass_bys = s.pass_bys;
  summary.aborts = s.aborts;
  summary.retries = s.retries;
  summary.unconfirmed_targets = s.unconfirmed;
  summary.final_mode = MotionModeName(cycle.planner().mode());
  return summary;
}

}  // namespace diffctl
