#include "legslam/io/summary_json.hpp"

#include <algorithm>
#include <cmath>

#include "legslam/eval/percentile.hpp"

namespace legslam::io {

nlohmann::json estimatorTimingJson(const EstimatorDiagnostics& d) {
  nlohmann::json growth = nlohmann::json::array();
  for (size_t b = 0; b < d.backend_ms.size(); b += 250) {
    const size_t e = std::min(d.backend_ms.size(), b + 250);
    growth.push_back({{"keyframes", e}, {"median_ms", eval::percentileOf({d.backend_ms.begin() + b, d.backend_ms.begin() + e}, 0.5)}});
  }
  return {{"scan_median_ms", eval::percentileOf(d.scan_ms, 0.5)},
          {"scan_p99_ms", eval::percentileOf(d.scan_ms, 0.99)},
          {"backend_median_ms", eval::percentileOf(d.backend_ms, 0.5)},
          {"backend_p99_ms", eval::percentileOf(d.backend_ms, 0.99)},
          {"stages_total_ms",
           {{"deskew", d.deskew_ms},
            {"features", d.features_ms},
            {"local_map", d.local_map_ms},
            {"matching", d.matching_ms},
            {"loop_closure", d.loop_ms},
            {"revisit", d.revisit_ms},
            {"backend", d.total_backend_ms}}},
          {"backend_by_graph_size", growth}};
}

nlohmann::json kinematicLaneJson(const KinematicLaneStats& k) {
  constexpr double kDeg = 180.0 / M_PI;
  return {{"odometry_tilt_roll_deg", k.tilt_rad.x() * kDeg},
          {"odometry_tilt_pitch_deg", k.tilt_rad.y() * kDeg},
          {"odometry_tilt_sigma_deg", k.tilt_sigma_rad * kDeg},
          {"odometry_tilt_determined", k.tilt_determined},
          {"odometry_tilt_applied", k.tilt_applied},
          {"map_tilt_x_deg", k.map_tilt_rad.x() * kDeg},
          {"map_tilt_y_deg", k.map_tilt_rad.y() * kDeg},
          {"tilt_samples", k.tilt_samples},
          {"tilt_outliers", k.tilt_outliers},
          {"tilt_climb_removed_m", k.tilt_climb_removed},
          {"loop_corrections", k.loop_corrections},
          {"loop_height_removed_m", k.loop_height_removed},
          {"slips", k.slips},
          {"slip_height_removed_m", k.slip_height_removed},
          {"imu_slips", k.imu_slips},
          {"tilt_applied_after_s", k.tilt_applied_after_s},
          {"lidar_climb_percent", k.lidar_climb * 100.0},
          {"walked_m", k.path_m}};
}

nlohmann::json estimatorDiagnosticsJson(const EstimatorDiagnostics& d) {
  return {{"degenerate_scans", d.degenerate_scans},
          {"failed_matches", d.failed_matches},
          {"rejected_matches", d.rejected_matches},
          {"prediction_conflicts", d.prediction_conflicts},
          {"divergence_episodes", d.divergence_episodes},
          {"lost_at_end", d.lost},
          {"standstill_init_s", d.standstill_init_s},
          {"scans_without_time", d.scans_without_time},
          {"scans_waiting_for_imu", d.scans_waiting_for_imu},
          {"max_pending_scans", d.max_pending_scans},
          {"imu_gaps", d.imu_gaps},
          {"imu_out_of_order", d.imu_out_of_order},
          {"leg_odometry_keyframes", d.kinematic.keyframes},
          {"leg_odometry_missing", d.kinematic.missing},
          {"leg_odometry_resets", d.leg_odometry_resets},
          {"leg_steps_without_covariance", d.kinematic.steps_without_covariance},
          {"kinematic_lane_active", d.kinematic.active},
          {"kinematic_lane", kinematicLaneJson(d.kinematic)},
          {"warnings", d.warnings}};
}

nlohmann::json gnssJson(const EstimatorDiagnostics& d, size_t fixes, size_t no_fix) {
  return {{"fixes", fixes},
          {"no_fix", no_fix},
          {"aligned", d.gnss_aligned},
          {"factors", d.gnss_factors},
          {"rejected_covariance", d.gnss_rejected_covariance}};
}

nlohmann::json loopClosureJson(const EstimatorDiagnostics& d, bool enabled) {
  return {{"enabled", enabled},
          {"candidates", d.loop_candidates},
          {"registered", d.loop_registered},
          {"accepted", d.loop_closures},
          {"rejected_fitness", d.loop_rejected_fitness},
          {"rejected_gate", d.loop_rejected_gate},
          {"rejected_ambiguous", d.loop_rejected_ambiguous},
          {"rejected_inconsistent", d.loop_rejected_inconsistent},
          {"pending", d.loop_pending}};
}

nlohmann::json revisitJson(const EstimatorDiagnostics& d, bool enabled) {
  return {{"enabled", enabled},
          {"candidates", d.revisit_candidates},
          {"registered", d.revisit_registered},
          {"rejected", d.revisit_rejected},
          {"inconsistent", d.revisit_inconsistent},
          {"factors", d.revisit_factors},
          {"ms", d.revisit_ms}};
}

nlohmann::json kinematicFkJson(const KinematicOdometryStats& k) {
  return {{"source", "joints"},
          {"samples", k.samples},
          {"slips", k.slips},
          {"slip_samples", k.slip_samples},
          {"coasting_samples", k.coasting_samples},
          {"contact_switches", k.contact_switches}};
}

nlohmann::json inputOrderJson(const InputOrdering& o, double reorder_window) {
  return {{"reorder_window_s", reorder_window},
          {"reordered", o.reordered()},
          {"late", o.late()},
          {"max_held", o.maxHeld()}};
}

}  // namespace legslam::io
