// What `diffctl tune` measures: the step response of a scenario run in
// lockstep, and a bounded search over bandwidth and damping (docs/tuning.md).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "config/scenario.h"
#include "runtime/lockstep.h"

namespace diffctl {

/// The response of a run, from the pose the controller used, in the
/// reference's frame, and the true cross-track. The step is the offset at the
/// first tracked cycle.
struct MeasuredStep {
  bool tracked = false;   // some cycle tracked a reference
  double speed_mps = 0;   // the largest |v_r| of the run
  double y0_m = 0;        // the robot's offset from the reference at the start, left +
  double h0_rad = 0;      // and its heading relative to the reference's
  double settle_s = 0;    // last time |offset| > 5 mm or |heading| > 0.05 rad, from the first tracked cycle
  double overshoot_m = 0; // largest excursion past the reference, opposite to y0
  double peak_turn_radps = 0;      // largest |ω_d − ω_r|
  double rms_cross_track_m = 0;    // of the true pose to the path (NaN when none)
  double rms_lateral_m = 0;        // of the offset
  std::int64_t cycles = 0;
  std::int64_t saturated_cycles = 0;       // velocity clamp or wheel-speed saturation
  std::int64_t duty_saturated_cycles = 0;  // the duty clamp (dynamic plant; 0 on the ideal one)
  std::int64_t aborts = 0, nonfinite_warnings = 0;
};

/// Runs `scenario` once and measures it.
MeasuredStep MeasureScenario(const Scenario& scenario);

/// One point of the search.
struct GainCandidate {
  double omega_n = 0;  // [rad/s]
  double zeta = 0;
  double cost = 0;     // mean over seeds of rms·(1 + 5·saturated fraction); inf when unsafe
  double rms_m = 0;    // mean RMS cross-track (RMS e_y when the run has no path)
  double saturated_fraction = 0;  // mean share of cycles with a clamp or duty saturation
};

struct GainSearchOptions {
  int seeds = 1;      // consecutive seeds from the scenario's
  int threads = 0;    // 0: all cores
  std::function<void(int done, int total)> progress;  // called from worker threads, serialised
};

struct GainSearchResult {
  double auto_omega_n = 0;  // the design's ω_n and ζ for this scenario (the grid's centre)
  double auto_zeta = 0;
  std::vector<GainCandidate> ranked;  // every candidate, best first
};

/// The search's grid: ω_n over [kSearchOmegaLo, kSearchOmegaHi] × the design's ω_n,
/// ζ over [kSearchZetaLo, kSearchZetaHi]. Every candidate lies inside it.
inline constexpr double kSearchOmegaLo = 0.5, kSearchOmegaHi = 1.5;
inline constexpr double kSearchZetaLo = 0.7, kSearchZetaHi = 1.4;

/// Bounded search: ω_n over [0.5, 1.5] × the design's ω_n (9 values) and
/// ζ over {0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.4}, then a 3 × 3 refinement
/// around the best at half the spacing, clamped to the grid (points clamped
/// onto one already run are left out, so up to 8 more); each candidate is the
/// scenario with controller.gains: bandwidth and that ω_n, ζ (K_x as
/// configured or auto), run for every seed. A run that aborts or faults costs +inf.
GainSearchResult SearchGains(const Scenario& scenario, const GainSearchOptions& options);

}  // namespace diffctl
