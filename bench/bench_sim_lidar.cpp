// LiDAR simulation speed: one 16 x 1800 sweep (28.8k rays) along a world's loop at walking speed.
// Budget: <= ~25 ms per scan on 2 cores, so that a 700 m factory loop simulates >= 20x faster than real time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <ctime>
#include <map>
#include <memory>

#include "legslam/sim/lidar_sim.hpp"
#include "legslam/sim/world.hpp"

namespace {

using legslam::Pose3;
using legslam::sim::World;

const World& benchWorld(const std::string& name) {
  static std::map<std::string, std::unique_ptr<World>> worlds;
  auto& w = worlds[name];
  if (!w) w = World::create({name, 1, 0});
  return *w;
}

// Walks the loop at 1 m/s with the sensor 0.6 m above the ground, heading along the path.
Pose3 walkPose(const World& w, double t) {
  const auto& loop = w.loop();
  const double s = std::fmod(t, w.loopLength()) / w.loopLength() * (loop.size() - 1);
  const size_t i = static_cast<size_t>(s);
  const double u = s - i;
  const Eigen::Vector2d a = loop[i], b = loop[std::min(i + 1, loop.size() - 1)];
  const Eigen::Vector2d p = a + u * (b - a);
  const double yaw = std::atan2((b - a).y(), (b - a).x());
  return Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
               Eigen::Vector3d(p.x(), p.y(), w.groundHeight(p.x(), p.y()) + 0.6));
}

void BM_LidarScan(benchmark::State& state, const std::string& name) {
  const World& world = benchWorld(name);
  const legslam::sim::LidarSimulator lidar({}, 1);
  double t0 = 0.0;
  size_t points = 0;
  const std::clock_t cpu0 = std::clock();  // process CPU time: all threads, unaffected by other load
  for (auto _ : state) {
    const auto scan = lidar.simulate(world, [&](double t) { return walkPose(world, t); }, t0);
    points += scan.points.size();
    benchmark::DoNotOptimize(scan.points.data());
    t0 += 0.1;  // the next scan along the loop
  }
  const double rays = 16.0 * 1800.0;
  state.counters["rays_per_s"] = benchmark::Counter(rays * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["points_per_scan"] = static_cast<double>(points) / state.iterations();
  state.counters["cpu_ms_per_scan"] =
      1e3 * static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC / static_cast<double>(state.iterations());
}
BENCHMARK_CAPTURE(BM_LidarScan, factory, std::string("factory"))->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_LidarScan, cocopark, std::string("cocopark"))->Unit(benchmark::kMillisecond)->UseRealTime();

// Raw ray casting on one thread, range(0) LiDAR columns (16 rays each) per call.
void BM_CastColumns(benchmark::State& state) {
  const World& world = benchWorld("factory");
  const Pose3 T = walkPose(world, 100.0);
  const int per_call = static_cast<int>(state.range(0)), n = 16 * per_call;
  std::vector<Eigen::Vector3f> o(n, T.t.cast<float>()), d(n);
  std::vector<legslam::sim::RayHit> hits(n);
  int col = 0;
  for (auto _ : state) {
    for (int c = 0; c < per_call; ++c) {
      const double az = 2 * M_PI * (col++ % 1800) / 1800.0;
      for (int r = 0; r < 16; ++r) {
        const double e = (-15.0 + 2.0 * r) * M_PI / 180.0;
        d[16 * c + r] =
            (T.R() * Eigen::Vector3d(std::cos(e) * std::cos(az), std::cos(e) * std::sin(az), std::sin(e))).cast<float>();
      }
    }
    world.castRays(o.data(), d.data(), n, 101.f, 0.0, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CastColumns)->Arg(1)->Arg(4)->Arg(16);

void BM_BuildWorld(benchmark::State& state, const std::string& name) {
  for (auto _ : state) benchmark::DoNotOptimize(World::create({name, 1, 0}));
}
BENCHMARK_CAPTURE(BM_BuildWorld, factory, std::string("factory"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_BuildWorld, cocopark, std::string("cocopark"))->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
