// The clock-offset estimate: late messages cannot bend it, a drifting remote
// clock is followed within a window, a reset forgets.
#include "runtime/clock_offset.h"

#include <gtest/gtest.h>

#include <random>

namespace diffctl {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(ClockOffsetTest, DelaySpikesDoNotBendIt) {
  ClockOffset c;
  EXPECT_FALSE(c.valid());
  std::mt19937 rng(3);
  std::exponential_distribution<double> jitter(1.0 / 0.2);  // mean 0.2 ms of scheduling delay
  const std::int64_t offset = 123'456'789;
  for (int i = 0; i < 5000; ++i) {  // 10 s at 2 ms
    const std::int64_t remote = i * 2 * kMs;
    std::int64_t delay = 50'000 + static_cast<std::int64_t>(jitter(rng) * kMs);  // ≥ 50 µs
    if (i % 97 == 0) delay += 20 * kMs;  // a 20 ms stall now and then
    c.Add(remote, remote + offset + delay);
    ASSERT_TRUE(c.valid());
    ASSERT_GE(c.offset_ns(), offset + 50'000);  // never below the true offset + the least delay
  }
  // Within 20 µs of offset + the least delay, whatever the spikes.
  EXPECT_LT(c.offset_ns() - (offset + 50'000), 20'000);
}

TEST(ClockOffsetTest, FollowsADriftingClockWithinAWindow) {
  ClockOffset c;                // 8 × 0.25 s
  const double drift = 100e-6;  // the remote clock runs 100 ppm slow
  std::int64_t worst = 0;
  for (int i = 0; i < 10'000; ++i) {  // 20 s
    const std::int64_t host = i * 2 * kMs;
    const std::int64_t remote = static_cast<std::int64_t>(host * (1.0 - drift));
    c.Add(remote, host + 100'000);
    const std::int64_t truth = host - remote + 100'000;
    if (i > 1000) worst = std::max(worst, truth - c.offset_ns());
  }
  EXPECT_GE(worst, 0);
  EXPECT_LE(worst, 210'000);  // drift × window = 100 ppm × 2 s (+ one block)
}

TEST(ClockOffsetTest, ResetForgetsAndAGapEmptiesTheWindow) {
  ClockOffset c;
  c.Add(0, 5 * kMs);
  EXPECT_EQ(c.offset_ns(), 5 * kMs);
  c.Reset();
  EXPECT_FALSE(c.valid());
  c.Add(1000 * kMs, 1009 * kMs);
  EXPECT_EQ(c.offset_ns(), 9 * kMs);
  // After a silence longer than the window the old minimum is gone.
  c.Add(1001 * kMs, 1003 * kMs);
  EXPECT_EQ(c.offset_ns(), 2 * kMs);
  c.Add(5000 * kMs, 5007 * kMs);
  EXPECT_EQ(c.offset_ns(), 7 * kMs);
}

}  // namespace
}  // namespace diffctl
