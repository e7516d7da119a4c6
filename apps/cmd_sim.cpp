// `legslam sim`: runs the simulator and prints a short summary.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "commands.hpp"
#include "legslam/core/error.hpp"
#include "legslam/sim/simulator.hpp"

namespace legslam::apps {

std::string simHelpFooter() { return sim::describeDefaults(); }

namespace {

/// "START:DURATION[:SECTOR_DEG]" -> LidarOcclusion; the simulator checks the ranges.
sim::LidarOcclusion parseOcclusion(const std::string& text) {
  std::vector<double> values;
  for (size_t pos = 0;;) {
    const size_t end = text.find(':', pos);
    const std::string part = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    char* rest = nullptr;
    const double v = std::strtod(part.c_str(), &rest);
    values.push_back(!part.empty() && *rest == '\0' && std::isfinite(v) ? v : std::nan(""));
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  if (values.size() < 2 || values.size() > 3 || std::any_of(values.begin(), values.end(), [](double v) { return std::isnan(v); }))
    throw Error("--occlude '" + text + "': expected START:DURATION[:SECTOR_DEG] in s, s and deg (e.g. 20:5)");
  sim::LidarOcclusion o;
  o.start_s = values[0];
  o.duration_s = values[1];
  if (values.size() == 3) o.open_sector_deg = values[2];
  return o;
}

}  // namespace

int runSim(const SimOptions& o) {
  if (!std::isfinite(o.length_m) || o.length_m < 0.0)
    throw Error("--length-m: expected >= 0 (0 = the world's full loop)");
  if (!std::isfinite(o.duration_s) || o.duration_s < 0.0) throw Error("--duration-s: expected >= 0 s");
  if (!std::isfinite(o.slip_rate_per_min) || o.slip_rate_per_min < 0.0 || o.slip_rate_per_min > 600.0)
    throw Error("--slip-rate: expected in [0, 600] per minute");
  if (!std::isfinite(o.slip_height_m) || o.slip_height_m < 0.0 || o.slip_height_m > 0.2)
    throw Error("--slip-height: expected in [0, 0.2] m");
  sim::SimConfig c;
  c.world.name = o.world;
  c.world.seed = o.seed;
  c.world.length_m = o.length_m;
  c.world.operator_offset_m = o.operator_offset_m;
  c = sim::withLidarPreset(c, sim::lidarPreset(o.lidar));
  if (o.lidar_columns > 0) c.lidar.columns = o.lidar_columns;
  c.seed = o.seed;
  c.duration_s = o.duration_s;
  c.motion.laps = o.laps;
  c.lz4 = o.lz4;
  c.mcap = o.format == "mcap";
  c.leg.slip_rate_per_min = o.slip_rate_per_min;
  c.leg.slip_height = o.slip_height_m;
  for (const std::string& text : o.occlusions) c.occlusions.push_back(parseOcclusion(text));
  if (o.no_errors) c = sim::withoutErrors(c);
  c.gnss.enabled = o.gnss;
  c.controller_tilt_from_imu = o.controller_imu_tilt;
  if (!o.controller_tilt_deg.empty()) {
    for (double d : o.controller_tilt_deg) {
      if (!std::isfinite(d) || std::abs(d) > 5.0) throw Error("--controller-tilt: expected ROLL,PITCH within +-5 deg");
    }
    c.leg.attitude_bias_rad = Eigen::Vector2d(o.controller_tilt_deg[0], o.controller_tilt_deg[1]) * M_PI / 180.0;
  }
  const sim::SimResult r = sim::simulate(c, o.out);
  if (!o.quiet) {
    std::printf("legslam sim: world %s seed %llu, lidar %s -> %s\n", o.world.c_str(), o.seed, o.lidar.c_str(),
                o.out.c_str());
    std::printf("  path %.1f m in %.1f s (start-end distance %.2f m)\n", r.path_length_m, r.duration_s,
                r.loop_closure_m);
    std::printf("  messages %zu: %zu scans (%zu points), %zu imu, %zu leg odometry, %zu joint states, %zu contacts, "
                "%zu ground truth, %zu gnss\n",
                r.messages, r.scans, r.lidar_points, r.imu, r.leg_odometry, r.joint_states, r.foot_contacts,
                r.ground_truth, r.gnss);
    if (o.controller_imu_tilt || !o.controller_tilt_deg.empty())
      std::printf("  leg odometry attitude tilt roll %.3f deg, pitch %.3f deg\n",
                  r.controller_tilt_rad.x() * 180.0 / M_PI, r.controller_tilt_rad.y() * 180.0 / M_PI);
    std::printf("  wall %.1f s, real-time factor %.1fx\n", r.wall_s, r.realtime_factor);
  }
  return 0;
}

}  // namespace legslam::apps
