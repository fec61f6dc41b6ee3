#include "core/path_plan.h"

#include <algorithm>
#include <cmath>

namespace diffctl {
namespace {

// The wheel-speed limit of the path profile keeps this headroom for the
// tracking law's corrections, as the planner's ramps do (docs/math.md §10 P1).
constexpr double kWheelSpeedHeadroom = 1.2;
// Refit rounds before the plan falls back to interpolating every point; each
// round keeps at least one more point, and a round typically fixes all spans.
constexpr int kMaxRefineRounds = 32;
// Newton steps of the projection of a point onto a spline segment.
constexpr int kProjectionSteps = 8;
// A profile is "far below" the command when driving it takes this many
// times as long as the commanded speed with its ramps would.
constexpr double kSlowFactor = 2.0;

// Distance from p to the segment a–b (to a when a and b coincide).
double DistanceToSegment(const Waypoint& p, const Waypoint& a, const Waypoint& b) {
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  const double len2 = dx * dx + dy * dy;
  double t = 0.0;
  if (len2 > 0.0) t = std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / len2, 0.0, 1.0);
  return std::hypot(p.x_m - (a.x_m + t * dx), p.y_m - (a.y_m + t * dy));
}

}  // namespace

PathSpeedLimits PathLimitsFor(const Params& params, double v_mps) {
  const PlannerRamps ramps = ResolvePlannerRamps(params);
  PathSpeedLimits lim;
  lim.v_mps = v_mps;
  lim.accel_mps2 = ramps.accel_mps2;
  lim.w_max_radps = ramps.turn_rate_radps;
  lim.angular_accel_max_radps2 = ramps.turn_accel_radps2;
  lim.wheel_speed_max_mps =
      params.robot.wheel_radius_m * params.limits.wheel_speed_max_radps / kWheelSpeedHeadroom;
  lim.track_width_m = params.robot.track_width_m;
  return lim;
}

PathPlan::PathPlan(const Params& params)
    : params_(params),
      limits_(PathLimitsFor(params, 0.0)),
      tolerance_m_(params.planner.path_tolerance_m),
      capacity_(std::max(2, params.planner.max_path_points)),
      points_(new Waypoint[capacity_]),
      fit_points_(new Waypoint[capacity_]),
      keep_(new std::uint8_t[capacity_]),
      stack_(new int[2 * capacity_ + 2]),
      kept_index_(new int[capacity_]),
      spline_(capacity_),
      profile_(PathSpeedProfile::kSamplesPerSegment * capacity_ + 64) {}

void PathPlan::Simplify(std::span<const Waypoint> in) {
  const int n = static_cast<int>(in.size());
  std::fill_n(keep_.get(), n, std::uint8_t{0});
  keep_[0] = keep_[n - 1] = 1;
  if (tolerance_m_ <= 0.0) {
    std::fill_n(keep_.get(), n, std::uint8_t{1});
    return;
  }
  // Douglas–Peucker on an explicit stack of spans [a, b].
  int top = 0;
  stack_[top++] = 0;
  stack_[top++] = n - 1;
  while (top > 0) {
    const int b = stack_[--top];
    const int a = stack_[--top];
    double worst = 0.0;
    int at = -1;
    for (int i = a + 1; i < b; ++i) {
      const double d = DistanceToSegment(in[i], in[a], in[b]);
      if (d > worst) {
        worst = d;
        at = i;
      }
    }
    // A closed path's first span has coinciding ends: split it at its far point.
    if (at >= 0 && (worst > tolerance_m_ || (a == 0 && b == n - 1 && worst > 0.0 &&
                                            std::hypot(in[b].x_m - in[a].x_m,
                                                       in[b].y_m - in[a].y_m) <=
                                                PathSpline::kCoincident_m))) {
      keep_[at] = 1;
      stack_[top++] = a;
      stack_[top++] = at;
      stack_[top++] = at;
      stack_[top++] = b;
    }
  }
}

double PathPlan::DeviationOf(int i, int segment, double s0_m, double s1_m) const {
  // Newton on f(s) = (r(s) − p)·T(s), f' = 1 + κ (r − p)·N, within [s0, s1],
  // from the middle; the ends are candidates too.
  const Waypoint& p = points_[i];
  auto distance_at = [&](double s) {
    const PathSpline::Sample q = spline_.EvaluateOnSegment(segment, s);
    return std::hypot(q.pose.x - p.x_m, q.pose.y - p.y_m);
  };
  double best = std::min(distance_at(s0_m), distance_at(s1_m));
  double s = 0.5 * (s0_m + s1_m);
  for (int k = 0; k < kProjectionSteps; ++k) {
    const PathSpline::Sample q = spline_.EvaluateOnSegment(segment, s);
    const double c = std::cos(q.pose.h), sn = std::sin(q.pose.h);
    const double rx = q.pose.x - p.x_m, ry = q.pose.y - p.y_m;
    best = std::min(best, std::hypot(rx, ry));
    const double f = rx * c + ry * sn;
    const double fp = 1.0 + q.curvature_1pm * (-rx * sn + ry * c);
    const double step = fp > 0.1 ? f / fp : f;  // a plain gradient step where Newton is unsafe
    s = std::clamp(s - step, s0_m, s1_m);
  }
  return std::min(best, distance_at(s));
}

