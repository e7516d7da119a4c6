// Back-end benchmarks: one keyframe update (fixed-lag window solve) of both lanes as the graph grows,
// the keyframe update that accepts a loop closure (and the next one), the final whole-graph solve, and IMU
// preintegration.
//   build/bench/legslam_bench --benchmark_filter='Backend|Preintegration'
#include <benchmark/benchmark.h>

#include <chrono>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/imu/preintegration.hpp"
#include "legslam/core/kinematic/kinematic_lane.hpp"

namespace legslam {
namespace {

constexpr double kImuRate = 500.0;
constexpr double kKeyframeDt = 1.0;  // a keyframe per metre at 1 m/s

/// Preintegrated IMU of a robot walking straight along x at 1 m/s, level: the accelerometer reads +g.
std::shared_ptr<ImuPreintegration> straightWalk(const ImuNoiseParams& p) {
  auto pre = std::make_shared<ImuPreintegration>(p, ImuBias());
  for (int i = 0; i < static_cast<int>(kImuRate * kKeyframeDt); ++i) {
    pre->integrate(Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero(), 1.0 / kImuRate);
  }
  return pre;
}

/// A graph like a parallel-mode run: IMU + LiDAR odometry on x, kinematic lane with coupling and priors.
void addKeyframe(Smoother& s, int k, const std::shared_ptr<ImuPreintegration>& pre) {
  const Pose3 x(Eigen::Quaterniond::Identity(), Eigen::Vector3d(k * 1.0, 0.0, 0.0));
  s.addKeyframe(k * kKeyframeDt, x, Eigen::Vector3d(1.0, 0, 0), ImuBias());
  s.addKinematicNode(k, x, kKinematicGaugeSigmas);
  const Vector6d coupling = (Vector6d() << 1, 1, 1, 10, 10, 0.02).finished();
  s.addCoupling(k, CouplingFrame::kBody, coupling);
  s.addElevationPrior(k, 0.0, 0.05);
  if (k == 0) {
    s.addPosePrior(0, x, Vector6d::Constant(1e-3));
    s.addVelocityPrior(0, Eigen::Vector3d(1, 0, 0), 0.1);
    s.addBiasPrior(0, ImuBias(), 0.1, 0.01);
    return;
  }
  const Pose3 step(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.0, 0.0, 0.0));
  s.addLidarOdometry(k - 1, k, step, (Vector6d() << 0.002, 0.002, 0.002, 0.02, 0.02, 0.02).finished());
  s.addImu(k - 1, k, pre, Pose3());
  s.addLegOdometry(k - 1, k, step, (Vector6d() << 0.01, 0.01, 0.02, 0.05, 0.05, 0.01).finished(), false);
}

void BM_BackendKeyframeUpdate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  ImuNoiseParams p;
  auto pre = straightWalk(p);
  Smoother s(SmootherConfig{});
  for (int k = 0; k < n; ++k) addKeyframe(s, k, pre);
  s.optimizeWindow();  // catch up: marginalizes the n - window keyframes added above (not timed)
  int k = n;
  for (auto _ : state) {
    state.PauseTiming();
    addKeyframe(s, k++, pre);
    state.ResumeTiming();
    s.optimizeWindow();
  }
  state.counters["keyframes"] = k;
}
BENCHMARK(BM_BackendKeyframeUpdate)->Arg(100)->Arg(1000)->Arg(3000)->Unit(benchmark::kMillisecond);

/// A loop closure from keyframe k back to the keyframe walked a lap (n / 2 keyframes) earlier.
void addLap(Smoother& s, int k, int lap) {
  const Pose3 Z(Eigen::Quaterniond::Identity(), Eigen::Vector3d(lap * 1.0 + 0.05, 0.0, 0.0));
  s.addLoopClosure(k - lap, k, Z, Vector6d::Constant(0.01), 3.0);
}

/// The keyframe update that accepts a loop closure on an n-keyframe graph, as the estimator runs it (loop
/// factor, whole-graph solve of full_iterations), then the ordinary window update of the next keyframe, which
/// has to fold the moved keyframes into a new marginal prior. The second half of the graph is a second lap
/// that already closed a loop every 5 keyframes (as loop.min_interval allows at a keyframe a second).
void BM_BackendLoopClosure(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int lap = n / 2;
  ImuNoiseParams p;
  auto pre = straightWalk(p);
  const SmootherConfig config;
  Smoother s(config);
  for (int k = 0; k < n; ++k) {
    addKeyframe(s, k, pre);
    if (k >= lap && k % 5 == 0) addLap(s, k, lap);
    if (k > config.window_keyframes) s.optimizeWindow();
  }
  int k = n;
  double next_ms = 0;
  for (auto _ : state) {
    state.PauseTiming();
    addKeyframe(s, k, pre);
    state.ResumeTiming();
    addLap(s, k, lap);
    s.optimizeAll(config.full_iterations);
    state.PauseTiming();
    addKeyframe(s, k + 1, pre);
    const auto t0 = std::chrono::steady_clock::now();
    s.optimizeWindow();
    next_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    k += 2;
    state.ResumeTiming();
  }
  state.counters["next_update_ms"] = next_ms / static_cast<double>(state.iterations());
}
BENCHMARK(BM_BackendLoopClosure)->Arg(200)->Arg(600)->Arg(1200)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_BackendFinalBatch(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  ImuNoiseParams p;
  auto pre = straightWalk(p);
  for (auto _ : state) {
    state.PauseTiming();
    Smoother s(SmootherConfig{});
    for (int k = 0; k < n; ++k) addKeyframe(s, k, pre);
    state.ResumeTiming();
    s.optimizeAll();
  }
}
BENCHMARK(BM_BackendFinalBatch)->Arg(700)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_Preintegration500Samples(benchmark::State& state) {
  ImuNoiseParams p;
  for (auto _ : state) {
    ImuPreintegration pre(p, ImuBias());
    for (int i = 0; i < 500; ++i) pre.integrate(Eigen::Vector3d(0.1, 0, 9.81), Eigen::Vector3d(0, 0, 0.1), 0.002);
    benchmark::DoNotOptimize(pre.deltaP());
  }
}
BENCHMARK(BM_Preintegration500Samples)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace legslam
