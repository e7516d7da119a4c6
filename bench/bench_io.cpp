// Micro benchmark of the bag reader's point-cloud decoding: one 16-ring x 1800-column sweep in the layout
// Velodyne drivers (and `legslam sim`) write (x, y, z, intensity float32, ring uint16, time float32), with a
// tenth of the returns missing (NaN), as organized clouds carry them.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "legslam/io/pointcloud2.hpp"

namespace legslam::io {
namespace {

constexpr uint32_t kPointStep = 22;

std::vector<uint8_t> velodyneSweep(uint32_t points) {
  std::vector<uint8_t> data(size_t{points} * kPointStep);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> coord(-40.f, 40.f), unit(0.f, 1.f);
  for (uint32_t i = 0; i < points; ++i) {
    uint8_t* p = data.data() + size_t{i} * kPointStep;
    const bool missing = unit(rng) < 0.1f;
    const float xyz[3] = {missing ? std::numeric_limits<float>::quiet_NaN() : coord(rng), coord(rng), coord(rng)};
    const float intensity = 100.f * unit(rng), time = 0.1f * static_cast<float>(i) / static_cast<float>(points);
    const uint16_t ring = static_cast<uint16_t>(i % 16);
    std::memcpy(p, xyz, sizeof(xyz));
    std::memcpy(p + 12, &intensity, 4);
    std::memcpy(p + 16, &ring, 2);
    std::memcpy(p + 18, &time, 4);
  }
  return data;
}

void BM_DecodePointCloud2(benchmark::State& state) {
  const uint32_t width = 16 * 1800;
  const std::vector<PointFieldDesc> fields = {
      {"x", 0, kPointFloat32, 1},          {"y", 4, kPointFloat32, 1},     {"z", 8, kPointFloat32, 1},
      {"intensity", 12, kPointFloat32, 1}, {"ring", 16, kPointUint16, 1}, {"time", 18, kPointFloat32, 1}};
  const std::vector<uint8_t> data = velodyneSweep(width);
  for (auto _ : state) {
    const Scan scan = decodePointCloud2(fields, data.data(), data.size(), width, 1, kPointStep,
                                        width * kPointStep, false, 1000.0, "bench");
    benchmark::DoNotOptimize(scan.points.data());
  }
  state.SetItemsProcessed(state.iterations() * width);
}
BENCHMARK(BM_DecodePointCloud2)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace legslam::io
