#pragma once
// A tiny ray caster for LiDAR tests: axis-aligned solid boxes and infinite planes, scanned by a spinning
// multi-beam sensor (LidarModel geometry), optionally while moving.
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "legslam/core/lidar/lidar_model.hpp"
#include "legslam/core/math/pose3.hpp"
#include "legslam/core/measurements.hpp"

namespace legslam::test {

struct Box {
  Eigen::Vector3d lo, hi;
};
struct Plane {  // n . x = d
  Eigen::Vector3d n;
  double d;
};

struct Scene {
  std::vector<Box> boxes;
  std::vector<Plane> planes;

  /// Distance along the unit ray o + s u to the first hit, or +inf.
  double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& u) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Plane& p : planes) {
      const double den = p.n.dot(u);
      if (std::abs(den) < 1e-12) continue;
      const double s = (p.d - p.n.dot(o)) / den;
      if (s > 1e-9 && s < best) best = s;
    }
    for (const Box& b : boxes) {
      double t0 = 0, t1 = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int a = 0; a < 3 && !miss; ++a) {
        if (std::abs(u[a]) < 1e-12) {
          miss = o[a] < b.lo[a] || o[a] > b.hi[a];
          continue;
        }
        double s0 = (b.lo[a] - o[a]) / u[a], s1 = (b.hi[a] - o[a]) / u[a];
        if (s0 > s1) std::swap(s0, s1);
        t0 = std::max(t0, s0);
        t1 = std::min(t1, s1);
        miss = t0 > t1;
      }
      if (!miss && t0 > 1e-9 && t0 < best) best = t0;
    }
    return best;
  }
};

/// Unit direction of (ring, column) in the sensor frame, consistent with columnFromAzimuth.
inline Eigen::Vector3d beamDirection(const LidarModel& m, int ring, double column) {
  const double el = (m.vertical_fov_min_deg + (m.vertical_fov_max_deg - m.vertical_fov_min_deg) * ring /
                                                  std::max(1, m.rings - 1)) * M_PI / 180.0;
  const double az = M_PI - column * 2.0 * M_PI / m.columns;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

/// Scans the scene. Column c is fired at time c / (columns * rate); T_world_sensor_at(dt) gives the sensor pose.
inline Scan scanScene(const Scene& scene, const LidarModel& m, const std::function<Pose3(double)>& T_world_sensor_at,
                      double stamp = 0.0) {
  Scan scan;
  scan.stamp = stamp;
  scan.has_ring = true;
  scan.has_time = true;
  for (int c = 0; c < m.columns; ++c) {
    const double dt = double(c) / (m.columns * m.scan_rate_hz);
    const Pose3 T = T_world_sensor_at(dt);
    for (int r = 0; r < m.rings; ++r) {
      const Eigen::Vector3d u_s = beamDirection(m, r, c);
      const double s = scene.cast(T.t, T.q * u_s);
      if (!std::isfinite(s) || s > m.max_range) continue;
      const Eigen::Vector3d p = u_s * s;  // in the sensor frame at dt
      LidarPoint lp;
      lp.x = float(p.x());
      lp.y = float(p.y());
      lp.z = float(p.z());
      lp.time = float(dt);
      lp.ring = uint16_t(r);
      scan.points.push_back(lp);
    }
  }
  return scan;
}

inline Scan scanScene(const Scene& scene, const LidarModel& m, const Pose3& T_world_sensor) {
  return scanScene(scene, m, [&](double) { return T_world_sensor; });
}

/// A 45 m x 33 m room with five boxes: no two poses in it look alike.
inline Scene roomWithBoxes() {
  Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), -1.0});
  scene.planes.push_back({Eigen::Vector3d::UnitX(), 25.0});
  scene.planes.push_back({-Eigen::Vector3d::UnitX(), 20.0});
  scene.planes.push_back({Eigen::Vector3d::UnitY(), 18.0});
  scene.planes.push_back({-Eigen::Vector3d::UnitY(), 15.0});
  scene.boxes.push_back({Eigen::Vector3d(10, 4, -1), Eigen::Vector3d(12, 6, 3)});
  scene.boxes.push_back({Eigen::Vector3d(-9, -7, -1), Eigen::Vector3d(-6, -5, 1)});
  scene.boxes.push_back({Eigen::Vector3d(3, -12, -1), Eigen::Vector3d(5, -9, 4)});
  scene.boxes.push_back({Eigen::Vector3d(-14, 6, -1), Eigen::Vector3d(-12, 9, 2)});
  scene.boxes.push_back({Eigen::Vector3d(16, -5, -1), Eigen::Vector3d(17, -4, 5)});
  return scene;
}

/// A long hall with a pillar every 4 m on both sides: every 4 m along x looks the same.
inline Scene pillarHall(double spacing = 4.0) {
  Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), -1.0});
  scene.planes.push_back({Eigen::Vector3d::UnitY(), 6.0});
  scene.planes.push_back({-Eigen::Vector3d::UnitY(), 6.0});
  for (int i = -40; i <= 40; ++i) {
    for (double y : {-3.0, 3.0}) {
      scene.boxes.push_back(
          {Eigen::Vector3d(spacing * i - 0.2, y - 0.2, -1), Eigen::Vector3d(spacing * i + 0.2, y + 0.2, 3)});
    }
  }
  return scene;
}

/// The pillar hall as a street: the same pillars every 4 m, plus what tells one stretch of a real street from
/// the next: lamp posts every 14 m on one side and two parked cars on the other.
inline Scene repetitiveStreet() {
  Scene scene = pillarHall();
  for (int i = -5; i <= 5; ++i) {
    const double x = 14.0 * i + 1.0;
    scene.boxes.push_back({Eigen::Vector3d(x - 0.1, -4.6, -1), Eigen::Vector3d(x + 0.1, -4.4, 4)});
  }
  for (double x : {-9.5, 21.0}) {
    scene.boxes.push_back({Eigen::Vector3d(x - 2.2, 4.0, -1), Eigen::Vector3d(x + 2.2, 5.6, 0.4)});
  }
  return scene;
}

/// A pose from a position and yaw / roll / pitch in degrees (R = Rz(yaw) Ry(pitch) Rx(roll)).
inline Pose3 poseXYZYaw(double x, double y, double z, double yaw_deg, double roll_deg = 0, double pitch_deg = 0) {
  const double d = M_PI / 180.0;
  return {quaternionFromRpy(Eigen::Vector3d(roll_deg * d, pitch_deg * d, yaw_deg * d)), Eigen::Vector3d(x, y, z)};
}

}  // namespace legslam::test
