// `legslam config show [FILE]`: the effective configuration (defaults merged with FILE) as loadable YAML.
// `legslam config import-liosam params.yaml`: a LIO-SAM parameter file as a legslam config.
#include <cstdio>

#include "commands.hpp"
#include "legslam/io/config_loader.hpp"
#include "legslam/io/liosam_import.hpp"

namespace legslam::apps {

int runConfigImportLioSam(const std::string& params_path) {
  const io::LioSamImport imp = io::importLioSamParams(params_path);
  std::printf("# legslam config imported from LIO-SAM's %s (legslam config import-liosam)\n", params_path.c_str());
  std::printf("# LiDAR frame = base frame, as in LIO-SAM; set topics.leg_odometry (or kinematic.source: joints) for\n");
  std::printf("# the kinematic lane, and check lidar.vertical_fov_deg, which LIO-SAM does not have.\n");
  std::printf("%s", io::dumpConfig(imp.config).c_str());
  std::fprintf(stderr, "legslam: mapped %zu LIO-SAM keys", imp.mapped.size());
  std::fprintf(stderr, imp.unmapped.empty() ? "\n" : "; not mapped:\n");
  for (const std::string& u : imp.unmapped) std::fprintf(stderr, "  %s\n", u.c_str());
  return 0;
}

int runConfigShow(const ConfigShowOptions& o) {
  const io::RunConfig config = o.config.empty() ? io::RunConfig{} : io::loadConfig(o.config);
  std::printf("%s", io::dumpConfig(config).c_str());
  return 0;
}

}  // namespace legslam::apps
