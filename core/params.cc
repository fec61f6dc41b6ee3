#include "core/params.h"

namespace diffctl {

PlannerRamps ResolvePlannerRamps(const Params& p) {
  // docs/math.md §10 P1: the planner asks for less than the robot can do, so that
  // the reference model (A_v ≥ 1.2 A_r, A_ω ≥ 1.2 α) and the law keep headroom.
  constexpr double kHeadroom = 1.2;
  return {p.planner.accel_mps2.value_or(p.limits.accel_max_mps2 / kHeadroom),
          p.planner.turn_rate_radps.value_or(p.limits.w_max_radps / kHeadroom),
          p.planner.turn_accel_radps2.value_or(p.limits.angular_accel_max_radps2 / kHeadroom)};
}

}  // namespace diffctl
