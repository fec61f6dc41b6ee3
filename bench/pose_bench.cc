// Cost of a network pose fix (docs/pose-sources.md): one SSL-Vision detection
// datagram (our robot and 11 others of each team) through the receiver's
// Handle (decode, select, clock offset, ring) and the control task's Poll,
// alone and with the EKF's prediction and fusion of the fix, as one control
// cycle does it. Target: decode + fuse ≤ 5 µs a datagram.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "core/ekf.h"
#include "core/params.h"
#include "io/net_pose_source.h"
#include "io/ssl_vision.h"

namespace diffctl {
namespace {

constexpr double kTick_s = 0.01;
constexpr std::int64_t kTick_ns = 10'000'000;
// The sender's clock runs on through the frames; at the wrap the source and
// the filter start again (1/4096 of the iterations: the cost is amortised).
constexpr std::size_t kFrames = 4096;

// A robot on a 0.5 m circle at 0.3 m/s, seen by camera 0 every tick with
// 2 mm noise, among 22 others; capture at the tick, sent 15 ms later.
struct Frames {
  std::vector<std::vector<std::uint8_t>> datagrams;
  std::vector<WheelPair<double>> distance_m;  // the wheels' travel each tick
};

Frames MakeFrames(const DriveGeometry& g) {
  std::mt19937_64 rng(0x5eed);
  std::normal_distribution<double> noise(0.0, 0.002);
  Frames f;
  const double v = 0.3, w = v / 0.5;
  Pose2 p{0.5, 0.0, kPi / 2};
  for (std::size_t k = 0; k < kFrames; ++k) {
    p = IntegrateUnicycle(p, {v, w}, kTick_s);
    std::vector<SslRobotOut> yellow{{0, p.x + noise(rng), p.y + noise(rng), p.h, 0.95}};
    std::vector<SslRobotOut> blue;
    for (std::uint32_t id = 1; id <= 11; ++id) {
      yellow.push_back({id, -1.0 + 0.15 * id, 1.2, 0.1 * id, 0.9});
      blue.push_back({id, -1.0 + 0.15 * id, -1.2, 0.2 * id, 0.9});
    }
    const double t = 1000.0 + kTick_s * static_cast<double>(k);
    f.datagrams.push_back(EncodeSslDetection(0, static_cast<std::uint32_t>(k), t, t + 0.015, yellow, blue));
    const double d = v * kTick_s, dh = w * kTick_s;
    f.distance_m.push_back({d - 0.5 * dh * g.track_width_m, d + 0.5 * dh * g.track_width_m});
  }
  return f;
}

// SSL-Vision, never throttled (the flood limit is not what is measured).
NetPoseSourceOptions Options() {
  NetPoseSourceOptions o;
  o.source.type = PoseSourceType::kSslVision;
  o.source.listen = "127.0.0.1:0";
  o.source.max_rate_hz = 10000;
  return o;
}

void BM_SslDatagramDecode(benchmark::State& state) {
  const Frames f = MakeFrames(RobotParams{}.geometry());
  const NetPoseSourceOptions o = Options();
  NetPoseSource src(o);
  std::size_t k = 0;
  std::int64_t arrival = 0;
  PoseFix fix;
  for (auto _ : state) {
    arrival += kTick_ns;
    benchmark::DoNotOptimize(src.Handle(f.datagrams[k % kFrames], false, arrival));
    benchmark::DoNotOptimize(src.Poll(0.0, &fix));
    ++k;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * f.datagrams[0].size()));
}
BENCHMARK(BM_SslDatagramDecode);

// One control cycle's share: predict the tick, then decode the datagram and
// fuse its fix (15 ms late: the filter replays two ticks).
void BM_SslDatagramDecodeAndFuse(benchmark::State& state) {
  const DriveGeometry g = RobotParams{}.geometry();
  const Frames f = MakeFrames(g);
  const NetPoseSourceOptions o = Options();
  std::optional<NetPoseSource> src;  // not activated: t0 = 0, fix times on the arrival clock
  const EkfParams params;
  Ekf ekf(params, g, kTick_s);
  std::size_t k = 0;
  std::int64_t epoch_ns = 0;
  PoseFix fix;
  for (auto _ : state) {
    const std::size_t i = k % kFrames;
    if (i == 0) {
      src.emplace(o);
      epoch_ns += static_cast<std::int64_t>(kFrames + 100) * kTick_ns;
    }
    const std::int64_t now = epoch_ns + static_cast<std::int64_t>(i + 1) * kTick_ns;
    if (i == 0) ekf.Reset(Pose2{0.5, 0.0, kPi / 2}, static_cast<double>(now) * 1e-9 - kTick_s);
    ekf.Predict(static_cast<double>(now) * 1e-9, f.distance_m[i]);
    src->Handle(f.datagrams[i], false, now);
    if (src->Poll(0.0, &fix)) benchmark::DoNotOptimize(ekf.FuseDeferred(fix));
    ekf.Settle();
    ++k;
  }
  // What the filter did with the fixes: nearly all must be fused for the cost to mean anything.
  const EkfCounters& c = ekf.counters();
  const double n = static_cast<double>(state.iterations());
  state.counters["fused"] = static_cast<double>(c.accepted) / n;
  state.counters["gated"] = static_cast<double>(c.rejected + c.reinitialized) / n;
  state.counters["too_old"] = static_cast<double>(c.too_old) / n;
  state.counters["future"] = static_cast<double>(c.from_future + c.nonfinite) / n;
}
BENCHMARK(BM_SslDatagramDecodeAndFuse);

}  // namespace
}  // namespace diffctl