bool PathPlan::Refine() {
  // Every input point against the spline segment between the kept points
  // around it; the worst of each span that is out of tolerance is kept.
  const int m = spline_.segment_count();
  bool added = false;
  max_deviation_m_ = 0.0;
  for (int j = 0; j < m; ++j) {
    const int a = kept_index_[j], b = kept_index_[j + 1];
    if (b - a < 2) continue;
    const double s0 = spline_.knot_arc_length_m(j), s1 = spline_.knot_arc_length_m(j + 1);
    double worst = 0.0;
    int at = -1;
    for (int i = a + 1; i < b; ++i) {
      const double d = DeviationOf(i, j, s0, s1);
      if (d > worst) {
        worst = d;
        at = i;
      }
    }
    max_deviation_m_ = std::max(max_deviation_m_, worst);
    if (worst > tolerance_m_ && at >= 0) {
      keep_[at] = 1;
      added = true;
    }
  }
  return added;
}

bool PathPlan::Prepare(const Command& command, Message* why) {
  valid_ = false;
  warning_.Clear();
  error_.Clear();
  if (PrepareImpl(command, &error_)) return true;
  if (why != nullptr) *why = error_;
  return false;
}

bool PathPlan::PrepareImpl(const Command& command, Message* why) {
  const int n = static_cast<int>(command.points.size());
  if (command.type != CommandType::kFollowPath) {
    why->Set("not a follow_path command");
    return false;
  }
  if (n < 2 || n > capacity_) {
    why->Set("follow_path: %d points; 2 to %d allowed (planner.max_path_points)", n, capacity_);
    return false;
  }
  if (!ValidateCommand(command, params_, why)) return false;
  std::copy(command.points.begin(), command.points.end(), points_.get());
  num_points_ = n;
  command_ = command;
  command_.points = points();
  command_.plan = this;
  command_.trajectory = nullptr;
  const std::span<const Waypoint> in = points();

  Simplify(in);
  bool fitted = false;
  for (int round = 0; round <= kMaxRefineRounds; ++round) {
    if (round == kMaxRefineRounds) std::fill_n(keep_.get(), n, std::uint8_t{1});
    int m = 0;
    for (int i = 0; i < n; ++i) {
      if (keep_[i] == 0) continue;
      kept_index_[m] = i;
      fit_points_[m++] = in[i];
    }
    if (!spline_.Fit({fit_points_.get(), static_cast<size_t>(m)})) {
      if (m == n) break;  // the points themselves cannot be fitted
      std::fill_n(keep_.get(), n, std::uint8_t{1});  // a simplified fit failed: all points
      continue;
    }
    if (m == n || !Refine()) {
      if (m == n) max_deviation_m_ = 0.0;
      fitted = true;
      break;
    }
  }
  if (!fitted) {
    why->Set("follow_path: the points cannot be fitted (repeated points, a cusp or a "
             "path that doubles back on itself)");
    return false;
  }

  PathSpeedLimits lim = limits_;
  lim.v_mps = command.v_mps;
  if (!profile_.Build(spline_, lim)) {
    why->Set("follow_path: no speed profile for v = %g m/s along a %.3f m path", command.v_mps,
             spline_.length_m());
    return false;
  }

  // How long the profile takes, against the commanded speed with its ramps.
  const double length = spline_.length_m();
  const double v = command.v_mps, a = lim.accel_mps2;
  double time_s = 0.0;
  const double ramp_m = v * v / (2.0 * a);
  min_cruise_mps_ = v;
  double slowest_s = 0.0;
  for (int i = 0; i + 1 < profile_.size(); ++i) {
    const double ds = profile_.sample_s_m(i + 1) - profile_.sample_s_m(i);
    const double mean_v = 0.5 * (profile_.speed_mps(i) + profile_.speed_mps(i + 1));
    if (mean_v > 0.0) time_s += ds / mean_v;
    const double s = profile_.sample_s_m(i);
    if (s > ramp_m && s < length - ramp_m && profile_.speed_mps(i) < min_cruise_mps_) {
      min_cruise_mps_ = profile_.speed_mps(i);
      slowest_s = s;
    }
  }
  const double ideal_s = length >= 2.0 * ramp_m ? length / v + v / a : 2.0 * std::sqrt(length / a);
  mean_speed_mps_ = time_s > 0.0 ? length / time_s : 0.0;
  if (time_s > kSlowFactor * ideal_s) {
    warning_.Set("follow_path: the path's curvature caps the speed: %.1f s at a mean %.3f m/s "
                 "where v = %g m/s would take %.1f s (slowest %.3f m/s at %.2f m of %.2f m); "
                 "smooth the path or raise planner.path_tolerance",
                 time_s, mean_speed_mps_, v, ideal_s, min_cruise_mps_, slowest_s, length);
  }
  valid_ = true;
  return true;
}

}  // namespace diffctl
