// Where absolute poses come from: the simulated camera now, SSL-Vision, a
// motion-capture system or any pose source later. Samples carry their
// capture time; the EKF fuses them at that time (docs/math.md §9).
#pragma once

#include "core/ekf.h"

namespace diffctl {

class Camera;

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  /// The next pose delivered by `now_s`, oldest first; false when there is
  /// none. Never blocks, never allocates (it is polled from the control side).
  virtual bool Poll(double now_s, PoseFix* out) = 0;
};

/// No absolute pose: the estimate runs on odometry alone.
class NoPoseSource : public PoseSource {
 public:
  bool Poll(double /*now_s*/, PoseFix* /*out*/) override { return false; }
};

/// The simulated camera (sim/camera.h) as a PoseSource.
class SimCameraSource : public PoseSource {
 public:
  explicit SimCameraSource(Camera* camera) : camera_(camera) {}
  bool Poll(double now_s, PoseFix* out) override;

 private:
  Camera* camera_;
};

}  // namespace diffctl
