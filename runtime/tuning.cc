#include "runtime/tuning.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "core/gain_design.h"
#include "core/types.h"

namespace diffctl {
namespace {

constexpr double kSettleY_m = 0.005, kSettleH_rad = 0.05;

class StepSink : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2&, double cross_track_m) override {
    ++m.cycles;
    if (std::isfinite(cross_track_m)) {
      xt2 += cross_track_m * cross_track_m;
      ++xt_n;
    }
    if (!r.reference.track) return;
    // The robot's offset and heading in the reference's frame.
    const Pose2& ref = r.reference.pose;
    const double dx = r.estimate.x - ref.x, dy = r.estimate.y - ref.y;
    const double y = -std::sin(ref.h) * dx + std::cos(ref.h) * dy;
    const double h = WrapAngle(r.estimate.h - ref.h);
    if (!m.tracked) {
      m.tracked = true;
      m.y0_m = y;
      m.h0_rad = h;
      sign0 = y > 0.0 ? 1.0 : (y < 0.0 ? -1.0 : (h > 0.0 ? 1.0 : -1.0));
      t0 = r.t_s;  // the step starts here
    }
    m.speed_mps = std::max(m.speed_mps, std::abs(r.reference.twist.v));
    if (std::abs(y) > kSettleY_m || std::abs(h) > kSettleH_rad) m.settle_s = r.t_s - t0;
    m.overshoot_m = std::max(m.overshoot_m, -sign0 * y);
    m.peak_turn_radps = std::max(m.peak_turn_radps, std::abs(r.desired.w - r.reference.twist.w));
    ey2 += y * y;
    ++ey_n;
  }

  MeasuredStep m;
  double sign0 = 1.0, xt2 = 0.0, ey2 = 0.0, t0 = 0.0;
  std::int64_t xt_n = 0, ey_n = 0;
};

}  // namespace

MeasuredStep MeasureScenario(const Scenario& scenario) {
  StepSink sink;
  const RunSummary s = RunLockstep(scenario, &sink);
  MeasuredStep m = sink.m;
  m.rms_cross_track_m =
      sink.xt_n > 0 ? std::sqrt(sink.xt2 / static_cast<double>(sink.xt_n)) : NAN;
  m.rms_lateral_m = sink.ey_n > 0 ? std::sqrt(sink.ey2 / static_cast<double>(sink.ey_n)) : 0.0;
  m.saturated_cycles = s.saturated_cycles;
  // The ideal unicycle takes (v_d, ω_d): its duties drive nothing.
  m.duty_saturated_cycles = scenario.plant.model == PlantModel::kDynamic ? s.duty_saturated_cycles : 0;
  m.aborts = s.aborts;
  m.nonfinite_warnings = s.nonfinite_warnings;
  return m;
}

