// The summary.json sections legslam run and legslam_node share: every key carries its own field.
#include <gtest/gtest.h>

#include <vector>

#include "legslam/io/process_memory.hpp"
#include "legslam/io/summary_json.hpp"

namespace legslam {
namespace {

TEST(SummaryJson, EstimatorDiagnosticsKeysCarryTheirOwnCounters) {
  EstimatorDiagnostics d;
  d.degenerate_scans = 1, d.failed_matches = 2, d.rejected_matches = 3, d.divergence_episodes = 4;
  d.scans_without_time = 5, d.scans_waiting_for_imu = 6, d.max_pending_scans = 7, d.imu_gaps = 8;
  d.imu_out_of_order = 9, d.kinematic.keyframes = 10, d.kinematic.missing = 11;
  d.leg_odometry_resets = 12, d.kinematic.steps_without_covariance = 13, d.prediction_conflicts = 14;
  d.kinematic.active = true, d.lost = true;
  d.warnings = {"w"};
  const nlohmann::json j = io::estimatorDiagnosticsJson(d);
  const char* keys[] = {"degenerate_scans", "failed_matches", "rejected_matches", "divergence_episodes",
                        "scans_without_time", "scans_waiting_for_imu", "max_pending_scans", "imu_gaps",
                        "imu_out_of_order", "leg_odometry_keyframes", "leg_odometry_missing",
                        "leg_odometry_resets", "leg_steps_without_covariance", "prediction_conflicts"};
  size_t expected = 1;
  for (const char* key : keys) EXPECT_EQ(j.at(key).get<size_t>(), expected++) << key;
  EXPECT_TRUE(j.at("kinematic_lane_active").get<bool>());
  EXPECT_TRUE(j.at("lost_at_end").get<bool>());
  EXPECT_EQ(j.at("standstill_init_s").get<double>(), 0.0);
  EXPECT_EQ(j.at("warnings"), nlohmann::json::array({"w"}));
  d.kinematic.slips = 3;
  EXPECT_EQ(io::estimatorDiagnosticsJson(d).at("kinematic_lane").at("slips").get<size_t>(), 3u);
  EXPECT_EQ(j.size(), std::size(keys) + 5);
}

TEST(SummaryJson, LoopClosureGnssAndFkCounters) {
  EstimatorDiagnostics d;
  d.loop_candidates = 1, d.loop_registered = 2, d.loop_closures = 3, d.loop_rejected_fitness = 4;
  d.loop_rejected_gate = 5, d.loop_rejected_ambiguous = 6;
  const nlohmann::json l = io::loopClosureJson(d, true);
  EXPECT_TRUE(l.at("enabled").get<bool>());
  size_t expected = 1;
  for (const char* key : {"candidates", "registered", "accepted", "rejected_fitness", "rejected_gate",
                          "rejected_ambiguous"}) {
    EXPECT_EQ(l.at(key).get<size_t>(), expected++) << key;
  }
  d.revisit_candidates = 11, d.revisit_registered = 12, d.revisit_rejected = 13, d.revisit_inconsistent = 14;
  d.revisit_factors = 15, d.revisit_ms = 16.5;
  const nlohmann::json r = io::revisitJson(d, false);
  EXPECT_FALSE(r.at("enabled").get<bool>());
  expected = 11;
  for (const char* key : {"candidates", "registered", "rejected", "inconsistent", "factors"}) {
    EXPECT_EQ(r.at(key).get<size_t>(), expected++) << key;
  }
  EXPECT_EQ(r.at("ms").get<double>(), 16.5);
  d.gnss_aligned = true, d.gnss_factors = 7, d.gnss_rejected_covariance = 8;
  const nlohmann::json g = io::gnssJson(d, 9, 10);
  EXPECT_EQ(g.at("fixes").get<size_t>(), 9u);
  EXPECT_EQ(g.at("no_fix").get<size_t>(), 10u);
  EXPECT_TRUE(g.at("aligned").get<bool>());
  EXPECT_EQ(g.at("factors").get<size_t>(), 7u);
  EXPECT_EQ(g.at("rejected_covariance").get<size_t>(), 8u);
  KinematicOdometryStats k;
  k.samples = 1, k.slips = 2, k.slip_samples = 3, k.coasting_samples = 4, k.contact_switches = 5;
  const nlohmann::json f = io::kinematicFkJson(k);
  EXPECT_EQ(f.at("source"), "joints");
  expected = 1;
  for (const char* key : {"samples", "slips", "slip_samples", "coasting_samples", "contact_switches"}) {
    EXPECT_EQ(f.at(key).get<size_t>(), expected++) << key;
  }
}

TEST(SummaryJson, TimingQuantilesAndTheBackEndByGraphSize) {
  EstimatorDiagnostics d;
  for (int i = 1; i <= 100; ++i) d.scan_ms.push_back(101 - i);  // 100 .. 1 ms
  for (int i = 0; i < 600; ++i) d.backend_ms.push_back(i < 250 ? 2.0 : i < 500 ? 3.0 : 5.0);
  d.deskew_ms = 1, d.matching_ms = 2, d.revisit_ms = 3;
  const nlohmann::json t = io::estimatorTimingJson(d);
  EXPECT_EQ(t.at("scan_median_ms").get<double>(), 50.0);  // the lower median, index floor(0.5 x 99)
  EXPECT_EQ(t.at("scan_p99_ms").get<double>(), 99.0);
  EXPECT_EQ(t.at("backend_median_ms").get<double>(), 3.0);
  EXPECT_EQ(t.at("backend_p99_ms").get<double>(), 5.0);
  EXPECT_EQ(t.at("stages_total_ms").at("matching").get<double>(), 2.0);
  EXPECT_EQ(t.at("stages_total_ms").at("revisit").get<double>(), 3.0);
  const nlohmann::json& g = t.at("backend_by_graph_size");
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].at("keyframes").get<size_t>(), 250u);
  EXPECT_EQ(g[2].at("keyframes").get<size_t>(), 600u);
  EXPECT_EQ(g[1].at("median_ms").get<double>(), 3.0);
  EXPECT_EQ(g[2].at("median_ms").get<double>(), 5.0);
}

