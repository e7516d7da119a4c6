// `legslam sim`: runs the simulator and prints a short summary.
#include <cmath>
#include <cstdio>

#include "commands.hpp"
#include "legslam/core/error.hpp"
#include "legslam/sim/simulator.hpp"

namespace legslam::apps {

std::string simHelpFooter() { return sim::describeDefaults(); }

int runSim(const SimOptions& o) {
  if (!std::isfinite(o.length_m) || o.length_m < 0.0)
    throw Error("--length-m: expected >= 0 (0 = the world's full loop)");
  if (!std::isfinite(o.duration_s) || o.duration_s < 0.0) throw Error("--duration-s: expected >= 0 s");
  if (!std::isfinite(o.slip_rate_per_min) || o.slip_rate_per_min < 0.0 || o.slip_rate_per_min > 600.0)
    throw Error("--slip-rate: expected in [0, 600] per minute");
  sim::SimConfig c;
  c.world.name = o.world;
  c.world.seed = o.seed;
  c.world.length_m = o.length_m;
  c.seed = o.seed;
  c.duration_s = o.duration_s;
  c.lz4 = o.lz4;
  c.leg.slip_rate_per_min = o.slip_rate_per_min;
  if (o.no_errors) c = sim::withoutErrors(c);
  c.gnss.enabled = o.gnss;
  const sim::SimResult r = sim::simulate(c, o.out);
  if (!o.quiet) {
    std::printf("legslam sim: world %s seed %llu -> %s\n", o.world.c_str(), o.seed, o.out.c_str());
    std::printf("  path %.1f m in %.1f s (start-end distance %.2f m)\n", r.path_length_m, r.duration_s,
                r.loop_closure_m);
    std::printf("  messages %zu: %zu scans (%zu points), %zu imu, %zu leg odometry, %zu joint states, %zu contacts, "
                "%zu ground truth, %zu gnss\n",
                r.messages, r.scans, r.lidar_points, r.imu, r.leg_odometry, r.joint_states, r.foot_contacts,
                r.ground_truth, r.gnss);
    std::printf("  wall %.1f s, real-time factor %.1fx\n", r.wall_s, r.realtime_factor);
  }
  return 0;
}

}  // namespace legslam::apps
