// C² cubic spline through 2-D points, parametrised by arc length: the path of
// the follow_path ghost (docs/math.md §9).
//
// x(u), y(u) are cubic splines in the chord-length parameter u (u_0 = 0,
// u_{i+1} = u_i + |p_{i+1} − p_i|): natural (r'' = 0 at both ends) for an open
// path, periodic (C² across the closure) when the first and last points
// coincide. Arc length s(u) = ∫|r'(u)| du is tabulated per segment (Gauss–
// Legendre on kPieces sub-pieces) and inverted by Newton's method, so that
// Evaluate(s) is the point at arc length s to better than 1e-9 m.
//
// Memory for `capacity` points is allocated in the constructor; Fit() and
// Evaluate() never allocate.
#pragma once

#include <span>
#include <vector>

#include "core/commands.h"
#include "core/types.h"

namespace diffctl {

/// Index i of the interval knots[i] ≤ s < knots[i+1] among `count` ≥ 2 sorted
/// knots (i in [0, count − 2]; s outside is clamped to the first/last interval).
/// Starts at `hint` and steps forward/backward a few intervals (O(1) for
/// sequential access), falling back to a binary search for big jumps.
int LocateInterval(const double* knots, int count, double s, int hint);

class PathSpline {
 public:
  /// Sub-pieces per segment of the arc-length table (equal steps in u).
  static constexpr int kPieces = 4;
  /// Two consecutive points closer than this [m] are duplicates (rejected);
  /// first and last closer than this close the path.
  static constexpr double kCoincident_m = 1e-9;

  /// Sample of the path at one arc length.
  struct Sample {
    Pose2 pose;                 // position [m], h = tangent direction atan2(y', x') [rad], wrapped
    double curvature_1pm;       // κ = (x'y'' − y'x'')/|r'|³ [1/m], CCW positive
    double dcurvature_ds_1pm2;  // κ' = dκ/ds [1/m²]
  };

  /// Allocates for up to `capacity` ≥ 2 points (throws std::invalid_argument otherwise).
  explicit PathSpline(int capacity);

  /// Fits the spline through `points` (only x_m, y_m are used) in O(n).
  /// Needs 2 ≤ n ≤ capacity, finite coordinates, consecutive points > 1e-9 m
  /// apart; first == last (within 1e-9 m) makes a closed periodic spline,
  /// which needs ≥ 3 distinct points. n = 2 gives the straight segment.
  /// Also rejects a fit with a cusp, where the points double back on a line
  /// and r'(u) vanishes: checked at 33 equally spaced nodes a segment, a cusp
  /// is |r'| < 1e-3 or r' turning by ≥ 90° between two nodes (a heuristic).
  /// Returns false and keeps the previous fit when the input is rejected.
  bool Fit(std::span<const Waypoint> points);

  /// Total arc length L = Σ ∫|r'(u)| du [m]; 0 before the first fit.
  double length_m() const { return valid_ ? s_knot_[num_segments_] : 0.0; }
  /// True when the fitted path is closed (periodic).
  bool closed() const { return closed_; }
  /// Number of distinct points of the fit (a closed path counts its first point once).
  int size() const { return valid_ ? num_points_ : 0; }
  /// Number of cubic segments: size() − 1 open, size() closed.
  int segment_count() const { return valid_ ? num_segments_ : 0; }
  /// Maximum number of input points.
  int capacity() const { return capacity_; }
  /// Arc length s_i [m] at which the path passes through point i, i in
  /// [0, segment_count()] (for a closed path s_{size()} = L is the first point again).
  double knot_arc_length_m(int i) const { return s_knot_[i]; }

  /// The path at arc length s [m], clamped to [0, L] (wrapped modulo L when
  /// closed). `hint` is the caller's segment cursor (start it at 0, keep it
  /// between calls): sequential access costs O(1). Requires a valid fit.
  Sample Evaluate(double s_m, int* hint) const;

  /// Like Evaluate, but on segment `segment`'s cubic with s clamped to that
  /// segment's [s_i, s_{i+1}]: a one-sided evaluation at a knot (for tests of
  /// continuity, and for callers that know the segment).
  Sample EvaluateOnSegment(int segment, double s_m) const;

 private:
  // One cubic segment: x(t) = x0 + bx t + cx t² + dx t³ (same for y), t = u − u_i in [0, h].
  struct Segment {
    double x0, bx, cx, dx;
    double y0, by, cy, dy;
    double h;                     // chord length of the segment = Δu
    double s_piece[kPieces + 1];  // arc length from the segment start at t = k h / kPieces
    double dt_ds[kPieces + 1];    // dt/ds = 1/|r'(t)| at t = k h / kPieces
    double d2t_ds2[kPieces + 1];  // d²t/ds² = −(r'·r'')/|r'|⁴ there
    unsigned guess_ok = 0;        // bit k: piece k's Hermite guess is within kGuessTol_m
  };

  /// Bound [m] on the error of the quintic Hermite inverse s → t of a piece,
  /// checked in Fit at the piece's midpoint (where the error term ∝ σ³(1 − σ)³
  /// peaks), below which Evaluate skips the Newton refinement: 100× below the
  /// 1e-9 m target.
  static constexpr double kGuessTol_m = 1e-11;

  double Speed(const Segment& g, double t) const;
  double ArcLength(const Segment& g, double t0,
                   double t1) const;                      // ∫_{t0}^{t1} |r'| dt, Gauss–Legendre
  double ParameterAt(const Segment& g, double ds) const;  // t with s(t) = ds (Newton)
  static double HermiteGuess(const Segment& g, int k,
                             double ds);  // t(ds) on piece k, quintic Hermite
  Sample SampleAt(const Segment& g, double t) const;
  bool SolveSecondDerivatives(int n, bool closed);  // fills mx_, my_

  int capacity_ = 0;
  bool valid_ = false;
  bool closed_ = false;
  int num_points_ = 0;
  int num_segments_ = 0;
  std::vector<Segment> segments_;  // capacity segments
  std::vector<double> s_knot_;     // capacity + 1 knot arc lengths (contiguous for the search)
  // Scratch for Fit (capacity + 1 each); the new fit is built here and only
  // copied into segments_/s_knot_ when it is accepted.
  std::vector<double> px_, py_, h_, mx_, my_, sub_, diag_, sup_, cp_, z_;
  std::vector<Segment> new_segments_;
  std::vector<double> new_s_knot_;
};

}  // namespace diffctl
