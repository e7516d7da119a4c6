#include "legslam/io/process_memory.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>

namespace legslam::io {

namespace {
/// A field of /proc/self/status in MB.
double statusMb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const size_t n = std::strlen(field);
  while (std::getline(in, line)) {
    if (line.compare(0, n, field) == 0) return std::stod(line.substr(n)) / 1024.0;
  }
  return 0.0;
}
}  // namespace

double residentMb() { return statusMb("VmRSS:"); }
double peakResidentMb() { return statusMb("VmHWM:"); }

void MemoryTimeline::onScan(double data_s, const EstimatorDiagnostics& d) {
  if (++scans_ % every_ != 0) return;
  samples_.push_back({{"data_s", std::max(0.0, data_s)},
                      {"scans", d.scans},
                      {"keyframes", d.keyframes},
                      {"keyframes_retired", d.keyframes_retired},
                      {"rss_mb", residentMb()}});
}

nlohmann::json MemoryTimeline::json() const { return {{"peak_rss_mb", peakResidentMb()}, {"rss_by_time", samples_}}; }

}  // namespace legslam::io
