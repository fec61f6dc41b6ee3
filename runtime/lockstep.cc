#include "runtime/lockstep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "core/path_plan.h"
#include "core/polyline.h"
#include "core/pose_error.h"
#include "runtime/pose_source.h"
#include "sim/camera.h"
#include "sim/disturbances.h"
#include "sim/dynamic_plant.h"
#include "sim/encoders.h"
#include "sim/kinematic_plant.h"

namespace diffctl {
namespace {

// Steps of the physics grid in one period; the config loader checks that it
// is an integer.
std::int64_t StepsPer(double period_s, double rate_hz, const char* key) {
  const double steps = period_s * rate_hz;
  const auto n = static_cast<std::int64_t>(std::llround(steps));
  if (n < 1 || std::abs(steps - static_cast<double>(n)) > 1e-6) {
    throw ConfigError(std::string(key) +
                      " × runtime.physics_rate must be a whole number of physics steps");
  }
  return n;
}

// Root-mean-square accumulator.
struct Rms {
  double sum2 = 0.0;
  std::int64_t n = 0;
  void Add(double x) {
    sum2 += x * x;
    ++n;
  }
  double value() const { return n > 0 ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0; }
};

}  // namespace

GainContext GainContextOf(const Scenario& scenario) {
  return {.ideal_actuation = scenario.plant.model == PlantModel::kKinematic,
          .noisy_pose = !scenario.plant.perfect_state && scenario.vision.enabled};
}

RunSummary RunLockstep(const Scenario& scenario, CycleSink* sink) {
  return RunLockstep(scenario, sink, LockstepOptions{});
}

RunSummary RunLockstep(const Scenario& scenario, CycleSink* sink, const LockstepOptions& options) {
  const Params& params = scenario.params;
  const double rate = params.runtime.physics_rate_hz;
  const double dt = 1.0 / rate;
  const std::int64_t control_every =
      StepsPer(params.controller.period_s, rate, "controller.period");
  const std::int64_t supervisor_every =
      StepsPer(params.supervisor.period_s, rate, "supervisor.period");
  const auto total_steps = static_cast<std::int64_t>(std::llround(scenario.duration_s * rate));
  // The progress hook only reads the time (the same expression as the loop's t).
  const bool report_progress = static_cast<bool>(options.progress);
  const std::int64_t progress_every = std::max<std::int64_t>(1, options.progress_every_cycles);
  const double total_s = static_cast<double>(total_steps) / rate;
  std::int64_t to_progress = progress_every;

  ControlCycle cycle(params, GainContextOf(scenario));
  Supervisor supervisor(params.supervisor);
  // The true robot: the ideal unicycle (commanded twist applied exactly), or
  // the rigid body with DC motors driven by the cycle's duties.
  const bool dynamic = scenario.plant.model == PlantModel::kDynamic;
  KinematicPlant kinematic(scenario.plant.initial_pose, dt, params.robot.geometry(), scenario.plant,
                           scenario.seed);
  std::optional<DynamicPlant> dynamic_plant;
  if (dynamic) {
    dynamic_plant.emplace(scenario.plant.initial_pose, dt, params.robot, params.motor,
                          scenario.plant, scenario.seed);
  }
  auto true_pose = [&]() -> const Pose2& {
    return dynamic ? dynamic_plant->pose() : kinematic.pose();
  };
  auto wheel_angles = [&] {
    return dynamic ? dynamic_plant->wheel_angle_rad() : kinematic.wheel_angle_rad();
  };
  const Encoders encoders(params.encoder, params.motor.gear_ratio);
  Camera camera(scenario.vision, scenario.seed);
  SimCameraSource camera_source(&camera);
  // follow_path plans are prepared here, before the cycle that takes them, as
  // the real-time node's producers do; the cross-track metric is measured
  // against the fitted path, sampled every kMetricSpacing_m.
  constexpr double kMetricSpacing_m = 0.002;
  int max_samples = 2;
  bool has_paths = false;
  for (const TimedCommand& c : scenario.commands) {
    if (c.command.type != CommandType::kFollowPath) continue;
    has_paths = true;
    double chord_m = 0.0;
    for (std::size_t i = 1; i < c.command.points.size(); ++i) {
      chord_m += std::hypot(c.command.points[i].x_m - c.command.points[i - 1].x_m,
                            c.command.points[i].y_m - c.command.points[i - 1].y_m);
    }
    // The fitted path is at most a little longer than its chords.
    max_samples = std::max(max_samples, static_cast<int>(std::ceil(1.5 * chord_m / kMetricSpacing_m)) + 2);
  }
  PathPlanPool plans(params, has_paths ? params.planner.path_slots : 1);
  PolylineTracker polyline(max_samples);
  std::vector<Waypoint> samples(static_cast<std::size_t>(max_samples));
  bool on_polyline = false;
  auto set_polyline = [&](const PathSpline& path) {
    const double length = path.length_m();
    const int n = std::clamp(static_cast<int>(std::ceil(length / kMetricSpacing_m)) + 1, 2, max_samples);
    int hint = 0;
    for (int i = 0; i < n; ++i) {
      const Pose2 q = path.Evaluate(length * i / (n - 1), &hint).pose;
      samples[static_cast<std::size_t>(i)] = {q.x, q.y, 0.0, false, 0.0};
    }
    return polyline.Set({samples.data(), static_cast<std::size_t>(n)});
  };

  DisturbancePlayer disturbances(scenario.events, &camera, dynamic ? &*dynamic_plant : nullptr,
                                 dynamic ? nullptr : &kinematic);
  // The blackouts (and 0.1 s after each) are left out of the estimate's metrics.
  std::vector<std::pair<double, double>> blackouts;
  for (const EventSpec& e : scenario.events) {
    if (e.type == EventType::kVisionBlackout) blackouts.emplace_back(e.t_s, e.t_s + e.duration_s + 0.1);
  }

  RunSummary summary;
  summary.gain_design = DescribeDesign(cycle.gain_design());
  Rms cross_track, err_x, err_y, err_h, est_xy, est_h;
  double nees_sum = 0.0;
  std::int64_t nees_n = 0;
  SupervisorDecision decision;
  bool have_decision = false;
  std::size_t next_command = 0;
  std::vector<Command> all_commands;  // contiguous, so each cycle gets a view
  all_commands.reserve(scenario.commands.size());
  for (const TimedCommand& c : scenario.commands) all_commands.push_back(c.command);
  std::vector<PoseFix> fixes;
  fixes.reserve(1024);

  // The robot is put down at its initial pose, which the controller is told.
  cycle.Start(scenario.plant.initial_pose, {encoders.Count(wheel_angles()), 0.0});

  const auto wall_start = std::chrono::steady_clock::now();
  // Countdowns instead of n % period: the loop runs at the physics rate.
  std::int64_t to_control = 0, to_supervisor = 0;
  for (std::int64_t n = 0;; ++n) {
    const double t = static_cast<double>(n) / rate;
    disturbances.Advance(t);
    camera.Step(t, true_pose());
    if (to_control-- == 0) {
      to_control = control_every - 1;
      // Commands due by now, in file order.
      const std::size_t first = next_command;
      while (next_command < scenario.commands.size() &&
             scenario.commands[next_command].t_s <= t + 1e-12) {
        ++next_command;
      }
      for (std::size_t k = first; k < next_command; ++k) {
        Command& c = all_commands[k];
        if (c.type != CommandType::kFollowPath) continue;
        on_polyline = false;
        PathPlan* plan = plans.Acquire();
        if (plan == nullptr) continue;  // every slot driven: the planner prepares it
        Message why;
        if (plan->Prepare(scenario.commands[k].command, &why)) {
          c = plan->command();
          on_polyline = set_polyline(plan->spline());
        }
        c.plan = plan;  // a refused plan carries the reason, which the cycle reports
      }
      const std::span<const Command> due(all_commands.data() + first, next_command - first);
      fixes.clear();
      PoseFix fix;
      while (fixes.size() < fixes.capacity() && camera_source.Poll(t, &fix)) fixes.push_back(fix);
      const std::int64_t rejected_before = cycle.counters().commands_rejected;
      CycleInput in;
      in.t_s = t;
      in.encoders = {encoders.Count(wheel_angles()), t};
      in.fixes = fixes;
      in.commands = due;
      in.supervisor = have_decision ? &decision : nullptr;
      const Pose2 truth_now = true_pose();
      if (scenario.plant.perfect_state) in.pose_override = &truth_now;
      const CycleRecord& r = cycle.Step(in);
      have_decision = false;
      if (cycle.counters().commands_rejected != rejected_before) {
        summary.rejections.push_back(cycle.last_rejection().str());
      }
      if (dynamic) {
        dynamic_plant->SetDuty(r.duty_pct);
        if (dynamic_plant->current_limited()) ++summary.current_limited_cycles;
        for (int j = 0; j < 2; ++j) {
          const double i_a = std::abs(j == 0 ? dynamic_plant->currents_A().left
                                             : dynamic_plant->currents_A().right);
          summary.max_current_A = std::max(summary.max_current_A, i_a);
        }
      } else {
        kinematic.SetCommand(r.desired);
      }
      for (int j = 0; j < 2; ++j) {
        summary.max_abs_duty_pct = std::max(summary.max_abs_duty_pct,
                                            std::abs(j == 0 ? r.duty_pct.left : r.duty_pct.right));
      }
      summary.vision_accepted += r.fixes_fused;
      summary.vision_rejected += r.fixes_rejected;

      // Metrics against the truth.
      const Pose2& truth = true_pose();
      double xt = NAN;
      switch (r.reference.kind) {
        case ReferenceKind::kLine:
        case ReferenceKind::kPoints:
        case ReferenceKind::kHold: {
          const double psi = r.reference.pose.h;
          xt = -std::sin(psi) * (truth.x - r.reference.pose.x) +
               std::cos(psi) * (truth.y - r.reference.pose.y);
          break;
        }
        case ReferenceKind::kPath:
          if (on_polyline) xt = polyline.Update(truth.x, truth.y);
          break;
        default:
          break;
      }
      if (std::isfinite(xt)) {
        cross_track.Add(xt);
        summary.max_cross_track_m = std::max(summary.max_cross_track_m, std::abs(xt));
      }
      if (r.reference.track) {
        err_x.Add(r.error.x);
        err_y.Add(r.error.y);
        err_h.Add(r.error.h);
      }
      const Pose2 filtered = cycle.ekf().pose();  // r.estimate is the truth with perfect_state
      const double e_xy = std::hypot(filtered.x - truth.x, filtered.y - truth.y);
      est_xy.Add(e_xy);
      est_h.Add(WrapAngle(truth.h - filtered.h));
      summary.ekf_max_error_xy_m = std::max(summary.ekf_max_error_xy_m, e_xy);
      for (const auto& [t0, t1] : blackouts) {
        if (t >= t0 && t < t1) {
          summary.ekf_max_error_blackout_m = std::max(summary.ekf_max_error_blackout_m, e_xy);
        }
      }
      const double nees = cycle.ekf().Nees(truth);
      if (std::isfinite(nees)) {
        nees_sum += nees;
        ++nees_n;
      }
      if (sink != nullptr) sink->OnCycle(r, truth, xt);
      if (report_progress && --to_progress == 0) {
        to_progress = progress_every;
        if (n < total_steps) options.progress(t, total_s);  // the last one comes after the loop
      }
    }
    if (to_supervisor-- == 0) {
      to_supervisor = supervisor_every - 1;
      decision = supervisor.Step(cycle.supervisor_input());
      have_decision = decision.arrived || decision.abort || decision.retry;
      if (decision.arrived) {
        const Waypoint& goal = cycle.planner().target().target;
        summary.arrival_events.push_back(
            {t, decision.index, decision.distance_m,
             std::hypot(goal.x_m - true_pose().x, goal.y_m - true_pose().y), decision.passed});
      }
      ++summary.supervisor_steps;
    }
    if (n == total_steps) break;
    if (dynamic) {
      dynamic_plant->Step();
    } else {
      kinematic.Step();
    }
    ++summary.physics_steps;
  }
  if (sink != nullptr) sink->Finish();
  const auto wall_end = std::chrono::steady_clock::now();
  if (report_progress) options.progress(total_s, total_s);

  summary.wall_s = std::chrono::duration<double>(wall_end - wall_start).count();
  summary.sim_s = static_cast<double>(total_steps) * dt;
  summary.realtime_factor = summary.wall_s > 0.0 ? summary.sim_s / summary.wall_s : 0.0;
  summary.rms_cross_track_m = cross_track.value();
  summary.cross_track_samples = cross_track.n;
  summary.rms_error_x_m = err_x.value();
  summary.rms_error_y_m = err_y.value();
  summary.rms_error_h_rad = err_h.value();
  summary.ekf_rmse_xy_m = est_xy.value();
  summary.ekf_rmse_h_rad = est_h.value();
  if (nees_n > 0) summary.ekf_nees_mean = nees_sum / static_cast<double>(nees_n);
  summary.final_bias = cycle.ekf().bias();
  const Eigen::Matrix3d p_end = cycle.ekf().pose_covariance();
  summary.final_position_sigma_m = std::sqrt(p_end(0, 0) + p_end(1, 1));
  for (int i = 0; i < 3; ++i) {
    summary.final_bias_sigma[i] = std::sqrt(cycle.ekf().covariance()(3 + i, 3 + i));
  }
  summary.vision_reinitialized = cycle.ekf().counters().reinitialized;
  const CameraCounters cam = camera.counters();
  summary.camera_captured = cam.captured;
  summary.camera_dropped = cam.dropped;
  summary.camera_delivered = cam.delivered;

  const Pose2& truth = true_pose();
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
  summary.arrivals = supervisor.counters().arrivals;
  summary.pass_bys = supervisor.counters().pass_bys;
  summary.aborts = supervisor.counters().aborts;
  summary.retries = supervisor.counters().retries;
  summary.unconfirmed_targets = supervisor.counters().unconfirmed;
  summary.final_mode = MotionModeName(cycle.planner().mode());
  return summary;
}

}  // namespace diffctl
