#include "core/spline.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace diffctl {
namespace {

// 6-point Gauss–Legendre rule on [−1, 1]: exact for polynomials of degree 11.
constexpr double kGaussNode[6] = {-0.9324695142031520278, -0.6612093864662645137,
                                  -0.2386191860831969086, 0.2386191860831969086,
                                  0.6612093864662645137,  0.9324695142031520278};
constexpr double kGaussWeight[6] = {0.1713244923791703450, 0.3607615730481386076,
                                    0.4679139345726910474, 0.4679139345726910474,
                                    0.3607615730481386076, 0.1713244923791703450};

constexpr int kLinearSteps = 4;     // intervals stepped from the hint before a binary search
constexpr double kMinSpeed = 1e-3;  // |r'(u)| below this at a node: a cusp, rejected
constexpr int kCuspNodes = 32;      // nodes per segment of the cusp check
constexpr int kMaxNewton = 8;
constexpr double kNewtonTol_m = 1e-13;  // estimated |s(t) − s| [m] after the last Newton step

// Thomas algorithm for a tridiagonal system (sub, diag, sup) with up to three
// right-hand sides solved in place; cp is scratch of size m.
void SolveTridiagonal(int m, const double* sub, const double* diag, const double* sup, double* cp,
                      double* r0, double* r1, double* r2) {
  double inv = 1.0 / diag[0];
  cp[0] = m > 1 ? sup[0] * inv : 0.0;
  r0[0] *= inv;
  r1[0] *= inv;
  if (r2 != nullptr) r2[0] *= inv;
  for (int k = 1; k < m; ++k) {
    inv = 1.0 / (diag[k] - sub[k] * cp[k - 1]);
    cp[k] = k + 1 < m ? sup[k] * inv : 0.0;
    r0[k] = (r0[k] - sub[k] * r0[k - 1]) * inv;
    r1[k] = (r1[k] - sub[k] * r1[k - 1]) * inv;
    if (r2 != nullptr) r2[k] = (r2[k] - sub[k] * r2[k - 1]) * inv;
  }
  for (int k = m - 2; k >= 0; --k) {
    r0[k] -= cp[k] * r0[k + 1];
    r1[k] -= cp[k] * r1[k + 1];
    if (r2 != nullptr) r2[k] -= cp[k] * r2[k + 1];
  }
}

}  // namespace

int LocateInterval(const double* knots, int count, double s, int hint) {
  const int last = count - 2;  // index of the last interval
  int i = std::clamp(hint, 0, last);
  if (knots[i] <= s) {
    // Forward from the hint.
    for (int step = 0; step < kLinearSteps && i < last && knots[i + 1] <= s; ++step) ++i;
    if (i == last || s < knots[i + 1]) return i;
  } else {
    // Backward from the hint.
    for (int step = 0; step < kLinearSteps && i > 0 && knots[i] > s; ++step) --i;
    if (i == 0 || knots[i] <= s) return i;
  }
  // Big jump: binary search for the last knot ≤ s.
  const double* it = std::upper_bound(knots, knots + count, s);
  return std::clamp(static_cast<int>(it - knots) - 1, 0, last);
}

PathSpline::PathSpline(int capacity) : capacity_(capacity) {
  if (capacity < 2) throw std::invalid_argument("PathSpline: capacity must be at least 2 points");
  const auto n = static_cast<size_t>(capacity) + 1;
  segments_.resize(n);
  new_segments_.resize(n);
  s_knot_.assign(n, 0.0);
  new_s_knot_.assign(n, 0.0);
  for (auto* v : {&px_, &py_, &h_, &mx_, &my_, &sub_, &diag_, &sup_, &cp_, &z_}) v->assign(n, 0.0);
}

