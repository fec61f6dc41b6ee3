// Tests of sim/camera.h: capture grid, noise, drops, latency, blackouts,
// outliers, FIFO delivery, determinism and the allocation-free step.
#include "sim/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::AngleNear;
using test::Near;

constexpr double kRate = 1000.0;  // [Hz] physics rate of every run below

VisionSpec Spec(double rate_hz = 30.0, double sigma_xy = 0.003, double sigma_h = 0.01,
                double latency = 0.0, double drop = 0.0) {
  VisionSpec s;
  s.enabled = true;
  s.rate_hz = rate_hz;
  s.sigma_xy_m = sigma_xy;
  s.sigma_h_rad = sigma_h;
  s.latency_s = latency;
  s.drop_probability = drop;
  return s;
}

struct Delivery {
  CameraSample sample;
  double t_pop_s;
};

// Steps the camera at t = n/1000 (n = 0 .. steps−1, as the lockstep host
// does) with a fixed true pose, popping every `pop_every` steps.
std::vector<Delivery> RunCamera(Camera* camera, std::int64_t steps, const Pose2& truth = {},
                                int pop_every = 1) {
  std::vector<Delivery> out;
  for (std::int64_t n = 0; n < steps; ++n) {
    const double t = static_cast<double>(n) / kRate;
    camera->Step(t, truth);
    if (n % pop_every == 0) {
      CameraSample s;
      while (camera->Pop(t, &s)) out.push_back({s, t});
    }
  }
  return out;
}

TEST(Camera, CapturesOnTheRateGrid) {
  // 30 Hz for 10 s of physics (t = 0 .. 9.999): grid points k/30 ≤ 9.999,
  // k = 0 .. 299 → 300 frames, stamped exactly k/30, each delivered (no
  // latency) at the first physics step at or after its grid time.
  Camera camera(Spec(30.0), 1);
  const std::vector<Delivery> d = RunCamera(&camera, 10000);
  ASSERT_EQ(d.size(), 300u);
  for (std::size_t k = 0; k < d.size(); ++k) {
    EXPECT_EQ(d[k].sample.t_capture_s, static_cast<double>(k) / 30.0);  // the same division
    EXPECT_GE(d[k].t_pop_s, d[k].sample.t_capture_s - 1e-9);
    EXPECT_LT(d[k].t_pop_s, d[k].sample.t_capture_s + 1.0 / kRate);
  }
  const CameraCounters c = camera.counters();
  EXPECT_EQ(c.captured, 300);
  EXPECT_EQ(c.delivered, 300);
  EXPECT_EQ(c.dropped + c.blacked_out + c.outliers + c.overflowed, 0);
  // 25 Hz for 2 s: k/25 ≤ 1.999 → k = 0 .. 49, 50 frames.
  Camera slow(Spec(25.0), 1);
  EXPECT_EQ(RunCamera(&slow, 2000).size(), 50u);
  EXPECT_TRUE(Near(slow.next_capture_s(), 2.0, {.abs = 0.0}));
}

