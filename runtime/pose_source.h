// Where absolute poses come from: the simulated camera, SSL-Vision, a plain
// UDP stream (io/net_pose_source.h) or none. Samples carry their capture time
// in our clock; the EKF fuses them at that time (docs/math.md §9).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "core/ekf.h"

namespace diffctl {

class Camera;

/// What a network pose source has received and done, as the control task
/// passes it on to `status`, the page and the summary (docs/pose-sources.md).
/// The counts are since the start; rejections by reason.
struct PoseSourceHealth {
  std::array<char, 12> type{};    // "ssl_vision", "udp"
  std::array<char, 48> listen{};  // address:port
  bool offset_valid = false;
  double clock_offset_s = NAN;    // our clock − the sender's
  double latency_p50_ms = NAN;    // capture to arrival in our clock, over the last fixes
  double latency_p99_ms = NAN;
  double fixes_per_s = 0.0;       // passed to the filter, over the last second
  double last_fix_age_s = NAN;    // since the newest fix arrived
  std::int64_t datagrams = 0;     // received
  std::int64_t fixes = 0;         // passed to the filter
  std::int64_t geometry = 0;      // SSL-Vision geometry packets (ignored)
  // Dropped by the receiver:
  std::int64_t malformed = 0, oversized = 0, no_detection = 0, camera = 0, wrong_robot = 0,
               low_confidence = 0, non_finite = 0, no_orientation = 0, out_of_field = 0,
               flood = 0, queue_full = 0;
  // Dropped by the filter (the control task fills these in):
  std::int64_t gated = 0, too_old = 0, from_future = 0;
  // Held for a later cycle, captured after the encoders' time (not a rejection).
  std::int64_t held = 0;
};

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  /// The next pose delivered by `now_s`, oldest first; false when there is
  /// none. Never blocks, never allocates (it is polled from the control side).
  virtual bool Poll(double now_s, PoseFix* out) = 0;
  /// Before the control task's first Poll, off it (may block, allocate or
  /// throw): open the socket, start the receiver. `t0_ns` (CLOCK_MONOTONIC) is
  /// the control task's start, the zero of PoseFix::t_s.
  virtual void Activate(std::int64_t /*t0_ns*/) {}
  /// After the control task's last Poll: stop the receiver, close.
  virtual void Deactivate() {}
  /// The source's health (control task: lock- and allocation-free); false
  /// for a source without one (the simulated camera, none).
  virtual bool ReadHealth(PoseSourceHealth* /*out*/) { return false; }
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
