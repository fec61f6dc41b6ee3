#include "runtime/lockstep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>

#include "core/path_plan.h"
#include "runtime/pose_source.h"
#include "runtime/run_metrics.h"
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

// The simulated world on the physics grid: the true robot (the ideal unicycle,
// whose commanded twist is applied exactly, or the rigid body with DC motors
// driven by the cycle's duties), its encoders, the camera and the scripted
// disturbances.
class SimWorld {
 public:
  SimWorld(const Scenario& scenario, double dt_s)
      : dynamic_(scenario.plant.model == PlantModel::kDynamic),
        kinematic_(scenario.plant.initial_pose, dt_s, scenario.params.robot.geometry(),
                   scenario.plant, scenario.seed),
        encoders_(scenario.params.encoder, scenario.params.motor.gear_ratio),
        camera_(scenario.vision, scenario.seed),
        camera_source_(&camera_),
        disturbances_(scenario.events, &camera_, MakeDynamic(scenario, dt_s),
                      dynamic_ ? nullptr : &kinematic_) {}
  SimWorld(const SimWorld&) = delete;  // the disturbances point into it
  SimWorld& operator=(const SimWorld&) = delete;

  const Pose2& true_pose() const { return dynamic_ ? dynamic_plant_->pose() : kinematic_.pose(); }
  /// The encoders' reading of the true wheels, stamped `t_s`.
  EncoderReading ReadEncoders(double t_s) const {
    return {encoders_.Count(dynamic_ ? dynamic_plant_->wheel_angle_rad()
                                     : kinematic_.wheel_angle_rad()),
            t_s};
  }
  /// The dynamic plant, null when the plant is kinematic.
  const DynamicPlant* dynamic_plant() const { return dynamic_ ? &*dynamic_plant_ : nullptr; }
  CameraCounters camera_counters() const { return camera_.counters(); }

  /// At physics step time `t_s`, before the cycle: the events due, then the camera's capture.
  void Advance(double t_s) {
    disturbances_.Advance(t_s);
    camera_.Step(t_s, true_pose());
  }
  /// The camera fixes delivered by `t_s`, as many as `fixes` holds without allocating.
  void PollFixes(double t_s, std::vector<PoseFix>* fixes) {
    fixes->clear();
    PoseFix fix;
    while (fixes->size() < fixes->capacity() && camera_source_.Poll(t_s, &fix)) {
      fixes->push_back(fix);
    }
  }
  /// The cycle's output: the duties to the motors, or (v_d, ω_d) to the unicycle.
  void Drive(const CycleRecord& r) {
    if (dynamic_) {
      dynamic_plant_->SetDuty(r.duty_pct);
    } else {
      kinematic_.SetCommand(r.desired);
    }
  }
  /// One physics step.
  void Step() {
    if (dynamic_) {
      dynamic_plant_->Step();
    } else {
      kinematic_.Step();
    }
  }

 private:
  // Builds the dynamic plant when it is the true one (before the disturbances, which hold it).
  DynamicPlant* MakeDynamic(const Scenario& scenario, double dt_s) {
    if (!dynamic_) return nullptr;
    const Params& p = scenario.params;
    dynamic_plant_.emplace(scenario.plant.initial_pose, dt_s, p.robot, p.motor, scenario.plant,
                           scenario.seed);
    return &*dynamic_plant_;
  }

  const bool dynamic_;
  KinematicPlant kinematic_;
  std::optional<DynamicPlant> dynamic_plant_;
  const Encoders encoders_;
  Camera camera_;
  SimCameraSource camera_source_;
  DisturbancePlayer disturbances_;
};

// The scenario's commands, handed to the cycle when due, in file order. A
// follow_path or set_trajectory is prepared here, before the cycle that takes
// it, as the real-time node's producers do (core/prepared.h).
class CommandFeed {
 public:
  explicit CommandFeed(const Scenario& scenario)
      : scenario_(scenario),
        plans_(scenario.params, HasCommand(scenario, CommandType::kFollowPath)
                                    ? scenario.params.planner.path_slots
                                    : 1),
        trajectories_(scenario.params, HasCommand(scenario, CommandType::kSetTrajectory)
                                           ? scenario.params.planner.path_slots
                                           : 1) {
    commands_.reserve(scenario.commands.size());
    for (const TimedCommand& c : scenario.commands) commands_.push_back(c.command);
  }