TEST(Camera, NoiseHasTheStatedStatistics) {
  // 100 Hz for 60 s → N = 6000 frames of a fixed pose next to the heading
  // wrap (h = π − 0.005, so noise crosses ±π). Errors (heading wrapped):
  // mean 0 within 4σ/√N (σ_xy: 1.55e-4 m; σ_h: 5.2e-4 rad); sample std
  // within 4/√(2N) = 3.7 % of σ, so 4 %.
  const Pose2 truth{1.0, 2.0, kPi - 0.005};
  Camera camera(Spec(100.0, 0.003, 0.01), 99);
  const std::vector<Delivery> d = RunCamera(&camera, 60000, truth);
  ASSERT_EQ(d.size(), 6000u);
  const double n = static_cast<double>(d.size());
  double sx = 0, sxx = 0, sy = 0, syy = 0, sh = 0, shh = 0, sxy = 0;
  int crossed = 0;
  for (const Delivery& f : d) {
    const double ex = f.sample.pose.x - truth.x, ey = f.sample.pose.y - truth.y;
    const double eh = WrapAngle(f.sample.pose.h - truth.h);
    ASSERT_GE(f.sample.pose.h, -kPi);  // wrapped to [−π, π)
    ASSERT_LT(f.sample.pose.h, kPi);
    if (f.sample.pose.h < 0.0) ++crossed;
    sx += ex, sxx += ex * ex, sy += ey, syy += ey * ey, sh += eh, shh += eh * eh, sxy += ex * ey;
  }
  const auto std_of = [n](double s, double ss) { return std::sqrt(ss / n - (s / n) * (s / n)); };
  EXPECT_TRUE(Near(sx / n, 0.0, {.abs = 4 * 0.003 / std::sqrt(n)}));
  EXPECT_TRUE(Near(sy / n, 0.0, {.abs = 4 * 0.003 / std::sqrt(n)}));
  EXPECT_TRUE(Near(sh / n, 0.0, {.abs = 4 * 0.01 / std::sqrt(n)}));
  EXPECT_TRUE(Near(std_of(sx, sxx), 0.003, {.rel = 0.04}));
  EXPECT_TRUE(Near(std_of(sy, syy), 0.003, {.rel = 0.04}));
  EXPECT_TRUE(Near(std_of(sh, shh), 0.01, {.rel = 0.04}));
  // x and y independent: correlation within 4/√N = 0.052.
  EXPECT_TRUE(Near((sxy / n) / (std_of(sx, sxx) * std_of(sy, syy)), 0.0, {.abs = 0.052}));
  // P(n_h > 0.5) = 0.3085 of the frames wrap to negative headings: 1851 expected,
  // binomial std 35.8; bound 4 std.
  EXPECT_NEAR(crossed, 0.3085 * n, 4 * 35.8);
}

TEST(Camera, DropsTheStatedFraction) {
  // p = 0.2, 100 Hz for 200 s → 20 000 frames captured; dropped is
  // binomial(20 000, 0.2): mean 4000, std √(20 000·0.2·0.8) = 56.6; bound 4 std.
  Camera camera(Spec(100.0, 0.003, 0.01, 0.0, 0.2), 5);
  const std::vector<Delivery> d = RunCamera(&camera, 200000);
  const CameraCounters c = camera.counters();
  EXPECT_EQ(c.captured, 20000);
  EXPECT_NEAR(static_cast<double>(c.dropped), 4000.0, 4 * 56.6);
  EXPECT_EQ(c.delivered, c.captured - c.dropped);
  EXPECT_EQ(static_cast<std::int64_t>(d.size()), c.delivered);
  // p = 1 drops everything, p = 0 nothing.
  Camera all(Spec(100.0, 0.003, 0.01, 0.0, 1.0), 5);
  EXPECT_TRUE(RunCamera(&all, 1000).empty());
  EXPECT_EQ(all.counters().dropped, 100);
}

TEST(Camera, DropsDoNotChangeTheNoiseOfKeptFrames) {
  // Same seed, p = 0 and p = 0.5: every frame the lossy camera keeps is
  // bit-identical to the lossless camera's frame at the same grid time
  // (separate noise and drop streams; every grid point draws both).
  Camera lossless(Spec(30.0, 0.003, 0.01), 11);
  Camera lossy(Spec(30.0, 0.003, 0.01, 0.0, 0.5), 11);
  const Pose2 truth{0.5, -0.5, 1.0};
  const std::vector<Delivery> a = RunCamera(&lossless, 20000, truth);
  const std::vector<Delivery> b = RunCamera(&lossy, 20000, truth);
  ASSERT_EQ(a.size(), 600u);
  ASSERT_GT(b.size(), 200u);  // binomial(600, 0.5): 300 ± 12
  ASSERT_LT(b.size(), 400u);
  for (const Delivery& f : b) {
    const auto k = static_cast<std::size_t>(std::llround(f.sample.t_capture_s * 30.0));
    ASSERT_LT(k, a.size());
    EXPECT_EQ(f.sample.t_capture_s, a[k].sample.t_capture_s);
    EXPECT_EQ(f.sample.pose.x, a[k].sample.pose.x);
    EXPECT_EQ(f.sample.pose.y, a[k].sample.pose.y);
    EXPECT_EQ(f.sample.pose.h, a[k].sample.pose.h);
  }
}