GainSearchResult SearchGains(const Scenario& scenario, const GainSearchOptions& options) {
  GainSearchResult result;
  const GainContext context = GainContextOf(scenario);
  Params base = scenario.params;
  base.controller.gains = GainMode::kBandwidth;
  const GainDesign design = DesignGains(base, context);
  result.auto_omega_n = design.schedule.omega_n;
  result.auto_zeta = design.schedule.zeta;
  const int seeds = std::max(1, options.seeds);

  // Runs a list of (ω_n, ζ) on all threads; appends to result.ranked.
  int done = 0, total = 0;
  std::mutex progress_mutex;
  auto evaluate = [&](const std::vector<std::pair<double, double>>& points) {
    std::vector<GainCandidate> out(points.size());
    const int jobs = static_cast<int>(points.size()) * seeds;
    std::vector<double> cost(static_cast<std::size_t>(jobs)), rms(cost.size()), sat(cost.size());
    std::atomic<int> next{0};
    auto work = [&] {
      for (int j = next++; j < jobs; j = next++) {
        const auto& [w, z] = points[static_cast<std::size_t>(j / seeds)];
        Scenario s = scenario;
        s.seed = scenario.seed + static_cast<std::uint64_t>(j % seeds);
        s.params.controller.gains = GainMode::kBandwidth;
        s.params.controller.bandwidth = w;
        s.params.controller.damping = z;
        const MeasuredStep m = MeasureScenario(s);
        const double r = std::isfinite(m.rms_cross_track_m) ? m.rms_cross_track_m : m.rms_lateral_m;
        const double f =
            m.cycles > 0 ? static_cast<double>(m.saturated_cycles + m.duty_saturated_cycles) /
                               static_cast<double>(m.cycles)
                         : 1.0;
        const bool unsafe = m.aborts > 0 || m.nonfinite_warnings > 0 || !std::isfinite(r);
        cost[static_cast<std::size_t>(j)] =
            unsafe ? std::numeric_limits<double>::infinity() : r * (1.0 + 5.0 * f);
        rms[static_cast<std::size_t>(j)] = r;
        sat[static_cast<std::size_t>(j)] = f;
        if (options.progress) {
          std::lock_guard lock(progress_mutex);
          options.progress(++done, total);
        }
      }
    };
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    const unsigned n = std::min<unsigned>(options.threads > 0 ? static_cast<unsigned>(options.threads) : hw,
                                          static_cast<unsigned>(jobs));
    std::vector<std::thread> threads;
    for (unsigned i = 0; i < n; ++i) threads.emplace_back(work);
    for (std::thread& t : threads) t.join();
    for (std::size_t i = 0; i < points.size(); ++i) {
      GainCandidate& c = out[i];
      c.omega_n = points[i].first;
      c.zeta = points[i].second;
      for (int k = 0; k < seeds; ++k) {
        const std::size_t j = i * static_cast<std::size_t>(seeds) + static_cast<std::size_t>(k);
        c.cost += cost[j] / seeds;
        c.rms_m += rms[j] / seeds;
        c.saturated_fraction += sat[j] / seeds;
      }
      result.ranked.push_back(c);
    }
  };

  const double w0 = result.auto_omega_n;
  const std::vector<double> zetas{kSearchZetaLo, 0.8, 0.9, 1.0, 1.1, 1.25, kSearchZetaHi};
  std::vector<std::pair<double, double>> coarse;
  for (int i = 0; i < 9; ++i) {
    for (double z : zetas) coarse.emplace_back(w0 * (kSearchOmegaLo + 0.125 * i), z);
  }
  total = static_cast<int>(coarse.size() + 8) * seeds;
  evaluate(coarse);
  const auto best = *std::min_element(
      result.ranked.begin(), result.ranked.end(),
      [](const GainCandidate& a, const GainCandidate& b) { return a.cost < b.cost; });
  // The refinement stays on the grid: a best on its edge is refined along the
  // edge, and a point clamped onto one already run is not run again.
  std::vector<std::pair<double, double>> fine;
  for (int dw = -1; dw <= 1; ++dw) {
    for (int dz = -1; dz <= 1; ++dz) {
      const std::pair<double, double> point{
          std::clamp(best.omega_n + 0.0625 * w0 * dw, kSearchOmegaLo * w0, kSearchOmegaHi * w0),
          std::clamp(best.zeta + 0.05 * dz, kSearchZetaLo, kSearchZetaHi)};
      const auto same = [&](const auto& c) {
        return c.first == point.first && c.second == point.second;
      };
      const bool run = std::any_of(coarse.begin(), coarse.end(), same) ||
                       std::any_of(fine.begin(), fine.end(), same);
      if (!run) fine.push_back(point);
    }
  }
  total = static_cast<int>(coarse.size() + fine.size()) * seeds;
  if (!fine.empty()) evaluate(fine);
  std::stable_sort(result.ranked.begin(), result.ranked.end(),
                   [](const GainCandidate& a, const GainCandidate& b) { return a.cost < b.cost; });
  return result;
}

}  // namespace diffctl
