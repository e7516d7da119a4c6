#pragma once
// The process's resident memory, and its course against data time, for summary.json's `memory` (`legslam run`
// and legslam_node alike): a long run's growth is what docs/performance.md's soak reports.
#include <cstddef>

#include <nlohmann/json.hpp>

#include "legslam/core/estimator/estimator.hpp"

namespace legslam::io {

/// Current resident set (VmRSS) and its peak so far (VmHWM), MB; 0 where /proc/self/status lacks them.
double residentMb();
double peakResidentMb();

/// One sample of resident memory per `every` scans: data_s (since the first scan), scans, keyframes,
/// keyframes_retired, rss_mb.
class MemoryTimeline {
 public:
  explicit MemoryTimeline(size_t every = 600) : every_(every) {}  // 600: a minute of a 10 Hz LiDAR
  /// A scan went in at data time data_s; d: the estimator's counters then.
  void onScan(double data_s, const EstimatorDiagnostics& d);
  /// {"peak_rss_mb", "rss_by_time"}
  nlohmann::json json() const;

 private:
  size_t every_;
  size_t scans_ = 0;
  nlohmann::json samples_ = nlohmann::json::array();
};

}  // namespace legslam::io