TEST(Camera, DeliversAfterTheLatency) {
  // latency 50 ms at 30 Hz, popped every physics step: delivery − capture is
  // in [50 ms, 51 ms) (the first step at or after t_capture + latency, 1 ms
  // grid). At most ceil(30·0.05) + 1 = 3 frames are ever in flight.
  Camera camera(Spec(30.0, 0.003, 0.01, 0.05), 3);
  EXPECT_EQ(camera.capacity(), 3u + Camera::kRingMargin);
  std::vector<Delivery> d;
  std::size_t max_pending = 0;
  for (int n = 0; n < 5000; ++n) {
    const double t = n / kRate;
    camera.Step(t, {});
    max_pending = std::max(max_pending, camera.pending());
    CameraSample s;
    while (camera.Pop(t, &s)) d.push_back({s, t});
  }
  ASSERT_EQ(d.size(), 149u);  // k/30 + 0.05 ≤ 4.999 → k ≤ 148.47
  for (const Delivery& f : d) {
    const double delay = f.t_pop_s - f.sample.t_capture_s;
    EXPECT_GE(delay, 0.05 - 1e-9);
    EXPECT_LT(delay, 0.05 + 1.0 / kRate);
  }
  EXPECT_LE(max_pending, 3u);
  EXPECT_EQ(camera.pending(), 1u);  // k = 149 (4.9667 s) is due at 5.0167 s
  // Nothing is due before its time: the pending frame stays until 5.0167 s.
  CameraSample s;
  EXPECT_FALSE(camera.Pop(5.0, &s));
  EXPECT_TRUE(camera.Pop(149.0 / 30.0 + 0.05, &s));
  EXPECT_EQ(s.t_capture_s, 149.0 / 30.0);
}

TEST(Camera, BlackoutSuppressesItsWindow) {
  // [2, 3) at 30 Hz over 5 s: grid points k = 60 .. 89 (2.0 .. 2.9667 s) are
  // not captured (30 frames); k = 59 (1.9667 s) and k = 90 (3.0 s) are.
  Camera camera(Spec(30.0), 8);
  camera.Blackout(2.0, 3.0);
  const std::vector<Delivery> d = RunCamera(&camera, 5000);
  const CameraCounters c = camera.counters();
  EXPECT_EQ(c.blacked_out, 30);
  EXPECT_EQ(c.captured, 120);  // 150 grid points − 30
  ASSERT_EQ(d.size(), 120u);
  bool saw_59 = false, saw_90 = false;
  for (const Delivery& f : d) {
    const double t = f.sample.t_capture_s;
    EXPECT_FALSE(t >= 2.0 && t < 3.0) << t;
    saw_59 |= t == 59.0 / 30.0;
    saw_90 |= t == 3.0;
  }
  EXPECT_TRUE(saw_59);
  EXPECT_TRUE(saw_90);
  // A second window given mid-run, overlapping nothing: [4, 4.5) → 15 more.
  camera.Blackout(4.0, 4.5);
  camera.Blackout(6.0, 5.0);  // empty: ignored
  Camera again(Spec(30.0), 8);
  again.Blackout(2.0, 3.0);
  again.Blackout(4.0, 4.5);
  RunCamera(&again, 5000);
  EXPECT_EQ(again.counters().blacked_out, 45);
}

TEST(Camera, OutlierHitsExactlyOneFrame) {
  // No noise, truth at the origin: every frame is (0, 0, 0) but the first
  // one captured after InjectOutlier, which is offset by (0.5, −0.25, 4.0),
  // heading wrapped: 4 − 2π = −2.2832.
  Camera camera(Spec(30.0, 0.0, 0.0), 1);
  std::vector<Delivery> d = RunCamera(&camera, 1001);  // frames k = 0 .. 30 (t = 1.0)
  camera.InjectOutlier({0.5, -0.25, 4.0});
  for (int n = 1001; n < 3000; ++n) {
    const double t = n / kRate;
    camera.Step(t, {});
    CameraSample s;
    while (camera.Pop(t, &s)) d.push_back({s, t});
  }
  int offset_frames = 0;
  for (const Delivery& f : d) {
    if (f.sample.pose.x == 0.0 && f.sample.pose.y == 0.0 && f.sample.pose.h == 0.0) continue;
    ++offset_frames;
    EXPECT_EQ(f.sample.t_capture_s, 31.0 / 30.0);  // the next grid point after t = 1.0
    EXPECT_TRUE(Near(f.sample.pose.x, 0.5, {.abs = 0.0}));
    EXPECT_TRUE(Near(f.sample.pose.y, -0.25, {.abs = 0.0}));
    EXPECT_TRUE(AngleNear(f.sample.pose.h, 4.0 - kTwoPi, {.abs = 1e-15}));  // one rounding
  }
  EXPECT_EQ(offset_frames, 1);
  EXPECT_EQ(camera.counters().outliers, 1);
}

