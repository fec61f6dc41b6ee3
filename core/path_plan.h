// A follow_path command made ready to drive: the points simplified within
// planner.path_tolerance, the spline fitted through what is kept, and the
// speed profile along it (docs/planner.md "follow_path").
//
// Fitting and profiling cost O(n) to O(n log n) in the number of points (a
// 20 000-point path takes milliseconds), so they are done where the command
// arrives — the command server's thread, the script task, the lockstep
// runner's loop — into a preallocated PathPlan slot of a PathPlanPool
// (core/prepared.h). The control cycle then only swaps a ready plan in
// (Planner::Accept), in O(1).
//
// Why simplify: planners' paths are noisy (1 mm of noise on points 2 cm
// apart) and an interpolating spline turns the noise into curvature, which
// the speed profile answers by crawling. Points are kept by a
// Douglas–Peucker pass with the tolerance ε, the spline is fitted through
// the kept points, and every input point is then checked against the fitted
// curve: where one lies farther than ε, it is kept too and the spline is
// fitted again. So the fitted path passes within ε of every input point
// (and through the first and the last), and ε = 0 interpolates them all.
//
// Memory for planner.max_path_points points is allocated in the
// constructor; Prepare() never allocates.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/commands.h"
#include "core/message.h"
#include "core/params.h"
#include "core/path_profile.h"
#include "core/prepared.h"
#include "core/spline.h"

namespace diffctl {

/// The follow_path ghost's limits for cruise speed v [m/s] (docs/math.md §9):
/// the planner's ramps, the turn-rate limits and the wheel speed with a margin.
PathSpeedLimits PathLimitsFor(const Params& params, double v_mps);

class PathPlan final : public PreparedSlot {
 public:
  /// Allocates for params.planner.max_path_points points.
  explicit PathPlan(const Params& params);

  /// Makes `command` (a follow_path) ready: ValidateCommand (every point in
  /// the field, distinct, v within the limits: O(n), here and not on the
  /// control task), simplify, fit, check, profile. Returns false with `why`
  /// naming what was wrong; the plan is then not valid.
  /// Never allocates; must not be called while a planner uses this plan.
  bool Prepare(const Command& command, Message* why);

 private:
  bool PrepareImpl(const Command& command, Message* why);

 public:

  const PathSpline& spline() const { return spline_; }
  const PathSpeedProfile& profile() const { return profile_; }
  /// The command's own points, as given (a view into this plan).
  std::span<const Waypoint> points() const { return {points_.get(), static_cast<size_t>(num_points_)}; }

  /// Points the spline was fitted through (≤ points().size()).
  int kept_points() const { return spline_.size() + (spline_.closed() ? 1 : 0); }
  /// Largest distance of an input point from the fitted path [m] (≤ tolerance).
  double max_deviation_m() const { return max_deviation_m_; }
  /// Mean speed of the profile along the path, L / (time to drive it) [m/s].
  double mean_speed_mps() const { return mean_speed_mps_; }
  /// The lowest cruise speed of the profile away from its start and end ramps [m/s].
  double min_cruise_speed_mps() const { return min_cruise_mps_; }
  // warning() (PreparedSlot) is non-empty when the profile caps the speed
  // far below the commanded v: the path's curvature, not the command, sets
  // the pace.

 private:
  void Simplify(std::span<const Waypoint> in);  // fills keep_ with the Douglas–Peucker set
  double DeviationOf(int i, int segment, double s0_m, double s1_m) const;
  bool Refine();  // adds the worst point of each span out of tolerance

  Params params_;           // what ValidateCommand checks against
  PathSpeedLimits limits_;  // v_mps is the command's
  double tolerance_m_ = 0.0;
  int capacity_ = 0;
  std::unique_ptr<Waypoint[]> points_;  // the command's points
  int num_points_ = 0;
  std::unique_ptr<Waypoint[]> fit_points_;  // the kept points, fitted through
  std::unique_ptr<std::uint8_t[]> keep_;    // 1 where point i is kept
  std::unique_ptr<int[]> stack_;            // Douglas–Peucker spans, 2 ints each
  std::unique_ptr<int[]> kept_index_;       // input index of fit point j
  PathSpline spline_;
  PathSpeedProfile profile_;
  double max_deviation_m_ = 0.0;
  double mean_speed_mps_ = 0.0;
  double min_cruise_mps_ = 0.0;
};

/// PathPlan slots that one producer thread fills and the control task
/// releases (core/prepared.h).
using PathPlanPool = SlotPool<PathPlan>;

}  // namespace diffctl
