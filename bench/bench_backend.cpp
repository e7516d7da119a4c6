// Back-end benchmarks: one keyframe update (fixed-lag window solve) of both lanes as the graph grows,
// the final whole-graph solve, and IMU preintegration.
//   build/bench/legslam_bench --benchmark_filter='Backend|Preintegration'
#include <benchmark/benchmark.h>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/imu/preintegration.hpp"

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
  s.addKinematicNode(k, x);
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