TEST(Camera, OutlierWaitsForAFrameThatIsKept) {
  // With drops (p = 0.6) and a blackout right after the injection, the
  // offset still lands on exactly one frame: the first one produced after it.
  Camera camera(Spec(30.0, 0.0, 0.0, 0.0, 0.6), 21);
  std::vector<Delivery> d = RunCamera(&camera, 1001);
  const std::size_t before = d.size();
  camera.InjectOutlier({1.0, 0.0, 0.0});
  camera.Blackout(1.0005, 1.5);
  for (int n = 1001; n < 10000; ++n) {
    const double t = n / kRate;
    camera.Step(t, {});
    CameraSample s;
    while (camera.Pop(t, &s)) d.push_back({s, t});
  }
  ASSERT_GT(d.size(), before);
  EXPECT_EQ(d[before].sample.pose.x, 1.0);  // 0 + 1.0 exactly (no noise)
  EXPECT_GE(d[before].sample.t_capture_s, 1.5);
  int offset_frames = 0;
  for (const Delivery& f : d) offset_frames += f.sample.pose.x != 0.0;
  EXPECT_EQ(offset_frames, 1);
  EXPECT_EQ(camera.counters().outliers, 1);
}

TEST(Camera, DeliversInCaptureOrderToALateConsumer) {
  // latency 0.2 s at 30 Hz, popped only every 100 ms: frames arrive in
  // batches, in strictly increasing capture order, none lost, none twice.
  Camera camera(Spec(30.0, 0.003, 0.01, 0.2), 4);
  const std::vector<Delivery> d = RunCamera(&camera, 10000, {}, 100);
  const CameraCounters c = camera.counters();
  EXPECT_EQ(c.overflowed, 0);
  EXPECT_EQ(c.captured, c.delivered + static_cast<std::int64_t>(camera.pending()));
  ASSERT_GT(d.size(), 280u);
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(d[i].sample.t_capture_s,
              static_cast<double>(i) / 30.0);  // every grid point, in order
    EXPECT_GE(d[i].t_pop_s - d[i].sample.t_capture_s, 0.2 - 1e-9);
  }
}

TEST(Camera, OverflowDropsTheOldest) {
  // latency 1 s, never popped for 5 s: capacity ceil(30·1) + 1 + 16 = 47;
  // 150 frames captured (k = 0 .. 149), so the 103 oldest overflowed and the
  // ring holds k = 103 .. 149.
  Camera camera(Spec(30.0, 0.003, 0.01, 1.0), 6);
  ASSERT_EQ(camera.capacity(), 47u);
  for (int n = 0; n < 5000; ++n) camera.Step(n / kRate, {});
  CameraCounters c = camera.counters();
  EXPECT_EQ(c.captured, 150);
  EXPECT_EQ(c.overflowed, 103);
  EXPECT_EQ(camera.pending(), 47u);
  std::vector<double> t;
  CameraSample s;
  while (camera.Pop(100.0, &s)) t.push_back(s.t_capture_s);
  ASSERT_EQ(t.size(), 47u);
  EXPECT_EQ(t.front(), 103.0 / 30.0);
  EXPECT_EQ(t.back(), 149.0 / 30.0);
  c = camera.counters();
  EXPECT_EQ(c.captured, c.dropped + c.delivered + c.overflowed);
}