  /// The commands due by `t_s` (a view into contiguous storage); the
  /// cross-track metric follows each follow_path prepared.
  std::span<const Command> Due(double t_s, RunMetrics* metrics) {
    const std::size_t first = next_;
    while (next_ < scenario_.commands.size() && scenario_.commands[next_].t_s <= t_s + 1e-12) {
      ++next_;
    }
    // Every slot driven: the cycle validates and the planner prepares it. A
    // refused command carries its slot, and the cycle reports the reason.
    for (std::size_t k = first; k < next_; ++k) {
      Command& c = commands_[k];
      if (c.type == CommandType::kSetTrajectory) {
        PrepareInSlot(&trajectories_, &c);
      } else if (c.type == CommandType::kFollowPath) {
        metrics->SetPath(nullptr);
        if (PrepareInSlot(&plans_, &c) && c.plan->valid()) metrics->SetPath(&c.plan->spline());
      }
    }
    return {commands_.data() + first, next_ - first};
  }

 private:
  const Scenario& scenario_;
  PathPlanPool plans_;
  TrajectoryPool trajectories_;
  std::vector<Command> commands_;
  std::size_t next_ = 0;  // the first command not yet due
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
  SimWorld world(scenario, dt);
  CommandFeed feed(scenario);
  RunMetrics metrics(scenario);
  SupervisorDecision decision;
  bool have_decision = false;
  std::vector<PoseFix> fixes;
  fixes.reserve(1024);

  // The robot is put down at its initial pose, which the controller is told.
  cycle.Start(scenario.plant.initial_pose, world.ReadEncoders(0.0));

  const auto wall_start = std::chrono::steady_clock::now();
  // Countdowns instead of n % period: the loop runs at the physics rate.
  std::int64_t to_control = 0, to_supervisor = 0;
  for (std::int64_t n = 0;; ++n) {
    const double t = static_cast<double>(n) / rate;
    world.Advance(t);
    if (to_control-- == 0) {
      to_control = control_every - 1;
      CycleInput in;
      in.t_s = t;
      in.commands = feed.Due(t, &metrics);
      world.PollFixes(t, &fixes);
      in.fixes = fixes;
      in.encoders = world.ReadEncoders(t);
      in.supervisor = have_decision ? &decision : nullptr;
      const Pose2 truth_now = world.true_pose();
      if (scenario.plant.perfect_state) in.pose_override = &truth_now;
      const std::int64_t rejected_before = cycle.counters().commands_rejected;
      const CycleRecord& r = cycle.Step(in);
      have_decision = false;
      if (cycle.counters().commands_rejected != rejected_before) {
        metrics.OnRejection(cycle.last_rejection().str());
      }
      world.Drive(r);
      metrics.OnDrive(r.duty_pct, world.dynamic_plant());
      const Pose2& truth = world.true_pose();
      const double xt = metrics.OnCycle(t, r, cycle.ekf(), truth);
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
        const Pose2& truth = world.true_pose();
        metrics.OnArrival({t, decision.index, decision.distance_m,
                           std::hypot(goal.x_m - truth.x, goal.y_m - truth.y), decision.passed});
      }
      metrics.CountSupervisorStep();
    }
    if (n == total_steps) break;
    world.Step();
    metrics.CountPhysicsStep();
  }
  if (sink != nullptr) sink->Finish();
  const auto wall_end = std::chrono::steady_clock::now();
  if (report_progress) options.progress(total_s, total_s);

  return metrics.Summarize(cycle, supervisor, world.camera_counters(), world.true_pose(),
                           std::chrono::duration<double>(wall_end - wall_start).count(),
                           static_cast<double>(total_steps) * dt);
}

}  // namespace diffctl
