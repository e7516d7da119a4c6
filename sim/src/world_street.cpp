// Street furniture shared by the built-up worlds (factory, city): warehouse blocks with repeating facades and
// lamp posts.
#include <Eigen/Geometry>
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {

void addLocalBox(TriangleMesh& mesh, const Eigen::Vector2d& centre, double yaw, const Eigen::Vector3d& local,
                 const Eigen::Vector3d& half) {
  const Eigen::Vector2d xy = centre + Eigen::Rotation2Dd(yaw) * local.head<2>();
  mesh.addBox({xy.x(), xy.y(), local.z()}, half, yaw);
}

void addWarehouse(TriangleMesh& mesh, const Footprint& fp, double side, double base, double top,
                  double pillar_spacing) {
  const double len = 2 * fp.half.x(), depth = 2 * fp.half.y(), h = top - base;
  addLocalBox(mesh, fp.centre, fp.yaw, {0, 0, base + h / 2}, {fp.half.x(), fp.half.y(), h / 2});
  const double face = -side * depth / 2;  // local y of the street-facing facade
  const double out = -side;               // local y direction pointing to the street
  // Pillars at a regular spacing: the repetitive facade that makes along-street matching ambiguous.
  const int pillars = static_cast<int>(len / pillar_spacing);
  for (int k = 0; k <= pillars; ++k) {
    const double x = -len / 2 + (len - pillars * pillar_spacing) / 2 + k * pillar_spacing;
    addLocalBox(mesh, fp.centre, fp.yaw, {x, face + out * 0.2, base + h / 2}, {0.3, 0.2, h / 2});
  }
  for (double z : {3.5, 7.5, 11.5}) {  // window ledges
    if (base + z + 1.0 > top) break;
    addLocalBox(mesh, fp.centre, fp.yaw, {0, face + out * 0.1, base + z}, {len / 2, 0.1, 0.12});
  }
  addLocalBox(mesh, fp.centre, fp.yaw, {0, face + out * 0.15, top - 0.4}, {len / 2 + 0.15, 0.15, 0.4});
}

void addLampPost(TriangleMesh& mesh, const Terrain& terrain, const Eigen::Vector2d& p, double yaw_to_street) {
  const double g = terrain.height(p.x(), p.y());
  mesh.addCylinder({p.x(), p.y(), g - 0.3}, 0.1, 8.3, 8);
  const Eigen::Vector2d arm = p + 0.7 * Eigen::Vector2d(std::cos(yaw_to_street), std::sin(yaw_to_street));
  mesh.addBox({arm.x(), arm.y(), g + 7.9}, {0.7, 0.08, 0.08}, yaw_to_street);
}

}  // namespace legslam::sim
