// Benchmarks of sim/dynamic_plant.h: one RK4 physics step with the default
// motors (L_a = 0), and with slip, unequal radii and L_a > 0. The counter
// sim_s_per_s is simulated seconds per wall second at 1 kHz, i.e. the
// real-time factor of the plant alone (target: a 600 s run at 1 kHz ≥ 5000×
// real time overall, so a step must be well under 100 ns).
#include <benchmark/benchmark.h>

#include "core/params.h"
#include "sim/dynamic_plant.h"

namespace diffctl {
namespace {

constexpr double kDt = 0.001;  // [s] 1 kHz physics

void Report(benchmark::State& state) {
  state.SetItemsProcessed(state.iterations());
  state.counters["sim_s_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()) * kDt,
                                                     benchmark::Counter::kIsRate);
}

// Steps `plant` at a gentle turn (duties 55 % / 65 %) for the whole timing loop.
void StepAtConstantDuty(benchmark::State& state, DynamicPlant* plant) {
  plant->SetDuty({55.0, 65.0});
  for (auto _ : state) {
    plant->Step();
    benchmark::DoNotOptimize(plant->pose());
    benchmark::DoNotOptimize(plant->wheel_angle_rad());
  }
  Report(state);
}

// DynamicPlant::Step, defaults (quasi-static current), a gentle turn.
void BM_DynamicPlantStep(benchmark::State& state) {
  DynamicPlant plant({0.0, 0.0, 0.0}, kDt, RobotParams{}, MotorParams{}, PlantSpec{}, 7);
  StepAtConstantDuty(state, &plant);
}
BENCHMARK(BM_DynamicPlantStep);

// With σ_slip = 0.01 (two normals a step), R_true = [1.002, 0.998]·R,
// L_a = 0.05 H (currents as states) and τ_c = 1e−4 N·m (four tanh a stage).
void BM_DynamicPlantStepImperfect(benchmark::State& state) {
  PlantSpec spec;
  spec.wheel_radius_scale = {1.002, 0.998};
  spec.wheel_slip_sigma = 0.01;
  MotorParams motor;
  motor.inductance_H = 0.05;
  motor.coulomb_friction_Nm = 1e-4;
  DynamicPlant plant({0.0, 0.0, 0.0}, kDt, RobotParams{}, motor, spec, 7);
  StepAtConstantDuty(state, &plant);
}
BENCHMARK(BM_DynamicPlantStepImperfect);

}  // namespace
}  // namespace diffctl