TEST(Camera, DeterministicUnderASeed) {
  const auto frames = [](std::uint64_t seed) {
    Camera camera(Spec(30.0, 0.003, 0.01, 0.05, 0.1), seed);
    return RunCamera(&camera, 3000, {0.1, 0.2, 0.3});
  };
  const std::vector<Delivery> a = frames(17), b = frames(17), c = frames(18);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {  // same numbers, same operations: bit-identical
    EXPECT_EQ(a[i].sample.t_capture_s, b[i].sample.t_capture_s);
    EXPECT_EQ(a[i].sample.pose.x, b[i].sample.pose.x);
    EXPECT_EQ(a[i].sample.pose.h, b[i].sample.pose.h);
  }
  ASSERT_FALSE(c.empty());
  EXPECT_NE(a[0].sample.pose.x, c[0].sample.pose.x);
}

TEST(Camera, DisabledNeverProduces) {
  VisionSpec spec = Spec(30.0);
  spec.enabled = false;
  spec.rate_hz = -1.0;  // not checked when disabled
  Camera camera(spec, 1);
  EXPECT_TRUE(RunCamera(&camera, 5000).empty());
  camera.InjectOutlier({1.0, 0.0, 0.0});
  camera.Blackout(0.0, 1.0);
  const CameraCounters c = camera.counters();
  EXPECT_EQ(c.captured + c.dropped + c.blacked_out + c.outliers + c.delivered + c.overflowed, 0);
  EXPECT_EQ(camera.capacity(), 0u);
}

TEST(Camera, StepAndPopDoNotAllocate) {
  Camera camera(Spec(30.0, 0.003, 0.01, 0.05, 0.2), 9);
  test::AllocationGuard guard;
  CameraSample s;
  int popped = 0;
  for (int n = 0; n < 10000; ++n) {
    const double t = n / kRate;
    if (n == 2000) camera.Blackout(3.0, 4.0);
    if (n == 5000) camera.InjectOutlier({0.3, 0.0, 0.0});
    camera.Step(t, {0.1 * t, 0.0, 0.0});
    while (camera.Pop(t, &s)) ++popped;
  }
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(popped, 150);  // ≈ 300 grid points − 30 blacked out, × 0.8 kept
}

TEST(Camera, RejectsBadSpecs) {
  EXPECT_THROW(Camera(Spec(0.0), 1), std::invalid_argument);
  EXPECT_THROW(Camera(Spec(30.0, -0.001), 1), std::invalid_argument);
  EXPECT_THROW(Camera(Spec(30.0, 0.003, NAN), 1), std::invalid_argument);
  EXPECT_THROW(Camera(Spec(30.0, 0.003, 0.01, -0.1), 1), std::invalid_argument);
  EXPECT_THROW(Camera(Spec(30.0, 0.003, 0.01, 0.0, 1.5), 1), std::invalid_argument);
  EXPECT_THROW(Camera(Spec(1e6, 0.003, 0.01, 10.0), 1), std::invalid_argument);  // 1e7 frames
}

}  // namespace
}  // namespace diffctl

namespace diffctl {
namespace {

TEST(CameraInterpolation, PoseIsTheTruthAtTheGridTime) {
  // A noise-free camera at 30 Hz watching a robot moving at 1 m/s along x,
  // stepped at 1 kHz: grid times k/30 fall between physics steps, and each
  // frame must show x = t_capture exactly (linear motion interpolates exactly).
  VisionSpec spec;
  spec.rate_hz = 30.0;
  spec.sigma_xy_m = 0.0;
  spec.sigma_h_rad = 0.0;
  Camera camera(spec, 1);
  int frames = 0;
  for (int n = 0; n <= 1000; ++n) {
    const double t = n / 1000.0;
    camera.Step(t, {t, 0.5, 0.2});
    CameraSample s;
    while (camera.Pop(t, &s)) {
      EXPECT_NEAR(s.pose.x, s.t_capture_s, 1e-12);
      EXPECT_NEAR(s.pose.y, 0.5, 1e-15);
      ++frames;
    }
  }
  EXPECT_EQ(frames, 31);  // k = 0 … 30 in [0, 1] s
}

}  // namespace
}  // namespace diffctl