TEST(ProcessMemory, OneSamplePerBlockOfScansWithTheCountersThen) {
  io::MemoryTimeline timeline(3);
  EstimatorDiagnostics d;
  std::vector<char> held;
  for (int i = 1; i <= 7; ++i) {
    d.scans = static_cast<size_t>(i), d.keyframes = static_cast<size_t>(i / 2), d.keyframes_retired = 1;
    if (i == 5) held.assign(64u << 20, 1);  // 64 MB touched between the two samples
    timeline.onScan(0.1 * i, d);
  }
  const nlohmann::json j = timeline.json();
  const nlohmann::json& s = j.at("rss_by_time");
  ASSERT_EQ(s.size(), 2u);  // at the 3rd and the 6th scan
  EXPECT_NEAR(s[0].at("data_s").get<double>(), 0.3, 1e-12);
  EXPECT_EQ(s[1].at("scans").get<size_t>(), 6u);
  EXPECT_EQ(s[1].at("keyframes").get<size_t>(), 3u);
  EXPECT_EQ(s[1].at("keyframes_retired").get<size_t>(), 1u);
  // /proc/self/status, read back: the 64 MB show in the resident set, and the peak is at least the current.
  EXPECT_GT(s[1].at("rss_mb").get<double>() - s[0].at("rss_mb").get<double>(), 60.0);
  EXPECT_GE(j.at("peak_rss_mb").get<double>(), s[1].at("rss_mb").get<double>());
  EXPECT_GE(io::peakResidentMb(), io::residentMb());
  EXPECT_EQ(held.size(), 64u << 20);
}

}  // namespace
}  // namespace legslam
