// Registration of real scans: small_gicp's pair against its ground truth, and three KITTI 00 scans against
// the independent registrations described in shared/data/README.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "legslam/core/lidar/feature_extractor.hpp"
#include "legslam/core/lidar/scan_matcher.hpp"
#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {
namespace {

const std::string kData = LEGSLAM_DATA_DIR;

// KITTI velodyne .bin: float32 x y z intensity per point.
std::vector<Eigen::Vector3f> readKittiBin(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  std::vector<float> raw;
  in.seekg(0, std::ios::end);
  raw.resize(static_cast<size_t>(in.tellg()) / sizeof(float));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size() * sizeof(float)));
  std::vector<Eigen::Vector3f> pts(raw.size() / 4);
  for (size_t i = 0; i < pts.size(); ++i) pts[i] = Eigen::Vector3f(raw[4 * i], raw[4 * i + 1], raw[4 * i + 2]);
  return pts;
}

// Binary little-endian PLY with float properties, x y z first.
std::vector<Eigen::Vector3f> readPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  std::string line;
  size_t count = 0, properties = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "element") {
      std::string name;
      ls >> name >> count;
    } else if (word == "property") {
      std::string type;
      ls >> type;
      EXPECT_EQ(type, "float") << path;
      ++properties;
    } else if (word == "format") {
      std::string format;
      ls >> format;
      EXPECT_EQ(format, "binary_little_endian") << path;
    } else if (word == "end_header") {
      break;
    }
  }
  std::vector<float> raw(count * properties);
  in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size() * sizeof(float)));
  EXPECT_TRUE(in.good()) << path;
  std::vector<Eigen::Vector3f> pts(count);
  for (size_t i = 0; i < count; ++i)
    pts[i] = Eigen::Vector3f(raw[properties * i], raw[properties * i + 1], raw[properties * i + 2]);
  return pts;
}

Pose3 readMatrix4(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) in >> m(r, c);
  return Pose3(Eigen::Matrix3d(m.topLeftCorner<3, 3>()), Eigen::Vector3d(m.topRightCorner<3, 1>()));
}

double angleDeg(const Eigen::Quaterniond& q) { return so3::log(q).norm() * 180.0 / M_PI; }

TEST(RealRegistration, SmallGicpPairMatchesGroundTruth) {
  const auto source = readPly(kData + "/small_gicp/source.ply");
  const auto target = readPly(kData + "/small_gicp/target.ply");
  const Pose3 truth = readMatrix4(kData + "/small_gicp/T_target_source.txt");
  ASSERT_GT(source.size(), 60000u);
  ASSERT_GT(target.size(), 60000u);
  const MatchResult r = registerUnorganized(source, target, Pose3::identity());
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.converged);
  const Pose3 err = truth.inverse() * r.pose;
  EXPECT_LT(angleDeg(err.q), 0.5);
  EXPECT_LT(err.t.norm(), 0.05);
  std::cout << "small_gicp: rotation error " << angleDeg(err.q) << " deg, translation error " << err.t.norm()
            << " m, iterations " << r.iterations << ", plane matches " << r.plane_matches << "\n";
}

class KittiRegistration : public ::testing::Test {
 protected:
  static std::vector<Eigen::Vector3f> scan(int i) {
    // The HDL-64 on KITTI's car: returns closer than 3 m are mostly the car itself.
    return cropRange(readKittiBin(kData + "/kitti00/00000" + std::to_string(i) + ".bin"), 3.0, 100.0);
  }
  // T_a_b: pose of scan b in scan a's frame.
  static MatchResult registerScans(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                                   const Pose3& initial = Pose3::identity()) {
    return registerUnorganized(b, a, initial);
  }
};

