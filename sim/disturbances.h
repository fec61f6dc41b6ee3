// A scenario's events (docs/config.md) played on the true robot and the camera
// at their times. The lockstep host (runtime/lockstep.h) and the simulated
// robot of the real-time host (runtime/sim_robot.h) use this one player, so a
// scenario disturbs the robot the same way in both.
//
// - vision_blackout: given to the camera in advance (it knows its intervals);
// - kidnap: the body is moved (the encoders do not see it);
// - vision_outlier: the next frame is offset;
// - block_wheel, push: for `duration` (dynamic plant only: the ideal unicycle
//   applies its commanded twist whatever holds it).
#pragma once

#include <cstddef>
#include <vector>

#include "sim/camera.h"
#include "sim/dynamic_plant.h"
#include "sim/kinematic_plant.h"
#include "sim/scenario_spec.h"

namespace diffctl {

class DisturbancePlayer {
 public:
  /// `events` sorted by time (the loader sorts them). Exactly one of
  /// `dynamic` and `kinematic` is the true plant; the other is null. The
  /// objects must outlive the player. Blackouts are handed to the camera here.
  DisturbancePlayer(const std::vector<EventSpec>& events, Camera* camera, DynamicPlant* dynamic,
                    KinematicPlant* kinematic);

  /// Applies the events due by `t_s` and ends those whose duration is over.
  /// Call before stepping the plant at t_s; times never go back. No allocation.
  void Advance(double t_s);

  /// Events applied so far (blackouts count when handed to the camera).
  std::size_t applied() const { return applied_; }

 private:
  struct Ongoing {
    double t_end;
    EventType type;
    int wheel;
  };
  std::vector<EventSpec> events_;
  std::vector<Ongoing> ongoing_;  // capacity events_.size(), reserved at construction
  Camera* camera_;
  DynamicPlant* dynamic_;
  KinematicPlant* kinematic_;
  std::size_t next_ = 0, applied_ = 0;
};

}  // namespace diffctl
