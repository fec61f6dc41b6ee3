// The simulated overhead camera (docs/config.md, `vision`): noisy absolute
// poses captured on a fixed time grid, possibly dropped, blacked out or
// corrupted by an injected outlier, delivered after a latency, oldest first.
//
// Randomness: two std::mt19937_64 streams from the one seed (sim/noise.h),
// one for the pose noise (DeriveSeed(seed, 2)) and one for the drops
// (DeriveSeed(seed, 3)). Every grid point draws its three noise values and
// its one drop uniform whether the frame is then kept, dropped or blacked
// out, and whatever drop_probability is. So the frame at grid time t_k
// carries the same noise (and the same drop uniform) for a given seed however
// drop_probability or the blackouts are set: changing them removes frames,
// it does not change the ones kept.
//
// Step and Pop never allocate: the delivery ring is allocated once in the
// constructor.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "core/types.h"
#include "sim/noise.h"
#include "sim/scenario_spec.h"

namespace diffctl {

/// One camera pose and the time it was captured (the image's exposure).
struct CameraSample {
  double t_capture_s = 0.0;  // [s] grid time k / rate_hz
  Pose2 pose;                // world frame, heading wrapped
};

/// What happened to the camera's frames since construction.
/// captured = dropped + delivered + overflowed + pending().
struct CameraCounters {
  std::int64_t captured = 0;     // grid points outside a blackout (frames taken)
  std::int64_t dropped = 0;      // captured frames lost with drop_probability
  std::int64_t blacked_out = 0;  // grid points inside a blackout (never captured)
  std::int64_t outliers = 0;     // frames that carried an injected offset
  std::int64_t delivered = 0;    // frames returned by Pop
  std::int64_t overflowed = 0;   // frames lost because the ring was full (oldest first)
};

class Camera {
 public:
  /// Blackout intervals kept at once; see Blackout.
  static constexpr int kMaxBlackouts = 16;
  /// Ring slots beyond ceil(rate·latency) + 1: frames that may wait for a
  /// consumer that polls this many frame periods late (e.g. a 52 ms control
  /// period against a 30 Hz camera needs 2).
  static constexpr int kRingMargin = 16;

  /// Throws std::invalid_argument when enabled and rate_hz is not finite and
  /// > 0, a sigma or latency_s is negative or not finite, drop_probability
  /// is outside [0, 1], or the ring would exceed 2²⁰ frames. A disabled camera is not checked and
  /// never produces.
  Camera(const VisionSpec& spec, std::uint64_t seed);

  /// One physics step: `truth` is the true pose at time `t_s`. When t_s
  /// reaches the next grid point t_k = k / rate_hz (within 1 ns), a frame is
  /// captured from `truth`, stamped t_k: pose + (N(0, σ_xy), N(0, σ_xy),
  /// N(0, σ_h)), heading wrapped; plus a pending outlier offset; then kept
  /// with probability 1 − drop_probability and queued for delivery at
  /// t_k + latency_s. At most one frame per call: if several grid points were
  /// passed (a camera faster than the physics), the frame takes the latest.
  /// The pose is the truth at the grid time t_k, interpolated linearly
  /// between the previous call's pose and this one (exact for straight
  /// motion; a kidnap between the two calls gives one frame in between).
  void Step(double t_s, const Pose2& truth);

  /// The oldest queued frame whose delivery time t_capture + latency is
  /// ≤ t_now_s (within 1 ns): copies it to `out`, removes it and returns
  /// true; false (out untouched) when none is due. Frames come in capture
  /// order.
  bool Pop(double t_now_s, CameraSample* out);

  /// No frame is captured at grid times in [t0_s, t1_s) (e.g. an occluded
  /// camera). Intervals may overlap and may be given at any time; at most
  /// kMaxBlackouts are kept: when full, the one that ends first is replaced.
  void Blackout(double t0_s, double t1_s);

  /// The next frame produced (captured, not dropped, not blacked out) gets
  /// `offset` = (dx [m], dy [m], dh [rad]) added, heading wrapped. Offsets
  /// injected before that frame add up.
  void InjectOutlier(const std::array<double, 3>& offset);

  CameraCounters counters() const { return counters_; }
  /// Frames queued, delivered or not yet.
  std::size_t pending() const { return size_; }
  /// Ring capacity: ceil(rate·latency) + 1 + kRingMargin (0 when disabled).
  std::size_t capacity() const { return ring_.size(); }
  /// Grid time of the next capture [s].
  double next_capture_s() const;
  const VisionSpec& spec() const { return spec_; }

 private:
  bool has_previous_ = false;  // the pose of the previous Step, to interpolate at the grid
  double previous_t_s_ = 0.0;
  Pose2 previous_pose_;
  struct Frame {
    CameraSample sample;
    double t_deliver_s = 0.0;
  };
  struct Interval {
    double t0_s = 0.0;
    double t1_s = 0.0;
  };

  bool InBlackout(double t_s) const;

  VisionSpec spec_;
  double period_s_ = 0.0;
  std::int64_t next_k_ = 0;  // next grid index
  std::mt19937_64 noise_rng_;
  std::mt19937_64 drop_rng_;
  StandardNormal normal_;
  std::array<Interval, kMaxBlackouts> blackouts_{};
  int num_blackouts_ = 0;
  std::array<double, 3> outlier_{};
  bool outlier_pending_ = false;
  std::vector<Frame> ring_;  // fixed size, allocated in the constructor
  std::size_t head_ = 0;     // oldest frame
  std::size_t size_ = 0;
  CameraCounters counters_;
};

}  // namespace diffctl