bool PathSpline::SolveSecondDerivatives(int n, bool closed) {
  // MATH: natural/periodic cubic spline in u, second derivatives M_i at the
  // knots from h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6(Δ_i − Δ_{i−1}),
  // Δ_i = (p_{i+1} − p_i)/h_i. n = number of distinct points.
  if (!closed) {
    // Unknowns M_1 … M_{n−2}; M_0 = M_{n−1} = 0 (natural ends).
    mx_[0] = my_[0] = mx_[n - 1] = my_[n - 1] = 0.0;
    const int m = n - 2;
    if (m <= 0) return true;
    for (int r = 0; r < m; ++r) {
      const int i = r + 1;  // knot
      sub_[r] = h_[i - 1];
      diag_[r] = 2.0 * (h_[i - 1] + h_[i]);
      sup_[r] = h_[i];
      mx_[i] = 6.0 * ((px_[i + 1] - px_[i]) / h_[i] - (px_[i] - px_[i - 1]) / h_[i - 1]);
      my_[i] = 6.0 * ((py_[i + 1] - py_[i]) / h_[i] - (py_[i] - py_[i - 1]) / h_[i - 1]);
    }
    SolveTridiagonal(m, sub_.data(), diag_.data(), sup_.data(), cp_.data(), mx_.data() + 1,
                     my_.data() + 1, nullptr);
    return true;
  }
  // Periodic: unknowns M_0 … M_{n−1}, indices mod n; h_{n−1} closes the loop
  // (px_[n] = px_[0]). Cyclic tridiagonal, solved by Sherman–Morrison:
  // A = T + u vᵀ with u = (γ, 0, …, 0, α), v = (1, 0, …, 0, β/γ).
  const double alpha = h_[n - 1];  // A[n−1][0]
  const double beta = h_[n - 1];   // A[0][n−1]
  for (int i = 0; i < n; ++i) {
    const int prev = i == 0 ? n - 1 : i - 1;
    const double px_prev = i == 0 ? px_[n - 1] : px_[i - 1];
    const double py_prev = i == 0 ? py_[n - 1] : py_[i - 1];
    sub_[i] = h_[prev];
    diag_[i] = 2.0 * (h_[prev] + h_[i]);
    sup_[i] = h_[i];
    mx_[i] = 6.0 * ((px_[i + 1] - px_[i]) / h_[i] - (px_[i] - px_prev) / h_[prev]);
    my_[i] = 6.0 * ((py_[i + 1] - py_[i]) / h_[i] - (py_[i] - py_prev) / h_[prev]);
    z_[i] = 0.0;
  }
  const double gamma = -diag_[0];
  diag_[0] -= gamma;
  diag_[n - 1] -= alpha * beta / gamma;
  z_[0] = gamma;
  z_[n - 1] = alpha;
  SolveTridiagonal(n, sub_.data(), diag_.data(), sup_.data(), cp_.data(), mx_.data(), my_.data(),
                   z_.data());
  const double denom = 1.0 + z_[0] + beta * z_[n - 1] / gamma;
  if (!(std::abs(denom) > 0.0)) return false;
  const double fx = (mx_[0] + beta * mx_[n - 1] / gamma) / denom;
  const double fy = (my_[0] + beta * my_[n - 1] / gamma) / denom;
  for (int i = 0; i < n; ++i) {
    mx_[i] -= fx * z_[i];
    my_[i] -= fy * z_[i];
  }
  mx_[n] = mx_[0];
  my_[n] = my_[0];
  return true;
}

