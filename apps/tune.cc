#include "apps/tune.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apps/progress.h"
#include "config/scenario.h"
#include "core/gain_design.h"
#include "runtime/lockstep.h"
#include "runtime/tuning.h"

namespace diffctl {
namespace {

std::string Ms(double seconds) { return fmt::format("{:.3f} s", seconds); }
std::string Mm(double metres) { return fmt::format("{:.3f} mm", 1e3 * metres); }

void PrintPrediction(const StepPrediction& p, const char* title) {
  fmt::print("{}: {:.3g} m/s from {} off the line, heading {:+.3g} rad\n", title, p.speed_mps,
             Mm(p.y0_m), p.h0_rad);
  fmt::print("  linear model (no limits):      settles in {}, overshoot {}, peak |ω_c − ω_r| "
             "{:.3g} rad/s (turn-rate margin {:.2f}{})\n",
             Ms(p.settle_s), Mm(p.overshoot_m), p.peak_turn_radps, p.turn_margin,
             p.turn_margin < 1.0 ? ": the step saturates the turn rate at first" : "");
  fmt::print("  ideal plant at T_c with limits: settles in {}, overshoot {}, RMS lateral {} over "
             "{:.3g} s, {} clamped cycles\n",
             Ms(p.sampled_settle_s), Mm(p.sampled_overshoot_m), Mm(p.sampled_rms_y_m),
             p.duration_s, p.sampled_saturated_cycles);
}

// The grid of --search around the design's ω_n: SearchGains's coarse grid
// (runtime/tuning.h); its refinement steps half a spacing further, and what
// falls outside is left out, so that the answer is inside what was printed.
struct SearchGrid {
  static constexpr double kOmegaLo = 0.5, kOmegaHi = 1.5;  // × the design's ω_n
  static constexpr double kZetaLo = 0.7, kZetaHi = 1.4;
  double omega_design = 0;  // [rad/s]
  double omega_lo() const { return kOmegaLo * omega_design; }
  double omega_hi() const { return kOmegaHi * omega_design; }
  bool Contains(const GainCandidate& c) const {
    constexpr double kSlack = 1e-9;  // the grid's own points, computed by multiplication
    return c.omega_n >= omega_lo() * (1 - kSlack) && c.omega_n <= omega_hi() * (1 + kSlack) &&
           c.zeta >= kZetaLo - kSlack && c.zeta <= kZetaHi + kSlack;
  }
};

// The design the search starts from: the scenario's robot under bandwidth
// gains, with every bound on ω_n.
GainDesign BandwidthDesignOf(const Scenario& scenario) {
  Params p = scenario.params;
  p.controller.gains = GainMode::kBandwidth;
  return DesignGains(p, GainContextOf(scenario));
}

// The search measures one scenario; the design's bounds hold for any path,
// speed and disturbance. A best ω_n above the smallest bound is said so.
void PrintAboveBound(const GainCandidate& best, const GainDesign& design) {
  if (design.bounds.empty()) return;
  const auto binding = std::min_element(
      design.bounds.begin(), design.bounds.end(),
      [](const BandwidthBound& a, const BandwidthBound& b) { return a.omega_n < b.omega_n; });
  if (best.omega_n <= binding->omega_n * (1 + 1e-9)) return;
  fmt::print("\nnote: the best ω_n = {:.4g} rad/s is above the design's binding bound, ω_n ≤ "
             "{:.4g} rad/s ({}: {}).\n"
             "  It did better on this scenario, which does not reach what the bound guards "
             "against; the bound holds for any path, speed and disturbance. Keep ω_n at or below "
             "{:.4g} rad/s unless the scenario is the robot's whole job.\n",
             best.omega_n, binding->omega_n, binding->name, binding->why, binding->omega_n);
}

}  // namespace

int RunTune(const TuneOptions& o) {
  if (o.search && o.scenario_path.empty()) {
    throw std::runtime_error("--search needs --scenario FILE (the search runs it)");
  }
  Scenario scenario;
  Params params;
  GainContext context;  // a real robot: MRAC inner loop, a camera
  std::string what = "built-in defaults";
  if (!o.scenario_path.empty() && !o.config_path.empty()) {
    throw std::runtime_error("give --config or --scenario, not both (a scenario names its config)");
  }
  if (!o.overrides.empty() && o.scenario_path.empty()) {
    throw std::runtime_error("--set applies to --scenario's file; give --scenario FILE");
  }
  if (!o.scenario_path.empty()) {
    scenario = LoadScenarioFile(o.scenario_path, o.overrides);
    params = scenario.params;
    context = GainContextOf(scenario);
    what = o.scenario_path + (scenario.config_path.empty() ? "" : " (config " + scenario.config_path + ")");
  } else if (!o.config_path.empty()) {
    params = LoadConfigFile(o.config_path);
    what = o.config_path;
  }
  const GainDesign design = DesignGains(params, context);
  fmt::print("gain design for {}: {} plant, {} pose\n", what,
             context.ideal_actuation ? "ideal (kinematic)" : "dynamic (MRAC inner loop)",
             context.noisy_pose ? "camera (noisy)" : "noise-free");
  for (const std::string& line : DescribeDesign(design)) fmt::print("{}\n", line);
  fmt::print("\n");

  // The standard step: 10 cm beside the line, heading 0.3 rad further away.
  PrintPrediction(PredictStep(params, design, params.planner.speed_mps, 0.1, 0.3, 20.0),
                  "predicted step");
  if (o.scenario_path.empty()) return 0;

  if (!o.search) {
    const MeasuredStep m = MeasureScenario(scenario);
    if (!m.tracked) {
      fmt::print("\n{}: no reference was tracked; nothing to compare\n", o.scenario_path);
      return 0;
    }
    const StepPrediction p = PredictStep(params, design, m.speed_mps, m.y0_m, m.h0_rad,
                                         scenario.duration_s);
    fmt::print("\n");
    PrintPrediction(p, "predicted for this scenario's start");
    fmt::print("measured in lockstep ({} cycles):\n", m.cycles);
    fmt::print("  settles in {} (predicted {} ideal, {} linear), overshoot {} (predicted {})\n",
               Ms(m.settle_s), Ms(p.sampled_settle_s), Ms(p.settle_s), Mm(m.overshoot_m),
               Mm(p.sampled_overshoot_m));
    fmt::print("  RMS lateral error {} (predicted {}), RMS cross-track {}\n", Mm(m.rms_lateral_m),
               Mm(p.sampled_rms_y_m),
               std::isfinite(m.rms_cross_track_m) ? Mm(m.rms_cross_track_m) : "—");
    fmt::print("  peak |ω_d − ω_r| {:.3g} rad/s; {} clamped cycles, {} duty-saturated cycles\n",
               m.peak_turn_radps, m.saturated_cycles, m.duty_saturated_cycles);
    return 0;
  }

  GainSearchOptions so;
  so.seeds = o.seeds;
  ProgressBar bar(ProgressMode::kAuto, ProgressUnit::kRuns);  // a terminal, a search over 0.3 s
  so.progress = [&bar](int done, int total) { bar.Update(done, total); };
  fmt::print("searching bandwidth ω_n and damping ζ on {}, {} seed(s) a candidate:\n",
             o.scenario_path, so.seeds);
  GainSearchResult r = SearchGains(scenario, so);
  bar.Finish();
  // The grid is centred on the design's ω_n for bandwidth gains (SearchGains's
  // auto_omega_n): what is printed is what is ranked.
  const SearchGrid grid{r.auto_omega_n};
  fmt::print("  grid: ω_n in [{:.4g}, {:.4g}] rad/s ({} to {} × the design's {:.4g} rad/s), ζ in "
             "[{:.3g}, {:.3g}]\n",
             grid.omega_lo(), grid.omega_hi(), SearchGrid::kOmegaLo, SearchGrid::kOmegaHi,
             r.auto_omega_n, SearchGrid::kZetaLo, SearchGrid::kZetaHi);
  std::erase_if(r.ranked, [&](const GainCandidate& c) { return !grid.Contains(c); });
  if (r.ranked.empty()) {
    fmt::print("no candidate inside the grid\n");
    return 1;
  }
  fmt::print("  {:>8}  {:>5}  {:>12}  {:>9}  {:>10}\n", "ω_n", "ζ", "RMS", "saturated", "cost");
  const std::size_t shown = std::min<std::size_t>(8, r.ranked.size());
  for (std::size_t i = 0; i < shown; ++i) {
    const GainCandidate& c = r.ranked[i];
    fmt::print("  {:8.3f}  {:5.2f}  {:>12}  {:8.1f}%  {:10.4g}{}\n", c.omega_n, c.zeta, Mm(c.rms_m),
               100.0 * c.saturated_fraction, c.cost, i == 0 ? "  <- best" : "");
  }
  for (const GainCandidate& c : r.ranked) {
    if (std::abs(c.omega_n - r.auto_omega_n) < 1e-9 && std::abs(c.zeta - r.auto_zeta) < 1e-9) {
      fmt::print("  auto ({:.3f}, {:.2f}): RMS {}, saturated {:.1f}%, cost {:.4g}\n", c.omega_n,
                 c.zeta, Mm(c.rms_m), 100.0 * c.saturated_fraction, c.cost);
    }
  }
  const GainCandidate& best = r.ranked.front();
  if (!std::isfinite(best.cost)) {
    fmt::print("no candidate ran safely (every run aborted or faulted)\n");
    return 1;
  }
  PrintAboveBound(best, BandwidthDesignOf(scenario));
  fmt::print("\npaste into the config (or the scenario):\ncontroller:\n  gains: bandwidth\n"
             "  bandwidth: {:.4g}\n  damping: {:.3g}\n",
             best.omega_n, best.zeta);
  return 0;
}

}  // namespace diffctl
