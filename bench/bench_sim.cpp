// Simulator costs: trajectory evaluation, leg joints, and a whole short run (real-time factor as a counter).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "legslam/sim/leg_sim.hpp"
#include "legslam/sim/motion.hpp"
#include "legslam/sim/simulator.hpp"
#include "legslam/sim/world.hpp"

namespace {

using namespace legslam::sim;

const World& factory60() {
  static const std::unique_ptr<World> world = World::create(WorldConfig{"factory", 1, 60.0});
  return *world;
}

void BM_SimTrajectoryState(benchmark::State& state) {
  const GaitTrajectory traj(factory60());
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(traj.state(t));
    t += 0.0137;
    if (t > traj.duration()) t = 0;
  }
}
BENCHMARK(BM_SimTrajectoryState);

void BM_SimLegJoints(benchmark::State& state) {
  const World& w = factory60();
  const GaitTrajectory traj(w);
  const LegSimulator legs(LegSimConfig{}, traj, [&w](double x, double y) { return w.groundHeight(x, y); }, 1);
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(legs.joints(t));
    t += 0.005;
    if (t > traj.duration()) t = 0;
  }
}
BENCHMARK(BM_SimLegJoints);

// A 20 s run on the 60 m factory loop written to a temporary directory.
void BM_SimShortRun(benchmark::State& state) {
  SimConfig cfg;
  cfg.world = WorldConfig{"factory", 1, 60.0};
  cfg.duration_s = 20.0;
  const auto dir = std::filesystem::temp_directory_path() / "legslam_bench_sim";
  double rtf = 0;
  for (auto _ : state) {
    const SimResult r = simulate(cfg, dir.string());
    rtf = r.realtime_factor;
  }
  state.counters["realtime_factor"] = rtf;
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_SimShortRun)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