bool PathSpline::Fit(std::span<const Waypoint> points) {
  int n = static_cast<int>(points.size());
  if (n < 2 || n > capacity_) return false;
  for (const Waypoint& p : points) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) return false;
  }
  // Closed when the last point repeats the first; that point is counted once.
  const bool closed = std::hypot(points[n - 1].x_m - points[0].x_m,
                                 points[n - 1].y_m - points[0].y_m) <= kCoincident_m;
  if (closed) --n;
  if (closed && n < 3) return false;
  for (int i = 0; i < n; ++i) {
    px_[i] = points[i].x_m;
    py_[i] = points[i].y_m;
  }
  if (closed) {
    px_[n] = px_[0];
    py_[n] = py_[0];
  }
  // Chord lengths h_i = |p_{i+1} − p_i|, all > 1e-9 m.
  const int segments = closed ? n : n - 1;
  for (int i = 0; i < segments; ++i) {
    h_[i] = std::hypot(px_[i + 1] - px_[i], py_[i + 1] - py_[i]);
    if (!(h_[i] > kCoincident_m)) return false;
  }
  if (!SolveSecondDerivatives(n, closed)) return false;

  // Cubic coefficients on each segment: c = M_i/2, d = (M_{i+1} − M_i)/(6h),
  // b = Δ_i − h(2M_i + M_{i+1})/6; then the arc-length table.
  new_s_knot_[0] = 0.0;
  for (int i = 0; i < segments; ++i) {
    Segment& g = new_segments_[i];
    const double h = h_[i];
    g.h = h;
    g.x0 = px_[i];
    g.y0 = py_[i];
    g.cx = 0.5 * mx_[i];
    g.cy = 0.5 * my_[i];
    g.dx = (mx_[i + 1] - mx_[i]) / (6.0 * h);
    g.dy = (my_[i + 1] - my_[i]) / (6.0 * h);
    g.bx = (px_[i + 1] - px_[i]) / h - h * (2.0 * mx_[i] + mx_[i + 1]) / 6.0;
    g.by = (py_[i + 1] - py_[i]) / h - h * (2.0 * my_[i] + my_[i + 1]) / 6.0;
    // Cusp check: r'(t) must neither (nearly) vanish nor reverse between nodes.
    double prev_dx = g.bx, prev_dy = g.by;
    for (int k = 1; k <= kCuspNodes; ++k) {
      const double t = h * k / kCuspNodes;
      const double dx = g.bx + t * (2.0 * g.cx + 3.0 * g.dx * t);
      const double dy = g.by + t * (2.0 * g.cy + 3.0 * g.dy * t);
      if (!(dx * dx + dy * dy >= kMinSpeed * kMinSpeed) || !(dx * prev_dx + dy * prev_dy > 0.0)) {
        return false;
      }
      prev_dx = dx;
      prev_dy = dy;
    }
    g.s_piece[0] = 0.0;
    for (int k = 0; k <= kPieces; ++k) {
      const double t = h * k / kPieces;
      const double x1 = g.bx + t * (2.0 * g.cx + 3.0 * g.dx * t);
      const double y1 = g.by + t * (2.0 * g.cy + 3.0 * g.dy * t);
      const double x2 = 2.0 * g.cx + 6.0 * g.dx * t;
      const double y2 = 2.0 * g.cy + 6.0 * g.dy * t;
      const double speed = std::sqrt(x1 * x1 + y1 * y1);
      if (!(speed >= kMinSpeed)) return false;  // cusp (or NaN)
      g.dt_ds[k] = 1.0 / speed;
      g.d2t_ds2[k] = -(x1 * x2 + y1 * y2) / (speed * speed * speed * speed);
      if (k > 0) g.s_piece[k] = g.s_piece[k - 1] + ArcLength(g, h * (k - 1) / kPieces, t);
    }
    // Pieces whose Hermite inverse is accurate enough need no Newton step.
    g.guess_ok = 0;
    for (int k = 0; k < kPieces; ++k) {
      const double s_mid = 0.5 * (g.s_piece[k] + g.s_piece[k + 1]);
      const double t_mid = HermiteGuess(g, k, s_mid);
      const double error = g.s_piece[k] + ArcLength(g, h * k / kPieces, t_mid) - s_mid;
      if (std::abs(error) < kGuessTol_m) g.guess_ok |= 1u << k;
    }
    new_s_knot_[i + 1] = new_s_knot_[i] + g.s_piece[kPieces];
  }
  // Accept: swap the new fit in (no allocation: vectors keep their buffers).
  std::swap(segments_, new_segments_);
  std::swap(s_knot_, new_s_knot_);
  closed_ = closed;
  num_points_ = n;
  num_segments_ = segments;
  valid_ = true;
  return true;
}

double PathSpline::Speed(const Segment& g, double t) const {
  const double dx = g.bx + t * (2.0 * g.cx + 3.0 * g.dx * t);
  const double dy = g.by + t * (2.0 * g.cy + 3.0 * g.dy * t);
  return std::sqrt(dx * dx + dy * dy);
}

double PathSpline::ArcLength(const Segment& g, double t0, double t1) const {
  // ∫_{t0}^{t1} |r'(t)| dt ≈ (t1 − t0)/2 Σ w_k |r'(t_mid + (t1 − t0)/2 ξ_k)|.
  const double half = 0.5 * (t1 - t0);
  const double mid = 0.5 * (t0 + t1);
  double sum = 0.0;
  for (int k = 0; k < 6; ++k) sum += kGaussWeight[k] * Speed(g, mid + half * kGaussNode[k]);
  return half * sum;
}

double PathSpline::HermiteGuess(const Segment& g, int k, double ds) {
  // Quintic Hermite of the inverse t(s) between the piece ends from t, dt/ds
  // and d²t/ds² there; σ = (s − s_a)/w.
  const double ta = g.h * k / kPieces;  // the table's nodes, as in Fit
  const double tb = g.h * (k + 1) / kPieces;
  const double sa = g.s_piece[k];
  const double w = g.s_piece[k + 1] - sa;
  const double x = std::clamp((ds - sa) / w, 0.0, 1.0);
  const double x2 = x * x, x3 = x2 * x;
  const double h5 = x3 * (10.0 + x * (-15.0 + 6.0 * x));  // p1 weight; p0 weight = 1 − h5
  const double h1 = x + x3 * (-6.0 + x * (8.0 - 3.0 * x));
  const double h2 = 0.5 * x2 * (1.0 + x * (-3.0 + x * (3.0 - x)));
  const double h3 = 0.5 * x3 * (1.0 + x * (-2.0 + x));
  const double h4 = x3 * (-4.0 + x * (7.0 - 3.0 * x));
  const double t = ta + h5 * (tb - ta) + w * (h1 * g.dt_ds[k] + h4 * g.dt_ds[k + 1]) +
                   w * w * (h2 * g.d2t_ds2[k] + h3 * g.d2t_ds2[k + 1]);
  return std::clamp(t, ta, tb);
}

