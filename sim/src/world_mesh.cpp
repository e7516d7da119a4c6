// Triangle-mesh primitives the world generators build from, and footprints that keep objects apart.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "world_scene.hpp"

namespace legslam::sim {

void TriangleMesh::addBox(const Eigen::Vector3d& c, const Eigen::Vector3d& h, double yaw) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const int base = static_cast<int>(vertices.size());
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
    vertices.push_back((c + R * corner).cast<float>());
  }
  // Two triangles per face; the ray caster does not depend on winding.
  static constexpr int kFaces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : kFaces) {
    triangles.emplace_back(base + f[0], base + f[1], base + f[2]);
    triangles.emplace_back(base + f[0], base + f[2], base + f[3]);
  }
}

void TriangleMesh::addCylinder(const Eigen::Vector3d& base, double radius, double height, int sides) {
  const int b = static_cast<int>(vertices.size());
  for (int i = 0; i < sides; ++i) {
    const double a = 2.0 * M_PI * i / sides;
    const Eigen::Vector3d off(radius * std::cos(a), radius * std::sin(a), 0.0);
    vertices.push_back((base + off).cast<float>());
    vertices.push_back((base + off + Eigen::Vector3d(0, 0, height)).cast<float>());
  }
  vertices.push_back(base.cast<float>());
  vertices.push_back((base + Eigen::Vector3d(0, 0, height)).cast<float>());
  const int bottom = b + 2 * sides, top = bottom + 1;
  for (int i = 0; i < sides; ++i) {
    const int j = (i + 1) % sides;
    triangles.emplace_back(b + 2 * i, b + 2 * j, b + 2 * j + 1);
    triangles.emplace_back(b + 2 * i, b + 2 * j + 1, b + 2 * i + 1);
    triangles.emplace_back(bottom, b + 2 * j, b + 2 * i);
    triangles.emplace_back(top, b + 2 * i + 1, b + 2 * j + 1);
  }
}

void TriangleMesh::addBlob(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, double roughness, int levels,
                           WorldRng& rng) {
  // Icosahedron, then midpoint subdivision projected to the unit sphere.
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
                                    {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  for (auto& x : v) x.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> g;
    g.reserve(f.size() * 4);
    for (const auto& t : f) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      g.emplace_back(t[0], ab, ca);
      g.emplace_back(t[1], bc, ab);
      g.emplace_back(t[2], ca, bc);
      g.emplace_back(ab, bc, ca);
    }
    f = std::move(g);
  }
  const int base = static_cast<int>(vertices.size());
  for (const auto& x : v) {
    const double dent = 1.0 - roughness * rng.uniform();
    vertices.push_back((centre + dent * x.cwiseProduct(radii)).cast<float>());
  }
  for (const auto& t : f) triangles.emplace_back(t + Eigen::Vector3i::Constant(base));
}

void TriangleMesh::addHeightfield(const Terrain& terrain, double x0, double y0, double x1, double y1, double cell) {
  const int nx = static_cast<int>(std::ceil((x1 - x0) / cell)) + 1;
  const int ny = static_cast<int>(std::ceil((y1 - y0) / cell)) + 1;
  const int base = static_cast<int>(vertices.size());
  vertices.reserve(vertices.size() + static_cast<size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x = x0 + i * cell, y = y0 + j * cell;
      vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(terrain.height(x, y)));
    }
  }
  triangles.reserve(triangles.size() + 2 * static_cast<size_t>(nx - 1) * (ny - 1));
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = base + j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      triangles.emplace_back(a, b, d);
      triangles.emplace_back(a, d, c);
    }
  }
}

bool Footprint::overlaps(const Footprint& o, double clearance) const {
  // Separating axis test on the four edge normals of the two rectangles.
  const Eigen::Vector2d axes[4] = {{std::cos(yaw), std::sin(yaw)},
                                   {-std::sin(yaw), std::cos(yaw)},
                                   {std::cos(o.yaw), std::sin(o.yaw)},
                                   {-std::sin(o.yaw), std::cos(o.yaw)}};
  auto radius = [](const Footprint& f, const Eigen::Vector2d& axis) {
    const Eigen::Vector2d u(std::cos(f.yaw), std::sin(f.yaw)), v(-std::sin(f.yaw), std::cos(f.yaw));
    return f.half.x() * std::abs(u.dot(axis)) + f.half.y() * std::abs(v.dot(axis));
  };
  const Eigen::Vector2d d = o.centre - centre;
  for (const auto& axis : axes) {
    if (std::abs(d.dot(axis)) > radius(*this, axis) + radius(o, axis) + clearance) return false;
  }
  return true;
}

double Footprint::distanceTo(const std::vector<Eigen::Vector2d>& loop) const {
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), v(-std::sin(yaw), std::cos(yaw));
  double best = 1e300;
  for (const auto& p : loop) {
    const Eigen::Vector2d d = p - centre;
    const double ex = std::max(0.0, std::abs(d.dot(u)) - half.x());
    const double ey = std::max(0.0, std::abs(d.dot(v)) - half.y());
    best = std::min(best, std::hypot(ex, ey));
  }
  return best;
}

std::pair<double, double> Footprint::heightRange(const Terrain& terrain) const {
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), v(-std::sin(yaw), std::cos(yaw));
  double lo = 1e300, hi = -1e300;
  for (int i = -1; i <= 1; ++i) {
    for (int j = -1; j <= 1; ++j) {
      const Eigen::Vector2d p = centre + i * half.x() * u + j * half.y() * v;
      const double h = terrain.height(p.x(), p.y());
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  }
  return {lo, hi};
}

}  // namespace legslam::sim
