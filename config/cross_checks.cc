// Checks on the merged values of a load, after every key is read: the
// checks across keys (docs/config.md), what this version cannot run yet, and
// the warnings of keys that do nothing.
#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "config/endpoint.h"
#include "config/loader_impl.h"
#include "core/ekf.h"

namespace diffctl::loader_internal {
namespace {

double Number(const LoadState& st, std::string_view path) {
  return FindKey(path)->read(st.scenario).numbers.at(0);
}

// Fails at the newest origin of the keys (the one most likely just edited).
[[noreturn]] void FailCross(const LoadState& st, std::vector<std::string_view> keys,
                            std::string_view what, std::string_view got, std::string_view allowed) {
  const Origin* newest = nullptr;
  std::string_view blamed = keys.front();
  for (std::string_view key : keys) {
    const auto it = st.set_keys.find(key);
    if (it != st.set_keys.end() && (newest == nullptr || it->second.order > newest->order)) {
      newest = &it->second;
      blamed = key;
    }
  }
  Fail(newest ? std::string_view(newest->file) : std::string_view(st.file),
       newest ? newest->line : 1, blamed, what, got, allowed);
}

std::string Pair(const LoadState& st, std::string_view a, std::string_view b) {
  return std::string(a) + " = " + FormatNumber(Number(st, a)) + ", " + std::string(b) + " = " +
         FormatNumber(Number(st, b));
}

void CheckLess(const LoadState& st, std::string_view lo, std::string_view hi,
               std::string_view unit) {
  if (Number(st, lo) < Number(st, hi)) return;
  FailCross(st, {lo, hi}, std::string(lo) + " must be less than " + std::string(hi),
            Pair(st, lo, hi),
            std::string(lo) + " < " + std::string(hi) + " [" + std::string(unit) + "]");
}

// The lockstep runner steps physics on an integer grid: period × rate ∈ ℕ.
void CheckWholeSteps(const LoadState& st, std::string_view period) {
  constexpr std::string_view kRate = "runtime.physics_rate";
  const double steps = Number(st, period) * Number(st, kRate);
  const double rounded = std::round(steps);
  if (rounded >= 1.0 && std::abs(steps - rounded) <= 1e-6) return;
  FailCross(st, {period, kRate}, std::string(period) + " is not a whole number of physics steps",
            Pair(st, period, kRate) + ", " + FormatNumber(steps) + " steps",
            std::string(period) + " × " + std::string(kRate) + " an integer >= 1, within 1e-6");
}

// The EKF's history ring, ceil(history_s / period) + 2 entries, is bounded:
// the replay of a late fix costs one prediction an entry. Computed as the Ekf
// constructor does, so a config it would refuse never loads.
void CheckHistoryRing(const LoadState& st) {
  constexpr std::string_view kHistory = "ekf.history_s";
  constexpr std::string_view kPeriod = "controller.period";
  const double entries = std::ceil(Number(st, kHistory) / Number(st, kPeriod)) + 2.0;
  if (entries <= Ekf::kMaxHistoryEntries) return;
  const std::string limit = std::to_string(Ekf::kMaxHistoryEntries);
  FailCross(st, {kHistory, kPeriod},
            "ekf.history_s / controller.period gives a history ring over " + limit + " entries",
            Pair(st, kHistory, kPeriod) + ", " + FormatNumber(entries) + " entries",
            "ceil(ekf.history_s / controller.period) + 2 <= " + limit + " entries");
}

// The network pose sources' addresses parse (a multicast group is allowed:
// it is joined on a real field; tests and the defaults of udp use loopback).
void CheckPoseSource(const LoadState& st) {
  const PoseSourceParams& p = st.scenario.params.pose_source;
  const bool network = p.type == PoseSourceType::kSslVision || p.type == PoseSourceType::kUdp;
  if (!network) return;
  Endpoint e;
  std::string why;
  if (!p.listen.empty() && ParseEndpoint(p.listen, &e, &why) && e.port == 0) {
    why = "the port must be a number from 1 to 65535";
  }
  if (!p.listen.empty() && !why.empty()) {
    FailCross(st, {"pose_source.listen"}, why, p.listen,
              "address:port with a numeric address, e.g. 127.0.0.1:10010 or [::1]:10010");
  }
  if (!p.interface.empty() && !IsIpv4Address(p.interface)) {
    FailCross(st, {"pose_source.interface"}, "not a numeric IPv4 address", p.interface,
              "a local IPv4 address, e.g. 192.168.1.20, or empty");
  }
}

}  // namespace

// Checks that involve more than one key, on the merged values.
void CheckCrossKeys(const LoadState& st) {
  CheckLess(st, "field.x_min", "field.x_max", "m");
  CheckLess(st, "field.y_min", "field.y_max", "m");
  if (Number(st, "planner.speed") > Number(st, "limits.v_max")) {
    FailCross(st, {"planner.speed", "limits.v_max"}, "planner.speed exceeds limits.v_max",
              Pair(st, "planner.speed", "limits.v_max"), "planner.speed <= limits.v_max [m/s]");
  }
  CheckWholeSteps(st, "controller.period");
  CheckWholeSteps(st, "supervisor.period");
  if (Number(st, "supervisor.period") < Number(st, "controller.period")) {
    FailCross(st, {"supervisor.period", "controller.period"},
              "supervisor.period is shorter than controller.period",
              Pair(st, "supervisor.period", "controller.period"),
              "supervisor.period >= controller.period [s]");
  }
  CheckHistoryRing(st);
  const ControllerParams& c = st.scenario.params.controller;
  if (c.theta_min && c.theta_max) {
    for (int i = 0; i < 4; ++i) {
      if ((*c.theta_min)[i] < (*c.theta_max)[i]) continue;
      const ValueSpec& spec = FindKey("controller.theta_min")->value;
      FailCross(
          st, {"controller.theta_min", "controller.theta_max"},
          "theta_min[" + std::to_string(i) + "] is not below theta_max[" + std::to_string(i) + "]",
          "controller.theta_min = " +
              FormatValue(spec, FindKey("controller.theta_min")->read(st.scenario)) +
              ", controller.theta_max = " +
              FormatValue(spec, FindKey("controller.theta_max")->read(st.scenario)),
          "theta_min[i] < theta_max[i] for every i");
    }
  }
  // planner.max_path_points >= 2 is the lower bound of its range in the schema.
  CheckPoseSource(st);
}

// ---- What this version cannot do yet -----------------------------------------------

// Every value that the schema accepts but this scenario cannot run (today:
// what needs the dynamic plant on the ideal unicycle).
void RejectNotAvailableYet(const LoadState& st) {
  const Scenario& s = st.scenario;
  // The ideal unicycle has no mass, motors or wheels to hold: what acts on
  // them needs the dynamic plant.
  auto refuse = [&](std::string_view key, std::string_view why, std::string_view allowed) {
    const auto it = st.set_keys.find(key);
    const KeySpec* spec = FindKey(key);
    FailPlain(
        it != st.set_keys.end() ? std::string_view(it->second.file) : std::string_view(st.file),
        it != st.set_keys.end() ? it->second.line : 1,
        std::string(key) + ": " + std::string(why) + " (got " +
            FormatValue(spec->value, spec->read(s)) + "; allowed: " + std::string(allowed) + ")");
  };
  if (s.plant.model == PlantModel::kKinematic) {
    if (s.plant.mass_scale != 1.0) {
      refuse("plant.mass_scale", "the kinematic plant has no mass; use plant.model: dynamic",
             "1 with plant.model: kinematic");
    }
    if (s.plant.inertia_scale != 1.0) {
      refuse("plant.inertia_scale", "the kinematic plant has no inertia; use plant.model: dynamic",
             "1 with plant.model: kinematic");
    }
    for (std::size_t i = 0; i < s.events.size(); ++i) {
      const EventSpec& e = s.events[i];
      if (e.type != EventType::kBlockWheel && e.type != EventType::kPush) continue;
      const std::string_view name = e.type == EventType::kBlockWheel ? "block_wheel" : "push";
      FailPlain(st.file, e.line,
                "events[" + std::to_string(i) + "].event: " + std::string(name) +
                    " needs plant.model: dynamic (got " + std::string(name) +
                    " on the kinematic plant; allowed there: vision_blackout, vision_outlier, "
                    "kidnap)");
    }
  }
}

// One line per explicitly set key that has no effect and differs from its
// default (a profile that restates the defaults, as rac.yaml does, is quiet),
// in schema order.
std::vector<std::string> InertKeyWarnings(const LoadState& st) {
  std::vector<std::string> warnings;
  static const Scenario defaults;
  // Keys of the other gain mode (controller.gains) set to something else
  // than their default: said once each, never silently ignored.
  const bool manual = st.scenario.params.controller.gains == GainMode::kManual;
  const std::string_view other[] = {"controller.kx", "controller.ky", "controller.kh",
                                    "controller.bandwidth", "controller.damping",
                                    "controller.longitudinal_bandwidth",
                                    "controller.schedule_speed_min"};
  for (const KeySpec& key : Schema()) {
    if (std::find(std::begin(other), std::end(other), key.path) == std::end(other)) continue;
    const bool is_manual_key = key.path == "controller.kx" || key.path == "controller.ky" ||
                               key.path == "controller.kh";
    if (is_manual_key == manual || !st.set_keys.count(key.path)) continue;
    if (FormatValue(key.value, key.read(st.scenario)) ==
        FormatValue(key.value, key.read(defaults))) {
      continue;
    }
    warnings.push_back(std::string(key.path) + " = " +
                       FormatValue(key.value, key.read(st.scenario)) + " has no effect under " +
                       "controller.gains: " + (manual ? "manual" : "bandwidth") +
                       (manual ? " (it is a bandwidth-gains key)" : " (set gains: manual to use it)"));
  }
  return warnings;
}

}  // namespace diffctl::loader_internal
