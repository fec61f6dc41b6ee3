// Signed distance from a point to a polyline, tracked along the path: the
// cross-track metric of follow_path (docs/math.md §9).
//
// d = (p − c) · n, with c the closest point of the polyline and n the unit
// left normal of the direction of travel: positive to the LEFT. The closest
// point is searched only in a window around the last one — the segments whose
// arc-length range meets [s_c − window_behind, s_c + window_ahead] (s_c = arc
// length of the last closest point; defaults 0.1 m behind, 0.5 m ahead) — so
// that where a path crosses itself (a figure-eight) the point stays on the
// branch it is following instead of jumping to the nearest other branch.
// The window must be shorter than the path between two passes through a
// crossing and longer than the path travelled between two Update() calls.
//
// A closed polyline (first point == last within 1e-9 m, as for the closed
// spline of follow_path) has no ends: the window wraps from the last segment
// to the first, so a robot that laps or overshoots the closing point is
// measured against the start of the path.
//
// Memory for `capacity` points is allocated in the constructor; Set(),
// Reset() and Update() never allocate.
#pragma once

#include <span>
#include <vector>

#include "core/commands.h"

namespace diffctl {

class PolylineTracker {
 public:
  /// Allocates for up to `capacity` ≥ 2 points (throws std::invalid_argument
  /// otherwise). Window lengths [m] as above, both ≥ 0.
  explicit PolylineTracker(int capacity, double window_ahead_m = 0.5, double window_behind_m = 0.1);

  /// Sets the polyline (x_m, y_m of each point, in the direction of travel)
  /// and resets the cursor. Needs 2 ≤ n ≤ capacity, finite coordinates,
  /// consecutive points > 1e-9 m apart; returns false and keeps the previous
  /// polyline otherwise.
  bool Set(std::span<const Waypoint> points);

  /// Moves the cursor back to the start of the polyline (segment 0, s_c = 0).
  void Reset();

  /// Signed distance [m] from (x, y) [m] to the polyline within the window,
  /// positive to the left; advances the cursor to the closest segment.
  /// Beyond the ends of an open polyline it is the distance to the end point
  /// (signed by the end segment's direction); at a vertex the sign follows the bisector of the
  /// two segments. NaN (cursor unchanged) for a non-finite point or no polyline.
  double Update(double x_m, double y_m);

  /// Index of the segment of the last closest point, in [0, size() − 2].
  int segment() const { return segment_; }
  /// Arc length s_c [m] of the last closest point along the polyline.
  double arc_length_m() const { return s_closest_; }
  /// Number of points of the polyline (0 before the first Set).
  int size() const { return num_points_; }
  /// First point == last point: the window wraps around.
  bool closed() const { return closed_; }

 private:
  int capacity_ = 0;
  double ahead_m_ = 0.5;
  double behind_m_ = 0.1;
  int num_points_ = 0;
  bool closed_ = false;
  int segment_ = 0;
  double s_closest_ = 0.0;
  std::vector<double> x_, y_;    // points
  std::vector<double> ux_, uy_;  // unit direction of segment i
  std::vector<double> len_;      // length of segment i
  std::vector<double> s_;        // arc length at point i
};

}  // namespace diffctl
