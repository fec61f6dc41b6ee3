// Cost of the kinematic outer loop per control tick: pose error (docs/math.md §2),
// the tracking law and the wheel-speed saturation (docs/math.md §9).
#include <benchmark/benchmark.h>

#include <array>
#include <cstddef>
#include <random>

#include "core/params.h"
#include "core/pose_error.h"
#include "core/tracking_law.h"
#include "core/types.h"

namespace diffctl {
namespace {

struct LawInput {
  Pose2 robot;
  Pose2 ghost;
  Twist2 reference;
};

// 1024 varied inputs (seeded): errors from mm to dm, every heading, forward
// and reversing references, some beyond the limits so that both saturation
// branches run. A power of two so that the index wraps with a mask.
constexpr std::size_t kInputs = 1024;

std::array<LawInput, kInputs> MakeInputs() {
  std::mt19937_64 rng(0x5eed'b001);
  std::uniform_real_distribution<double> pos(-2.0, 2.0), offset(-0.2, 0.2), head(-kPi, kPi);
  std::uniform_real_distribution<double> speed(-0.6, 0.6), turn(-8.0, 8.0);
  std::array<LawInput, kInputs> inputs{};
  for (LawInput& in : inputs) {
    in.ghost = {pos(rng), pos(rng), head(rng)};
    in.robot = {in.ghost.x + offset(rng), in.ghost.y + offset(rng),
                WrapAngle(in.ghost.h + offset(rng))};
    in.reference = {speed(rng), turn(rng)};
  }
  return inputs;
}

void BM_TrackingLaw(benchmark::State& state) {
  const std::array<LawInput, kInputs> inputs = MakeInputs();
  LimitsParams limits;
  limits.saturation =
      state.range(0) == 0 ? WheelSaturation::kKeepTurnRate : WheelSaturation::kKeepCurvature;
  const DriveGeometry geometry = RobotParams{}.geometry();
  const TrackingGains gains;  // docs/math.md §2 defaults: K_x 1, K_y 36, K_h 2.4
  std::size_t i = 0;
  for (auto _ : state) {
    const LawInput& in = inputs[i++ & (kInputs - 1)];
    const PoseError e = ComputePoseError(in.robot, in.ghost);
    const Twist2 command = TrackingLaw(TrackingLawForm::kChapter, gains, e, in.reference);
    LimitedTwist out = LimitTwist(limits, geometry, command);
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(state.range(0) == 0 ? "keep_turn_rate" : "keep_curvature");
}
BENCHMARK(BM_TrackingLaw)->Arg(0)->Arg(1);

}  // namespace
}  // namespace diffctl
