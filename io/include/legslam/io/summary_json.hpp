#pragma once
// The parts of summary.json that `legslam run` and legslam_node both write, from the estimator's own
// diagnostics, so that the two stay the same. Keys are stable (scripts read them); each caller adds its
// input-side counters (dropped points and messages, zero stamps, ...) to the diagnostics object.
#include <nlohmann/json.hpp>

#include "legslam/core/estimator/estimator.hpp"
#include "legslam/core/kinematic/kinematic_odometry.hpp"
#include "legslam/io/input_ordering.hpp"

namespace legslam::io {

/// degenerate_scans, failed_matches, rejected_matches, divergence_episodes, scans_without_time,
/// scans_waiting_for_imu, max_pending_scans, imu_gaps, imu_out_of_order, leg_odometry_keyframes,
/// leg_odometry_missing, leg_odometry_resets, leg_steps_without_covariance, kinematic_lane_active,
/// kinematic_lane (kinematicLaneJson), warnings.
nlohmann::json estimatorDiagnosticsJson(const EstimatorDiagnostics& d);

/// The estimator's own times (ms): scan_median_ms, scan_p99_ms, backend_median_ms, backend_p99_ms,
/// stages_total_ms, backend_by_graph_size (the median of each block of 250 keyframes). Wall and data time
/// are the caller's.
nlohmann::json estimatorTimingJson(const EstimatorDiagnostics& d);

/// What the kinematic lane corrected in the leg odometry: odometry_tilt_roll_deg, odometry_tilt_pitch_deg,
/// tilt_samples, tilt_outliers, tilt_climb_removed_m, slips, slip_height_removed_m.
nlohmann::json kinematicLaneJson(const KinematicLaneStats& k);

/// GNSS (topics.gnss set): fixes received and those without a fix, as the caller counted them; aligned,
/// factors, rejected_covariance from the estimator.
nlohmann::json gnssJson(const EstimatorDiagnostics& d, size_t fixes, size_t no_fix);

/// enabled, candidates, registered, accepted, rejected_fitness, rejected_gate, rejected_ambiguous,
/// rejected_inconsistent, pending.
nlohmann::json loopClosureJson(const EstimatorDiagnostics& d, bool enabled);
/// enabled, candidates, registered, rejected (loop closure's tests), inconsistent, factors, ms.
nlohmann::json revisitJson(const EstimatorDiagnostics& d, bool enabled);

/// The FK leg odometry's counters (kinematic.source: joints): samples, slips, slip_samples, coasting_samples,
/// contact_switches.
nlohmann::json kinematicFkJson(const KinematicOdometryStats& k);

/// diagnostics.input_order: the stamp ordering's window, messages put back in order, messages passed on late
/// (beyond the window), and the most it held at once.
nlohmann::json inputOrderJson(const InputOrdering& o, double reorder_window);

}  // namespace legslam::io