double PathSpline::ParameterAt(const Segment& g, double ds) const {
  // Sub-piece k with s_piece[k] ≤ ds < s_piece[k+1].
  int k = 0;
  while (k + 1 < kPieces && g.s_piece[k + 1] <= ds) ++k;
  double t = HermiteGuess(g, k, ds);
  if ((g.guess_ok >> k) & 1u) return t;  // verified in Fit: error < kGuessTol_m
  const double ta = g.h * k / kPieces;
  const double tb = g.h * (k + 1) / kPieces;
  const double sa = g.s_piece[k];
  // Newton on f(t) = s_a + ∫_{t_a}^{t} |r'| − ds, f' = |r'(t)| > 0.
  // Newton's error after a step is e⁺ ≈ |f''|/(2f'²)·f² with f'' = r'·r''/|r'|: stop
  // after the step once that estimate is below kNewtonTol_m.
  for (int it = 0; it < kMaxNewton; ++it) {
    const double f = sa + ArcLength(g, ta, t) - ds;
    const double x1 = g.bx + t * (2.0 * g.cx + 3.0 * g.dx * t);
    const double y1 = g.by + t * (2.0 * g.cy + 3.0 * g.dy * t);
    const double x2 = 2.0 * g.cx + 6.0 * g.dx * t;
    const double y2 = 2.0 * g.cy + 6.0 * g.dy * t;
    const double v2 = x1 * x1 + y1 * y1;
    const double v = std::sqrt(v2);
    t = std::clamp(t - f / v, ta, tb);
    if (std::abs(x1 * x2 + y1 * y2) * f * f < 2.0 * kNewtonTol_m * v2 * v) break;
  }
  return t;
}

PathSpline::Sample PathSpline::SampleAt(const Segment& g, double t) const {
  const double x = g.x0 + t * (g.bx + t * (g.cx + t * g.dx));
  const double y = g.y0 + t * (g.by + t * (g.cy + t * g.dy));
  const double x1 = g.bx + t * (2.0 * g.cx + 3.0 * g.dx * t);
  const double y1 = g.by + t * (2.0 * g.cy + 3.0 * g.dy * t);
  const double x2 = 2.0 * g.cx + 6.0 * g.dx * t;
  const double y2 = 2.0 * g.cy + 6.0 * g.dy * t;
  const double x3 = 6.0 * g.dx;
  const double y3 = 6.0 * g.dy;
  const double v2 = x1 * x1 + y1 * y1;
  const double v = std::sqrt(v2);
  const double inv_v3 = 1.0 / (v2 * v);
  const double cross = x1 * y2 - y1 * x2;
  const double curvature = cross * inv_v3;  // κ = (x'y'' − y'x'')/|r'|³
  // dκ/du = (x'y''' − y'x''')/|r'|³ − 3 (x'y'' − y'x'')(x'x'' + y'y'')/|r'|⁵; dκ/ds = (dκ/du)/|r'|.
  const double dcurv_du = (x1 * y3 - y1 * x3) * inv_v3 - 3.0 * curvature * (x1 * x2 + y1 * y2) / v2;
  return {{x, y, WrapAngle(std::atan2(y1, x1))}, curvature, dcurv_du / v};
}

PathSpline::Sample PathSpline::Evaluate(double s_m, int* hint) const {
  if (!valid_) return {};
  const double length = s_knot_[num_segments_];
  double s = std::isfinite(s_m) ? s_m : 0.0;
  if (closed_) {
    s = std::fmod(s, length);
    if (s < 0.0) s += length;
  } else {
    s = std::clamp(s, 0.0, length);
  }
  const int i = LocateInterval(s_knot_.data(), num_segments_ + 1, s, hint != nullptr ? *hint : 0);
  if (hint != nullptr) *hint = i;
  const Segment& g = segments_[i];
  const double ds = std::clamp(s - s_knot_[i], 0.0, g.s_piece[kPieces]);
  return SampleAt(g, ParameterAt(g, ds));
}

PathSpline::Sample PathSpline::EvaluateOnSegment(int segment, double s_m) const {
  if (!valid_) return {};
  const int i = std::clamp(segment, 0, num_segments_ - 1);
  const Segment& g = segments_[i];
  const double ds = std::clamp(s_m - s_knot_[i], 0.0, g.s_piece[kPieces]);
  return SampleAt(g, ParameterAt(g, ds));
}

}  // namespace diffctl
