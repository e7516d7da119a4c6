// Micro benchmarks of the LiDAR front end on a ray-cast 16-ring x 1800-column scan of a room with boxes:
// deskewing, feature extraction, voxel downsampling, kd-tree build and 5-NN search (against a voxel-hash
// alternative, to justify the choice of nanoflann), one scan-to-map solve and the whole per-scan pipeline.
#include <benchmark/benchmark.h>
#include <tsl/robin_map.h>

#include <random>

#include "../tests/core/test_lidar_scene.hpp"
#include "legslam/core/lidar/deskew.hpp"
#include "legslam/core/lidar/feature_extractor.hpp"
#include "legslam/core/lidar/scan_matcher.hpp"
#include "legslam/core/lidar/voxel_grid.hpp"
#include "legslam/core/lidar/voxel_submap.hpp"

namespace legslam {
namespace {

test::Scene benchScene() {
  test::Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), -0.6});  // a legged robot's sensor, 0.6 m above ground
  scene.planes.push_back({Eigen::Vector3d::UnitX(), 35.0});
  scene.planes.push_back({-Eigen::Vector3d::UnitX(), 30.0});
  scene.planes.push_back({Eigen::Vector3d::UnitY(), 25.0});
  scene.planes.push_back({-Eigen::Vector3d::UnitY(), 20.0});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-25, 25), size(0.5, 3), height(0.5, 6);
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d lo(pos(rng), pos(rng), -0.6);
    if (lo.head<2>().norm() < 4) continue;
    scene.boxes.push_back({lo, lo + Eigen::Vector3d(size(rng), size(rng), height(rng))});
  }
  return scene;
}

struct Fixture {
  LidarModel model;
  test::Scene scene = benchScene();
  FeatureExtractor extractor{model, FeatureConfig{}};
  Pose3 truth{Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(0.7, 0.2, 0.0)};
  std::function<Pose3(double)> motion = constantVelocityMotion(Eigen::Vector3d(0.05, -0.1, 0.5),
                                                              Eigen::Vector3d(1.0, 0.1, 0.05));
  Scan raw;     // scanned while moving
  Scan still;   // scanned at rest at truth
  LocalMap map;          // plane fit per feature (LIO-SAM)
  LocalMap surfel_map;   // the same points with precomputed plane surfels
  Fixture() {
    raw = test::scanScene(scene, model, [&](double dt) { return truth * motion(dt); });
    still = test::scanScene(scene, model, truth);
    std::vector<Eigen::Vector3f> edges, planes;
    // Keyframes of a walking robot: varying height, roll and pitch, so the map's rings do not all lie at the
    // scan's ring heights (a map from one height makes a scan taken at that height match too well).
    std::vector<Pose3> keyframes;
    for (int k = 0; k < 6; ++k) {
      const Eigen::Quaterniond q(Eigen::AngleAxisd(0.02 * k, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0.01 * ((k % 3) - 1), Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.01 * ((k % 2) ? 1 : -1), Eigen::Vector3d::UnitX()));
      keyframes.emplace_back(q, Eigen::Vector3d(0.3 * k, 0.05 * k, 0.03 * ((k % 3) - 1)));
    }
    for (const Pose3& T : keyframes) {
      const FeatureCloud f = extractor.extract(test::scanScene(scene, model, T));
      for (const auto& p : f.edges) edges.push_back((T * p.cast<double>()).cast<float>());
      for (const auto& p : f.planes) planes.push_back((T * p.cast<double>()).cast<float>());
    }
    map.build(voxelDownsample(edges, 0.2), voxelDownsample(planes, 0.4));
    surfel_map.build(map.edges(), map.planes());
    const MatcherConfig cfg;
    surfel_map.computePlaneSurfels(cfg.knn, cfg.max_neighbor_dist, cfg.plane_fit);
  }
};


// Typical IMU-predicted initial guess: 5 cm and 0.5 deg off.
Pose3 initialGuess(const Pose3& truth) {
  Vector6d xi;
  xi << 0.005, -0.004, 0.006, 0.04, -0.03, 0.01;
  return truth.retract(xi);
}

void BM_Deskew(benchmark::State& state) {
  const Fixture f;
  for (auto _ : state) {
    Scan s = f.raw;
    deskewScan(s, f.motion);
    benchmark::DoNotOptimize(s.points.data());
  }
  state.counters["points"] = double(f.raw.points.size());
}
BENCHMARK(BM_Deskew)->Unit(benchmark::kMillisecond);