TEST_F(KittiRegistration, ConsecutiveScansAndComposition) {
  const auto s0 = scan(0), s1 = scan(1), s2 = scan(2);
  ASSERT_GT(s0.size(), 100000u);
  const MatchResult r01 = registerScans(s0, s1), r12 = registerScans(s1, s2), r02 = registerScans(s0, s2);
  ASSERT_TRUE(r01.ok && r12.ok && r02.ok);
  EXPECT_TRUE(r01.converged);
  // Scan 1 lies about 0.69 m ahead of scan 0 (two independent registrations: 0.687 and 0.70 m), yaw < 0.2 deg.
  EXPECT_NEAR(r01.pose.t.norm(), 0.69, 0.03);
  EXPECT_GT(r01.pose.t.x(), 0.6);
  EXPECT_LT(std::abs(yawOf(r01.pose.q)) * 180 / M_PI, 0.2);
  // 0->2 agrees with 0->1 composed with 1->2.
  const Pose3 composed = r01.pose * r12.pose;
  EXPECT_LT((composed.t - r02.pose.t).norm(), 0.02);
  EXPECT_LT(angleDeg(composed.q.conjugate() * r02.pose.q), 0.1);
  std::cout << "kitti 0->1 t = " << r01.pose.t.transpose() << " yaw " << yawOf(r01.pose.q) * 180 / M_PI
            << " deg; 0->2 vs composed: " << (composed.t - r02.pose.t).norm() << " m\n";
}

// The organized LOAM path on the same scans: rings from elevation (the .bin has none), edge and planar
// features, a feature map of the earlier scan, edge + plane matching; with and without map surfels.
TEST_F(KittiRegistration, LoamFeaturesWithRingsFromElevation) {
  LidarModel hdl64;  // KITTI's Velodyne HDL-64E: 64 beams from about +2 to -24.8 deg, ~2000 firings per turn
  hdl64.rings = 64;
  hdl64.columns = 2048;
  hdl64.vertical_fov_min_deg = -24.8;
  hdl64.vertical_fov_max_deg = 2.0;
  hdl64.min_range = 3.0;
  const FeatureExtractor extractor(hdl64, FeatureConfig{});
  std::vector<FeatureCloud> f;
  for (int i = 0; i < 3; ++i) {
    Scan s;
    for (const auto& p : readKittiBin(kData + "/kitti00/00000" + std::to_string(i) + ".bin"))
      s.points.push_back({p.x(), p.y(), p.z(), 0.f, 0.f, 0});
    f.push_back(extractor.extract(s));
    EXPECT_GT(f.back().edges.size(), 500u);
    EXPECT_GT(f.back().planes.size(), 2000u);
    EXPECT_GT(f.back().masked_points, 1000u);
  }
  const MatcherConfig cfg;
  for (const bool surfels : {false, true}) {
    SCOPED_TRACE(surfels ? "map surfels" : "plane fit per feature");
    auto mapOf = [&](const FeatureCloud& c) {
      LocalMap map;
      map.build(c.edges, c.planes);
      if (surfels) map.computePlaneSurfels(cfg.knn, cfg.max_neighbor_dist, cfg.plane_fit);
      return map;
    };
    const LocalMap m0 = mapOf(f[0]), m1 = mapOf(f[1]);
    const ScanMatcher matcher(cfg);
    const MatchResult r01 = matcher.match(f[1], m0, Pose3::identity());
    const MatchResult r12 = matcher.match(f[2], m1, Pose3::identity());
    const MatchResult r02 = matcher.match(f[2], m0, Pose3::identity());
    ASSERT_TRUE(r01.ok && r12.ok && r02.ok);
    EXPECT_TRUE(r01.converged);
    EXPECT_FALSE(r01.degenerate);
    EXPECT_GT(r01.edge_matches, 300);
    EXPECT_NEAR(r01.pose.t.norm(), 0.69, 0.03);
    EXPECT_LT(std::abs(yawOf(r01.pose.q)) * 180 / M_PI, 0.2);
    const Pose3 composed = r01.pose * r12.pose;
    EXPECT_LT((composed.t - r02.pose.t).norm(), 0.02);
    std::cout << (surfels ? "surfels" : "per-feature") << ": kitti features 0->1 t = " << r01.pose.t.transpose()
              << " yaw " << yawOf(r01.pose.q) * 180 / M_PI << " deg; 0->2 vs composed "
              << (composed.t - r02.pose.t).norm() << " m\n";
  }
}

}  // namespace
}  // namespace legslam
