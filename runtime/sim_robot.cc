#include "runtime/sim_robot.h"

namespace diffctl {

SimRobot::SimRobot(const Scenario& scenario, Clock* clock)
    : clock_(clock),
      dt_s_(1.0 / scenario.params.runtime.physics_rate_hz),
      plant_(scenario.plant.initial_pose, 1.0 / scenario.params.runtime.physics_rate_hz,
             scenario.params.robot, scenario.params.motor, scenario.plant, scenario.seed),
      encoders_(scenario.params.encoder, scenario.params.motor.gear_ratio),
      camera_(scenario.vision, scenario.seed),
      disturbances_(scenario.events, &camera_, &plant_, nullptr) {
  PlantSnapshot first;
  first.encoders = {encoders_.Count(plant_.wheel_angle_rad()), 0.0};
  first.pose = plant_.pose();
  snapshot_.Reset(first);
}

SimRobot::~SimRobot() { Stop(); }

void SimRobot::Start(const TaskRequest& physics, const TaskPlan& physics_plan,
                     const TaskRequest& vision, const TaskPlan& vision_plan, std::int64_t t0_ns) {
  t0_ns_ = t0_ns;
  physics_task_ =
      std::make_unique<PeriodicTask>(physics, physics_plan, clock_, [this] { PhysicsStep(); });
  vision_task_ = std::make_unique<PeriodicTask>(vision, vision_plan, clock_, [this] { VisionStep(); });
  physics_task_->Start(t0_ns);
  vision_task_->Start(t0_ns);
}

void SimRobot::Stop() {
  if (vision_task_) vision_task_->Stop();
  if (physics_task_) physics_task_->Stop();
}

// The world: the latest duty in, the plant stepped up to the wall clock (one
// step an activation normally, more to catch up after a stall, at most 50),
// the events due played, the camera exposed at every step, the encoder
// snapshot out. The plant's
// time is its step count × dt, an exact time base of its own.
void SimRobot::PhysicsStep() {
  if (duty_.Update()) plant_.SetDuty(duty_.front());
  const double wall_s = static_cast<double>(clock_->NowNs() - t0_ns_) * 1e-9;
  const auto due = static_cast<std::int64_t>(wall_s / dt_s_) + 1;
  for (int n = 0; n < 50 && (n == 0 || steps_ < due); ++n) {
    const double t = static_cast<double>(steps_) * dt_s_;
    disturbances_.Advance(t);
    camera_.Step(t, plant_.pose());
    CameraSample sample;
    while (camera_.Pop(t, &sample)) {
      if (!captured_.TryPush(sample)) frames_lost_.fetch_add(1, std::memory_order_relaxed);
    }
    plant_.Step();
    ++steps_;
  }
  PlantSnapshot& s = snapshot_.back();
  s.t_s = static_cast<double>(steps_) * dt_s_;
  s.encoders = {encoders_.Count(plant_.wheel_angle_rad()), s.t_s};
  s.pose = plant_.pose();
  s.current_A = plant_.currents_A();
  s.current_limited = plant_.current_limited();
  snapshot_.Publish();
}

// The vision receiver: frames as they arrive, stamped with their capture
// time, queued for the control task.
void SimRobot::VisionStep() {
  CameraSample sample;
  while (captured_.TryPop(&sample)) {
    if (!fixes_.TryPush({sample.t_capture_s, sample.pose})) {
      frames_lost_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

EncoderReading SimRobot::Read() { return snapshot_.Read().encoders; }

void SimRobot::Write(const WheelPair<double>& duty_pct) { duty_.Write(duty_pct); }

bool SimRobot::Poll(double /*now_s*/, PoseFix* out) { return fixes_.TryPop(out); }

const PlantSnapshot& SimRobot::Latest() { return snapshot_.Read(); }

const TaskStats& SimRobot::physics_stats() const { return physics_task_->stats(); }
const TaskStats& SimRobot::vision_stats() const { return vision_task_->stats(); }

}  // namespace diffctl