void BM_FeatureExtraction(benchmark::State& state) {
  const Fixture f;
  FeatureCloud out;
  for (auto _ : state) {
    out = f.extractor.extract(f.still);
    benchmark::DoNotOptimize(out.planes.data());
  }
  state.counters["points"] = double(f.still.points.size());
  state.counters["edges"] = double(out.edges.size());
  state.counters["planes"] = double(out.planes.size());
}
BENCHMARK(BM_FeatureExtraction)->Unit(benchmark::kMillisecond);

std::vector<Eigen::Vector3f> mapPoints(size_t n, unsigned seed = 5) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-40.f, 40.f), h(-1.f, 5.f);
  std::vector<Eigen::Vector3f> pts(n);
  for (auto& p : pts) p = Eigen::Vector3f(u(rng), u(rng), h(rng));
  return pts;
}

void BM_VoxelDownsample(benchmark::State& state) {
  const auto pts = mapPoints(static_cast<size_t>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(voxelDownsample(pts, 0.4).data());
}
BENCHMARK(BM_VoxelDownsample)->Arg(30000)->Arg(120000)->Unit(benchmark::kMillisecond);

void BM_KdTreeBuild(benchmark::State& state) {
  const auto pts = mapPoints(static_cast<size_t>(state.range(0)));
  for (auto _ : state) {
    PointIndex index;
    index.build(pts);
    benchmark::DoNotOptimize(&index);
  }
}
BENCHMARK(BM_KdTreeBuild)->Arg(20000)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_KdTreeKnn5(benchmark::State& state) {
  const auto pts = mapPoints(static_cast<size_t>(state.range(0)));
  PointIndex index;
  index.build(pts);
  const auto queries = mapPoints(1000);
  Neighbors nb;
  for (auto _ : state) {
    for (const auto& q : queries) {
      index.knn(q, 5, &nb);
      benchmark::DoNotOptimize(nb.index.data());
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(queries.size()));
}
BENCHMARK(BM_KdTreeKnn5)->Arg(20000)->Arg(100000);

// The alternative: a voxel hash (1 m cells, the neighbour radius) searched over the 27 surrounding cells.
class VoxelHashIndex {
 public:
  explicit VoxelHashIndex(const std::vector<Eigen::Vector3f>& pts) : pts_(pts) {
    for (uint32_t i = 0; i < pts_.size(); ++i) cells_[key(cell(pts_[i]))].push_back(i);
  }
  void knn(const Eigen::Vector3f& q, int k, Neighbors* out) const {
    out->count = 0;
    const Eigen::Vector3i c = cell(q);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (uint32_t i : it->second) {
            const float d = (pts_[i] - q).squaredNorm();
            if (out->count == k && d >= out->sq_dist[k - 1]) continue;
            int j = out->count < k ? out->count++ : k - 1;
            for (; j > 0 && out->sq_dist[j - 1] > d; --j) {
              out->sq_dist[j] = out->sq_dist[j - 1];
              out->index[j] = out->index[j - 1];
            }
            out->sq_dist[j] = d;
            out->index[j] = i;
          }
        }
  }

 private:
  static Eigen::Vector3i cell(const Eigen::Vector3f& p) { return p.array().floor().cast<int>(); }
  static uint64_t key(const Eigen::Vector3i& c) {
    return (uint64_t(uint32_t(c.x()) & 0x1FFFFF) << 42) | (uint64_t(uint32_t(c.y()) & 0x1FFFFF) << 21) |
           uint64_t(uint32_t(c.z()) & 0x1FFFFF);
  }
  struct Hash {
    size_t operator()(uint64_t k) const {
      k ^= k >> 33;
      k *= 0xff51afd7ed558ccdULL;
      return size_t(k ^ (k >> 33));
    }
  };
  const std::vector<Eigen::Vector3f>& pts_;
  tsl::robin_map<uint64_t, std::vector<uint32_t>, Hash> cells_;
};

void BM_VoxelHashBuild(benchmark::State& state) {
  const auto pts = mapPoints(static_cast<size_t>(state.range(0)));
  for (auto _ : state) {
    VoxelHashIndex index(pts);
    benchmark::DoNotOptimize(&index);
  }
}
BENCHMARK(BM_VoxelHashBuild)->Arg(20000)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_VoxelHashKnn5(benchmark::State& state) {
  const auto pts = mapPoints(static_cast<size_t>(state.range(0)));
  const VoxelHashIndex index(pts);
  const auto queries = mapPoints(1000);
  Neighbors nb;
  for (auto _ : state) {
    for (const auto& q : queries) {
      index.knn(q, 5, &nb);
      benchmark::DoNotOptimize(nb.index.data());
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(queries.size()));
}
BENCHMARK(BM_VoxelHashKnn5)->Arg(20000)->Arg(100000);

void BM_ScanToMap(benchmark::State& state) {
  const Fixture f;
  const FeatureCloud features = f.extractor.extract(f.still);
  MatcherConfig cfg;
  cfg.steps_per_association = static_cast<int>(state.range(0));
  cfg.threads = static_cast<int>(state.range(1));
  const LocalMap& map = state.range(2) ? f.surfel_map : f.map;
  const ScanMatcher matcher(cfg);
  const Pose3 initial = initialGuess(f.truth);
  MatchResult r;
  for (auto _ : state) {
    r = matcher.match(features, map, initial);
    benchmark::DoNotOptimize(&r);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["matches"] = r.edge_matches + r.plane_matches;
  state.counters["err_mm"] = 1000 * (r.pose.t - f.truth.t).norm();
}
// Arguments: Gauss-Newton steps per neighbour search, threads, map surfels (0 = plane fit per feature).
BENCHMARK(BM_ScanToMap)
    ->Args({1, 1, 0})
    ->Args({4, 1, 0})
    ->Args({4, 2, 0})
    ->Args({1, 1, 1})
    ->Args({4, 1, 1})
    ->Unit(benchmark::kMillisecond);

void BM_ComputePlaneSurfels(benchmark::State& state) {
  const Fixture f;
  const MatcherConfig cfg;
  LocalMap map;
  for (auto _ : state) {
    state.PauseTiming();
    map.build(f.map.edges(), f.map.planes());
    state.ResumeTiming();
    map.computePlaneSurfels(cfg.knn, cfg.max_neighbor_dist, cfg.plane_fit);
  }
  state.counters["map_planes"] = double(f.map.planeCount());
}
BENCHMARK(BM_ComputePlaneSurfels)->Unit(benchmark::kMillisecond);

// A submap of 50 keyframes' plane features (3000 points each) after one new keyframe, with the 15 keyframes
// of the smoother's window moved: merged and downsampled afresh (0) or kept as voxel sums (1, VoxelSubmap).
void BM_SubmapUpdate(benchmark::State& state) {
  constexpr int kKeyframes = 50, kWindow = 15;
  std::vector<std::vector<Eigen::Vector3f>> clouds;
  for (int k = 0; k <= kKeyframes; ++k) clouds.push_back(mapPoints(3000, 100 + k));
  auto pose = [](int k, double wiggle) {
    return Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * k + wiggle, Eigen::Vector3d::UnitZ())),
                 Eigen::Vector3d(1.0 * k, 0.1 * k + wiggle, 0.0));
  };
  VoxelSubmap submap(0.4);
  for (int k = 0; k < kKeyframes; ++k) submap.add(k, clouds[k], pose(k, 0.0));
  int round = 0;
  for (auto _ : state) {
    const double wiggle = 1e-3 * (++round % 7);
    std::vector<Eigen::Vector3f> out;
    if (state.range(0) == 0) {
      std::vector<Eigen::Vector3f> world;
      for (int k = 1; k <= kKeyframes; ++k) {
        const Pose3 T = pose(k, k > kKeyframes - kWindow ? wiggle : 0.0);
        for (const auto& p : clouds[k]) world.push_back((T * p.cast<double>()).cast<float>());
      }
      out = voxelDownsample(world, 0.4);
    } else {
      state.PauseTiming();  // put the submap back to its state before the new keyframe
      submap.remove(kKeyframes, clouds[kKeyframes]);
      submap.add(0, clouds[0], pose(0, 0.0));
      state.ResumeTiming();
      submap.remove(0, clouds[0]);
      for (int k = kKeyframes - kWindow + 1; k < kKeyframes; ++k) submap.move(k, clouds[k], pose(k, wiggle));
      submap.add(kKeyframes, clouds[kKeyframes], pose(kKeyframes, wiggle));
      out = submap.centroids();
    }
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_SubmapUpdate)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_WholePipeline(benchmark::State& state) {
  const Fixture f;
  const LocalMap& map = state.range(0) ? f.surfel_map : f.map;
  const ScanMatcher matcher(MatcherConfig{});
  const Pose3 initial = initialGuess(f.truth);
  MatchResult r;
  for (auto _ : state) {
    Scan s = f.raw;
    deskewScan(s, f.motion);
    const FeatureCloud features = f.extractor.extract(s);
    r = matcher.match(features, map, initial);
    benchmark::DoNotOptimize(&r);
  }
  state.counters["err_mm"] = 1000 * (r.pose.t - f.truth.t).norm();
  state.counters["iterations"] = r.iterations;
  state.counters["converged"] = r.converged;
}
// Argument: map surfels (0 = plane fit per feature). Deskew + features + scan-to-map on one thread.
BENCHMARK(BM_WholePipeline)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace legslam
