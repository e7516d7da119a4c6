// The `city` world: a ~400 m loop around one city block on level streets, the most repetitive street scene in
// the simulator. Every building is the same module (30 m long, 15 m tall, pillars exactly every 5 m, window
// ledges, a parapet) with 4 m alleys between modules; lamp posts stand every 15 m on both kerbs and cars are
// parked nose to tail along them, a few places left empty. Crossroads at the block's four corners are what
// tells one stretch of street from another. A loop closure or revisit that registers one module, one pillar
// or one lamp spacing off is wrong by exactly that: the world for testing that they are not fooled.
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {
namespace {

constexpr double kFullLength = 400.0;
constexpr double kSetback = 8.0;         ///< m, street half width: facades this far from the centreline
constexpr double kCrossroads = 12.0;     ///< m from a corner kept free of buildings (the cross street)
constexpr double kModuleLength = 30.0, kModuleDepth = 20.0, kModuleHeight = 15.0, kAlley = 4.0;
constexpr double kPillarSpacing = 5.0;
constexpr double kLampSpacing = 15.0, kLampOffset = 6.5;
constexpr double kCarSpacing = 6.0, kCarOffset = 5.2;

}  // namespace

WorldDescription buildCity(const WorldConfig& config) {
  WorldRng rng(config.seed ^ 0xC17Bu);
  const double target = config.length_m > 0 ? config.length_m : kFullLength;
  WorldDescription w;
  w.name = "city";
  // A rectangle, counter-clockwise, so that the block is on the robot's left; starting mid-way along the
  // first edge, at the origin, heading +x.
  const double aspect = rng.uniform(1.4, 1.8);
  double H = target / (2.0 * (1.0 + aspect)), scale = 1.0;
  std::vector<Eigen::Vector2d> corners, dense;
  for (int iter = 0; iter < 4; ++iter) {  // corner rounding shortens the loop a little: refine the scale
    const double h = H * scale, half_w = 0.5 * aspect * h;
    corners = {{-half_w, 0}, {half_w, 0}, {half_w, h}, {-half_w, h}};
    dense = roundedPolygon(corners, 6.0);
    scale *= target / polylineLength(dense);
  }
  w.loop = resampleClosed(dense, 0.5);
  normalizeStart(w.loop);
  // Level streets: a gentle 0.3 % slope, no relief.
  const double slope_dir = rng.uniform(0, 2 * M_PI);
  w.terrain.slope = 0.003 * Eigen::Vector2d(std::cos(slope_dir), std::sin(slope_dir));
  w.terrain.zeroAtOrigin();
  addGround(w, 60.0, 1.0);

  TriangleMesh& buildings = w.mesh(Material::kBuilding);
  TriangleMesh& objects = w.mesh(Material::kObject);
  std::vector<Footprint> placed;
  auto isFree = [&](const Footprint& fp) {
    for (const auto& o : placed) {
      if (fp.overlaps(o, 1.0)) return false;
    }
    return true;
  };
  for (size_t e = 0; e < corners.size(); ++e) {
    const Eigen::Vector2d a = corners[e], b = corners[(e + 1) % corners.size()];
    const double edge = (b - a).norm();
    const Eigen::Vector2d d = (b - a) / edge, left(-d.y(), d.x());
    const double yaw = std::atan2(d.y(), d.x());
    for (double side : {1.0, -1.0}) {  // +1: the block inside the loop, -1: the blocks across the street
      // Modules from one crossroads to the next; a half module where a whole one does not fit.
      for (double u = kCrossroads; u < edge - kCrossroads;) {
        bool built = false;
        for (const double len : {kModuleLength, 0.5 * kModuleLength}) {
          if (u + len > edge - kCrossroads) continue;
          const Footprint fp{a + d * (u + len / 2) + side * left * (kSetback + kModuleDepth / 2),
                             {len / 2, kModuleDepth / 2}, yaw};
          if (!isFree(fp)) continue;
          const auto [zlo, zhi] = fp.heightRange(w.terrain);
          addWarehouse(buildings, fp, side, zlo - 0.5, zhi + kModuleHeight, kPillarSpacing);
          placed.push_back(fp);
          u += len + kAlley;
          built = true;
          break;
        }
        if (!built) u += kAlley;
      }
      for (double u = kCrossroads; u <= edge - kCrossroads; u += kLampSpacing) {
        const Eigen::Vector2d p = a + d * u + side * left * kLampOffset;
        addLampPost(objects, w.terrain, p, std::atan2(-side * left.y(), -side * left.x()));
      }
      // Parked cars (4.4 x 1.8 x 1.45 m), about one place in six empty.
      for (double u = kCrossroads + 1.0; u <= edge - kCrossroads - 1.0; u += kCarSpacing) {
        if (rng.bernoulli(0.17)) continue;
        const Eigen::Vector2d p = a + d * (u + 1.5) + side * left * kCarOffset;
        const double g = w.terrain.height(p.x(), p.y());
        objects.addBox({p.x(), p.y(), g + 0.2 + 0.5}, {2.2, 0.9, 0.5}, yaw);          // body
        objects.addBox({p.x(), p.y(), g + 1.2 + 0.22}, {1.2, 0.8, 0.22}, yaw);        // cabin
      }
    }
  }
  return w;
}

}  // namespace legslam::sim
