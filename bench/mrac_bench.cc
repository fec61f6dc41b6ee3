// Cost of the inner loop per control tick: one MRAC step (docs/math.md §5, §10
// P3–P7, including eq. 17 inverted and the duty map) and the duty map alone
// (docs/math.md §4).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <random>

#include "core/actuation.h"
#include "core/mrac.h"
#include "core/params.h"
#include "core/types.h"

namespace diffctl {
namespace {

// 1024 seeded inputs: moving references, small errors, some saturating, some
// halted (frozen) cycles. A power of two so that the index wraps with a mask.
constexpr std::size_t kInputs = 1024;

std::array<MracInput, kInputs> MakeInputs() {
  std::mt19937_64 rng(0x5eed'3ac0);
  std::uniform_real_distribution<double> speed(-0.5, 0.5), turn(-6.0, 6.0), acc(-0.3, 0.3),
      err(-0.02, 0.02), u(0.0, 1.0);
  std::array<MracInput, kInputs> inputs{};
  for (MracInput& in : inputs) {
    in.v_c = speed(rng);
    in.w_c = turn(rng);
    in.a_ref = acc(rng);
    in.alpha_ref = 10 * acc(rng);
    in.v_enc = in.v_c + err(rng);
    in.w_enc = in.w_c + 10 * err(rng);
    in.halted = u(rng) < 0.05;
  }
  return inputs;
}

void BM_MracStep(benchmark::State& state) {
  const std::array<MracInput, kInputs> inputs = MakeInputs();
  Params params;  // docs/math.md §4/§5 defaults
  const MracParams p = MakeMracParams(params.robot, params.motor, params.limits, params.controller);
  MracState s = MakeMracState(p, 0.0, 0.0);
  std::size_t i = 0;
  for (auto _ : state) {
    MracOutput out = MracStep(p, &s, inputs[i++ & (kInputs - 1)]);
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MracStep);

void BM_DutyMap(benchmark::State& state) {
  std::mt19937_64 rng(0x5eed'3ac1);
  std::uniform_real_distribution<double> f(-0.4, 0.4), m(-0.015, 0.015);
  std::array<ForceMoment, kInputs> commands{};
  for (ForceMoment& c : commands) c = {f(rng), m(rng)};  // about half of them clamp
  const MotorParams motor;
  const DriveGeometry geometry = RobotParams{}.geometry();
  std::size_t i = 0;
  for (auto _ : state) {
    const ForceMoment& c = commands[i++ & (kInputs - 1)];
    DutyCommand d = DutiesFromWheelTorques(
        WheelTorquesFromForceMoment(c.force_N, c.moment_Nm, geometry), motor);
    benchmark::DoNotOptimize(d);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DutyMap);

}  // namespace
}  // namespace diffctl
