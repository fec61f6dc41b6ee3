#include "io/summary_json.h"

#include <cmath>

#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

namespace diffctl {

nlohmann::ordered_json SummaryToJson(const RunSummary& s) {
  nlohmann::ordered_json j;
  j["rms_cross_track_m"] = s.rms_cross_track_m;
  j["max_cross_track_m"] = s.max_cross_track_m;
  j["cross_track_samples"] = s.cross_track_samples;
  j["rms_error_x_m"] = s.rms_error_x_m;
  j["rms_error_y_m"] = s.rms_error_y_m;
  j["rms_error_h_rad"] = s.rms_error_h_rad;
  j["final_position_error_m"] = s.final_position_error_m;
  j["final_heading_error_rad"] = s.final_heading_error_rad;
  j["ekf_rmse_xy_m"] = s.ekf_rmse_xy_m;
  j["ekf_rmse_h_rad"] = s.ekf_rmse_h_rad;
  j["ekf_max_error_xy_m"] = s.ekf_max_error_xy_m;
  j["ekf_max_error_blackout_m"] = s.ekf_max_error_blackout_m;
  j["ekf_nees_mean"] = s.ekf_nees_mean ? nlohmann::ordered_json(*s.ekf_nees_mean) : nullptr;
  j["ekf_final_position_sigma_m"] = s.final_position_sigma_m;
  j["ekf_final_bias"] = {
      {"a_l", s.final_bias[0]}, {"a_r", s.final_bias[1]}, {"g_track", s.final_bias[2]}};
  j["ekf_final_bias_sigma"] = {{"a_l", s.final_bias_sigma[0]},
                               {"a_r", s.final_bias_sigma[1]},
                               {"g_track", s.final_bias_sigma[2]}};
  j["vision_accepted"] = s.vision_accepted;
  j["vision_rejected"] = s.vision_rejected;
  j["vision_reinitialized"] = s.vision_reinitialized;
  j["camera_captured"] = s.camera_captured;
  j["camera_dropped"] = s.camera_dropped;
  j["camera_delivered"] = s.camera_delivered;
  j["cycles"] = s.cycles;
  j["physics_steps"] = s.physics_steps;
  j["supervisor_steps"] = s.supervisor_steps;
  j["wall_s"] = s.wall_s;
  j["sim_s"] = s.sim_s;
  j["realtime_factor"] = s.realtime_factor;
  j["commands_accepted"] = s.commands_accepted;
  j["commands_rejected"] = s.commands_rejected;
  j["rejections"] = s.rejections;
  j["gain_design"] = s.gain_design;
  j["nonfinite_warnings"] = s.nonfinite_warnings;
  j["saturated_cycles"] = s.saturated_cycles;
  j["duty_saturated_cycles"] = s.duty_saturated_cycles;
  j["adapted_cycles"] = s.adapted_cycles;
  j["current_limited_cycles"] = s.current_limited_cycles;
  j["max_abs_duty_pct"] = s.max_abs_duty_pct;
  j["max_current_A"] = s.max_current_A;
  j["theta_final"] = s.final_theta;
  j["points_achieved"] = s.points_achieved;
  j["points_missed"] = s.points_missed;
  j["arrivals"] = s.arrivals;
  j["pass_bys"] = s.pass_bys;
  j["aborts"] = s.aborts;
  j["retries"] = s.retries;
  j["unconfirmed_targets"] = s.unconfirmed_targets;
  auto events = nlohmann::ordered_json::array();
  for (const ArrivalEvent& e : s.arrival_events) {
    events.push_back({{"t", e.t_s},
                      {"index", e.index},
                      {"distance_m", e.distance_m},
                      {"true_error_m", e.true_error_m},
                      {"passed", e.passed}});
  }
  j["arrival_events"] = events;
  j["final_mode"] = s.final_mode;
  j["final_pose"] = {s.final_pose.x, s.final_pose.y, s.final_pose.h};
  return j;
}

void WriteSummaryFile(const std::string& path, const nlohmann::ordered_json& summary) {
  std::ofstream out(path);
  out << summary.dump(2) << '\n';
  if (!out) throw std::runtime_error(fmt::format("cannot write the summary '{}'", path));
}

nlohmann::ordered_json PoseSourceHealthJson(const PoseSourceHealth& h) {
  auto number = [](double v) {
    return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
  };
  nlohmann::ordered_json j;
  j["type"] = h.type.data();
  j["listen"] = h.listen.data();
  j["clock_offset_s"] = h.offset_valid ? number(h.clock_offset_s) : nlohmann::ordered_json(nullptr);
  j["latency_ms"] = {{"p50", number(h.latency_p50_ms)}, {"p99", number(h.latency_p99_ms)}};
  j["fixes_per_s"] = h.fixes_per_s;
  j["last_fix_age_s"] = number(h.last_fix_age_s);
  j["datagrams"] = h.datagrams;
  j["fixes"] = h.fixes;
  j["geometry_packets"] = h.geometry;
  j["held"] = h.held;  // captured after the encoders' time: fused a cycle later
  j["rejected"] = {{"malformed", h.malformed},       {"oversized", h.oversized},
                   {"no_detection", h.no_detection}, {"camera", h.camera},
                   {"wrong_robot", h.wrong_robot},   {"low_confidence", h.low_confidence},
                   {"non_finite", h.non_finite},     {"no_orientation", h.no_orientation},
                   {"out_of_field", h.out_of_field}, {"flood", h.flood},
                   {"queue_full", h.queue_full},     {"gate", h.gated},
                   {"too_old", h.too_old},           {"from_future", h.from_future}};
  return j;
}

}  // namespace diffctl
