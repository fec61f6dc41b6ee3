// Benchmarks of the planner and of one whole control cycle (docs/architecture.md
// §2), on the commands a robot spends its time in.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/control_cycle.h"
#include "core/kinematics.h"
#include "core/odometry.h"
#include "core/planner.h"

namespace diffctl {
namespace {

std::vector<Waypoint> FigureEight(int n, double a) {
  std::vector<Waypoint> pts;
  for (int i = 0; i <= n; ++i) {
    const double t = 2.0 * kPi * i / n;
    pts.push_back({a * std::sin(t), a * std::sin(t) * std::cos(t), 0.0, false, 0.0});
  }
  return pts;
}

Command MakeCommand(int which, const std::vector<Waypoint>& path) {
  Command c;
  if (which == 0) {
    c.type = CommandType::kSetVelocity;
    c.v_mps = 0.3;
    c.angle_rad = 0.2;
  } else {
    c.type = CommandType::kFollowPath;
    c.v_mps = 0.3;
    c.points = path;
  }
  return c;
}

// Planner::Step alone, robot on the reference. Arg 0: set_velocity, 1: follow_path.
void BM_Planner(benchmark::State& state) {
  Params p;
  p.controller.period_s = 0.001;
  const std::vector<Waypoint> path = FigureEight(400, 1.2);
  Planner planner(p);
  Pose2 robot{0.0, 0.0, kPi / 4};
  planner.Accept(MakeCommand(static_cast<int>(state.range(0)), path), robot, 0.0);
  double t = 0.0;
  for (auto _ : state) {
    const Reference& r = planner.Step(t, robot);
    benchmark::DoNotOptimize(r);
    robot = r.pose;
    t += 0.001;
    if (planner.mode() == MotionMode::kHold) {  // restart the lap, outside the timing
      state.PauseTiming();
      planner.Accept(MakeCommand(1, path), robot, t);
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Planner)->Arg(0)->Arg(1);

// ControlCycle::Step: encoder processing, EKF predict (and a camera fix every
// third cycle, as a 30 Hz camera at a 100 Hz control rate), planner, pose
// error, law, limits, virtual-point events and the record. The robot is an
// ideal unicycle with exact wheel angles (not timed apart). Arg as above.
void BM_ControlCycle(benchmark::State& state) {
  Params p;
  constexpr double kPeriod = 0.01;
  p.controller.period_s = kPeriod;
  const std::vector<Waypoint> path = FigureEight(400, 1.2);
  const DriveGeometry g = p.robot.geometry();
  const double cpr = CountsPerWheelRev(p.encoder, p.motor.gear_ratio);
  ControlCycle cycle(p);
  Pose2 pose{0.0, 0.0, kPi / 4};
  WheelPair<double> phi;
  double t = 0.0;
  auto read = [&] {
    return EncoderReading{{static_cast<std::int64_t>(std::floor(phi.left * cpr / kTwoPi)),
                           static_cast<std::int64_t>(std::floor(phi.right * cpr / kTwoPi))},
                          t};
  };
  cycle.Start(pose, read());
  const Command first[] = {MakeCommand(static_cast<int>(state.range(0)), path)};
  CycleInput in;
  in.commands = first;
  PoseFix fix;
  int k = 0;
  for (auto _ : state) {
    in.t_s = t;
    in.encoders = read();
    fix = {t, pose};
    in.fixes = (k++ % 3 == 0) ? std::span<const PoseFix>(&fix, 1) : std::span<const PoseFix>{};
    const CycleRecord& r = cycle.Step(in);
    benchmark::DoNotOptimize(r);
    in.commands = {};
    const WheelPair<double> rates = WheelRatesFromTwist(g, r.desired);
    phi.left += rates.left * kPeriod;
    phi.right += rates.right * kPeriod;
    pose = IntegrateUnicycle(pose, r.desired, kPeriod);
    t += kPeriod;
    if (cycle.planner().mode() == MotionMode::kHold) {
      state.PauseTiming();
      const Command again[] = {MakeCommand(1, path)};
      in.commands = again;
      cycle.Step(in);
      in.commands = {};
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ControlCycle)->Arg(0)->Arg(1);

}  // namespace
}  // namespace diffctl
