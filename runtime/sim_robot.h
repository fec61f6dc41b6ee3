// The simulated robot in real time: the dynamic plant (sim/dynamic_plant.h)
// stepped at the physics rate on its own periodic task against the wall
// clock, its quantised encoders behind the Drive interface, and the
// simulated camera behind a PoseSource whose frames are received on a vision
// task of their own (docs/architecture.md §3). Between the threads only lock-free
// mailboxes: the duties and the encoder snapshot in triple buffers, the
// captured frames and the delivered fixes in SPSC rings.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "config/scenario.h"
#include "core/ekf.h"
#include "runtime/drive.h"
#include "runtime/periodic_task.h"
#include "runtime/pose_source.h"
#include "runtime/spsc_ring.h"
#include "runtime/triple_buffer.h"
#include "sim/camera.h"
#include "sim/disturbances.h"
#include "sim/dynamic_plant.h"
#include "sim/encoders.h"

namespace diffctl {

/// What the physics task publishes every step.
struct PlantSnapshot {
  double t_s = 0.0;  // since the robot started
  EncoderReading encoders;
  Pose2 pose;                   // the truth (for the log and the camera)
  WheelPair<double> current_A;  // armature currents
  bool current_limited = false;
};

class SimRobot : public Drive, public PoseSource {
 public:
  /// The robot of `scenario`: its params, plant and vision, and its events
  /// (docs/config.md, events) played by the physics task at their times since Start
  /// (the commands are not used here). `clock` must outlive the robot.
  SimRobot(const Scenario& scenario, Clock* clock);
  ~SimRobot() override;

  /// Starts the physics task (request `physics`) and the vision task (`vision`).
  void Start(const TaskRequest& physics, const TaskPlan& physics_plan, const TaskRequest& vision,
             const TaskPlan& vision_plan, std::int64_t t0_ns);
  void Stop();

  // Drive (control task).
  EncoderReading Read() override;
  void Write(const WheelPair<double>& duty_pct) override;
  // PoseSource (control task): fixes received by the vision task.
  bool Poll(double now_s, PoseFix* out) override;

  /// The latest physics snapshot (control task, for the log's truth).
  const PlantSnapshot& Latest();
  const TaskStats& physics_stats() const;
  const TaskStats& vision_stats() const;
  std::int64_t frames_lost() const { return frames_lost_.load(); }  // a ring was full
  /// Events applied so far; read after Stop().
  std::size_t events_applied() const { return disturbances_.applied(); }

 private:
  void PhysicsStep();
  void VisionStep();

  Clock* clock_;
  std::int64_t t0_ns_ = 0;
  double dt_s_;
  DynamicPlant plant_;
  Encoders encoders_;
  Camera camera_;
  DisturbancePlayer disturbances_;  // physics task
  std::int64_t steps_ = 0;
  TripleBuffer<WheelPair<double>> duty_;   // control → physics
  TripleBuffer<PlantSnapshot> snapshot_;   // physics → control
  SpscRing<CameraSample, 256> captured_;   // physics → vision
  SpscRing<PoseFix, 256> fixes_;           // vision → control
  std::atomic<std::int64_t> frames_lost_{0};
  std::unique_ptr<PeriodicTask> physics_task_, vision_task_;
};

}  // namespace diffctl
