// Benchmarks of the simulator's sensors and plant: one physics step of the
// kinematic plant (ideal, and with radius/track errors plus wheel slip) and
// one camera step (capture, noise, drop, queue) with its Pop.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "core/kinematics.h"
#include "sim/camera.h"
#include "sim/encoders.h"
#include "sim/kinematic_plant.h"

namespace diffctl {
namespace {

constexpr double kDt = 0.001;  // [s] 1 kHz physics

// KinematicPlant::Step, ideal unicycle (the lockstep host's plant), on a slow turn.
void BM_KinematicPlantStep(benchmark::State& state) {
  KinematicPlant plant({0.0, 0.0, 0.0}, kDt);
  plant.SetCommand({0.3, 0.2});
  for (auto _ : state) {
    plant.Step();
    benchmark::DoNotOptimize(plant.pose());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_KinematicPlantStep);

// KinematicPlant::Step with R_true = [1.002, 0.998]·R, L_true = 1.01·L and
// σ_slip = 0.01 (two normals and one arc a step), plus the encoder read.
void BM_KinematicPlantStepImperfect(benchmark::State& state) {
  PlantSpec spec;
  spec.wheel_radius_scale = {1.002, 0.998};
  spec.track_width_scale = 1.01;
  spec.wheel_slip_sigma = 0.01;
  KinematicPlant plant({0.0, 0.0, 0.0}, kDt, DriveGeometry{0.025, 0.07}, spec, 7);
  const Encoders encoders(EncoderParams{512, 4}, 3.71);
  plant.SetCommand({0.3, 0.2});
  for (auto _ : state) {
    plant.Step();
    benchmark::DoNotOptimize(plant.pose());
    benchmark::DoNotOptimize(encoders.Count(plant.wheel_angle_rad()));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_KinematicPlantStepImperfect);

// Camera::Step + Pop once per physics step: 30 Hz, 50 ms latency, 10 % drops
// (a frame every ~33 steps; the others only check the grid).
void BM_CameraStep(benchmark::State& state) {
  VisionSpec spec;
  spec.enabled = true;
  spec.rate_hz = 30.0;
  spec.latency_s = 0.05;
  spec.drop_probability = 0.1;
  Camera camera(spec, 3);
  std::int64_t n = 0;
  CameraSample sample;
  for (auto _ : state) {
    const double t = static_cast<double>(n++) * kDt;
    camera.Step(t, {0.3 * t, 0.0, 0.0});
    while (camera.Pop(t, &sample)) benchmark::DoNotOptimize(sample);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["frames"] = static_cast<double>(camera.counters().delivered);
}
BENCHMARK(BM_CameraStep);

}  // namespace
}  // namespace diffctl
