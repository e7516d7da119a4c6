// The `park` world: a loop through a public park, where LOAM-style features are scarce. Rolling grass hills
// (about 10 m of relief per 350 m of loop, slopes up to 8 deg), trees lining the path and scattered over the
// lawns (30-50 per 100 m of path) whose open crowns rays partly pass into, a few benches, lamp posts and bike
// racks, one small hut, and people walking beside the path (both ways) and across it. Seeds vary the layout.
#include <algorithm>
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {
namespace {

constexpr double kFullLength = 350.0;
constexpr double kReliefPerLoop = 10.0;  // m of relief along a full-length loop; shorter loops get less
constexpr double kMaxSlope = 0.14;       // 8 deg

/// Broad hills and hollows the path rolls over, smaller mounds, and a grass-scale ripple.
Terrain rollingTerrain(WorldRng& rng, const std::vector<Eigen::Vector2d>& loop, double scale) {
  const double L = polylineLength(loop);
  const double R = L / (2 * M_PI);
  Terrain terrain;
  const double s0 = rng.uniform(0, L);
  for (int k = 0; k < 3; ++k) {  // broad features spread along the loop, alternating up and down
    const LoopFrame f = loopFrameAt(loop, s0 + L * k / 3.0 + rng.uniform(-0.1, 0.1) * L);
    const Eigen::Vector2d c = f.p + f.left * rng.uniform(-0.3, 0.3) * R;
    terrain.hills.push_back({c, (k % 2 == 0 ? 1.0 : -1.0) * rng.uniform(0.7, 1.0), rng.uniform(0.7, 1.2) * R});
  }
  // The broad features set the loop's relief...
  terrain.zeroAtOrigin();
  double zmin = 1e300, zmax = -1e300;
  for (const auto& p : loop) {
    const double z = terrain.height(p.x(), p.y());
    zmin = std::min(zmin, z), zmax = std::max(zmax, z);
  }
  terrain.scaleRelief(kReliefPerLoop * std::min(scale, 1.0) / std::max(zmax - zmin, 1e-6));
  // ... then mounds and dips near the path add the local slopes, and ripples of a mown lawn (a few mm).
  const size_t broad = terrain.hills.size();
  const int mounds = 3 + static_cast<int>(std::lround(4 * scale));
  for (int k = 0; k < mounds; ++k) {
    const LoopFrame f = loopFrameAt(loop, rng.uniform(0, L));
    const Eigen::Vector2d c = f.p + f.left * rng.uniform(-12.0, 12.0);
    terrain.hills.push_back({c, rng.uniform(-0.25, 0.35), rng.uniform(6.0, 12.0)});
  }
  for (int k = 0; k < 3; ++k) {
    const double lambda = rng.uniform(6, 12), dir = rng.uniform(0, 2 * M_PI);
    terrain.waves.push_back({2 * M_PI / lambda * Eigen::Vector2d(std::cos(dir), std::sin(dir)),
                             rng.uniform(0.004, 0.009), rng.uniform(0, 2 * M_PI)});
  }
  // Slopes stay walkable where the robot walks and the LiDAR looks: the mounds flatten first, then everything.
  const auto maxSlope = [&] {
    double m = 0.0;
    for (const auto& p : loop) {
      for (double dx : {-8.0, 0.0, 8.0}) {
        for (double dy : {-8.0, 0.0, 8.0}) m = std::max(m, terrain.gradient(p.x() + dx, p.y() + dy).norm());
      }
    }
    return m;
  };
  for (int k = 0; k < 8 && maxSlope() > kMaxSlope; ++k) {
    for (size_t i = broad; i < terrain.hills.size(); ++i) terrain.hills[i].amplitude *= 0.75;
  }
  const double slope = maxSlope();
  if (slope > kMaxSlope) terrain.scaleRelief(kMaxSlope / slope);
  terrain.zeroAtOrigin();
  return terrain;
}

/// A tree: trunk and one to three open crown blobs around its top, all above the trunk's height (2.2 m and up:
/// crowns may overhang the path, and the robot passes under them).
void addParkTree(WorldDescription& w, WorldRng& rng, const Eigen::Vector2d& p) {
  w.trees.push_back(p);
  const double g = w.terrain.height(p.x(), p.y());
  const double trunk_height = rng.uniform(2.2, 3.4), trunk_radius = rng.uniform(0.1, 0.35);
  const double crown = rng.uniform(1.5, 3.2);
  const int blobs = rng.uniformInt(1, 3);
  double top = g + trunk_height;
  for (int b = 0; b < blobs; ++b) {
    const double r = b == 0 ? crown : crown * rng.uniform(0.5, 0.8);
    const double a = rng.uniform(0, 2 * M_PI), d = b == 0 ? 0.0 : crown * rng.uniform(0.4, 0.8);
    const Eigen::Vector3d radii(r, r * rng.uniform(0.85, 1.15), r * rng.uniform(0.7, 1.0));
    const double z = g + trunk_height + radii.z() + (b == 0 ? 0.0 : rng.uniform(0.0, 0.4) * r);
    w.mesh(Material::kFoliage).addBlob({p.x() + d * std::cos(a), p.y() + d * std::sin(a), z}, radii, 0.2, 2, rng);
    if (b == 0) top = z;
  }
  w.mesh(Material::kTrunk).addCylinder({p.x(), p.y(), g - 0.3}, trunk_radius, top - g + 0.3, 10);
}

/// A lamp post: a pole with a head.
void addLamp(WorldDescription& w, const Eigen::Vector2d& p) {
  const double g = w.terrain.height(p.x(), p.y());
  w.mesh(Material::kObject).addCylinder({p.x(), p.y(), g - 0.3}, 0.07, 4.3, 8);
  w.mesh(Material::kObject).addBox({p.x(), p.y(), g + 4.1}, {0.2, 0.2, 0.15}, 0.0);
}

/// The park's one building: a small hut with a flat roof overhanging its walls, its floor level with the
/// terrain's highest point under it (walls reach down into the slope).
void addHut(WorldDescription& w, WorldRng& rng, Placer& placer) {
  const double L = polylineLength(w.loop);
  for (int attempt = 0; attempt < 200; ++attempt) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const Eigen::Vector3d half(rng.uniform(1.5, 2.5), rng.uniform(1.2, 2.0), 1.3);
    const Eigen::Vector2d c = f.p + side * f.left * (rng.uniform(4.0, 8.0) + half.y());
    const double radius = half.head<2>().norm();
    if (!placer.free(c, radius, 3.0)) continue;
    const double yaw = std::atan2(f.tangent.y(), f.tangent.x());
    const Footprint fp{c, half.head<2>(), yaw};
    const double floor = fp.heightRange(w.terrain).second;
    w.mesh(Material::kBuilding).addBox({c.x(), c.y(), floor + half.z() - 0.5}, {half.x(), half.y(), half.z() + 0.5}, yaw);
    w.mesh(Material::kBuilding).addBox({c.x(), c.y(), floor + 2 * half.z() + 0.1}, {half.x() + 0.3, half.y() + 0.3, 0.1},
                                       yaw);
    placer.discs.push_back({c, radius});
    return;
  }
}

}  // namespace

WorldDescription buildPark(const WorldConfig& config) {
  WorldRng rng(config.seed ^ 0x9A4CB00Bull);
  const double target = config.length_m > 0 ? config.length_m : kFullLength;
  const double scale = target / kFullLength;
  const double per100 = target / 100.0;
  WorldDescription w;
  w.name = "park";
  w.open_canopies = true;
  w.loop = wobblyLoop(rng, target);
  w.terrain = rollingTerrain(rng, w.loop, scale);
  addGround(w, 60.0, 0.5);
  const double L = polylineLength(w.loop);
  Placer placer{w.loop, {}};
  TriangleMesh& objects = w.mesh(Material::kObject);

  addHut(w, rng, placer);
  const int benches = std::max(2, static_cast<int>(std::lround(1.5 * per100)));
  for (int k = 0; k < benches; ++k) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const Eigen::Vector2d c = f.p + side * f.left * 2.4;
    if (!placer.free(c, 1.0, 1.3)) continue;
    addBench(objects, w.terrain, f, side, c);
    placer.discs.push_back({c, 1.0});
  }
  const int lamps = std::max(2, static_cast<int>(std::lround(1.2 * per100)));
  for (int k = 0; k < lamps; ++k) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const Eigen::Vector2d p = f.p + (rng.bernoulli(0.5) ? 1.0 : -1.0) * f.left * rng.uniform(1.8, 3.0);
    if (!placer.free(p, 0.2, 1.5)) continue;
    addLamp(w, p);
    placer.discs.push_back({p, 0.2});
  }
  const int racks = std::max(1, static_cast<int>(std::lround(0.6 * per100)));
  for (int k = 0; k < racks; ++k) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const int bars = rng.uniformInt(4, 8);
    const Eigen::Vector2d mid = f.p + side * f.left * 3.35 + f.tangent * (0.45 * (bars - 1));
    const double extent = 0.45 * bars + 0.5;
    if (!placer.free(mid, extent, 3.0 - extent)) continue;
    addBikeRack(objects, w.terrain, f, side, 3.0, 3.7, bars);
    placer.discs.push_back({mid, extent});
  }
  // Trees lining both sides of the path (trunks 1.2 to 7 m from it), then scattered over the lawns.
  for (double side : {1.0, -1.0}) {
    for (double s = rng.uniform(0, 4); s < L; s += rng.uniform(3.0, 7.5)) {
      const LoopFrame f = loopFrameAt(w.loop, s);
      const Eigen::Vector2d p = f.p + side * f.left * rng.uniform(1.2, 7.0);
      if (!placer.free(p, 0.5, 0.9)) continue;
      addParkTree(w, rng, p);
      placer.discs.push_back({p, 0.5});
    }
  }
  const Eigen::Vector4d b = w.ground_bounds;
  const double area = (b[2] - b[0] - 40) * (b[3] - b[1] - 40);
  const int scattered = static_cast<int>(area / 300.0);
  for (int k = 0; k < scattered; ++k) {
    const Eigen::Vector2d p(rng.uniform(b[0] + 20, b[2] - 20), rng.uniform(b[1] + 20, b[3] - 20));
    if (!placer.free(p, 1.0, 8.0)) continue;
    addParkTree(w, rng, p);
    placer.discs.push_back({p, 1.0});
  }
  // People: walking beside the path (both ways, 1.4-3 m from its centre, along 20-50 m of it) and crossing it.
  const int walkers = std::max(4, static_cast<int>(std::lround(9 * per100)));
  for (int k = 0; k < walkers; ++k) {
    const double s0 = rng.uniform(0, L), len = rng.uniform(20, 50);
    const double offset = (rng.bernoulli(0.5) ? 1.0 : -1.0) * rng.uniform(1.4, 3.0);
    Pedestrian ped;
    for (double s = s0; s <= s0 + len; s += 1.0) {
      const LoopFrame f = loopFrameAt(w.loop, s);
      ped.path.push_back(f.p + f.left * offset);
    }
    ped.speed = rng.uniform(1.0, 1.6);
    ped.phase = rng.uniform(0, 100);
    ped.radius = rng.uniform(0.2, 0.28);
    ped.height = rng.uniform(1.55, 1.9);
    w.pedestrians.push_back(std::move(ped));
  }
  const int crossers = std::max(2, static_cast<int>(std::lround(4.5 * per100)));
  for (int k = 0; k < crossers; ++k) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const double half = rng.uniform(4, 9);
    Pedestrian ped;
    ped.a = f.p - f.left * half;
    ped.b = f.p + f.left * half;
    ped.speed = rng.uniform(0.9, 1.5);
    ped.phase = rng.uniform(0, 100);
    ped.radius = rng.uniform(0.2, 0.28);
    ped.height = rng.uniform(1.55, 1.9);
    w.pedestrians.push_back(ped);
  }
  return w;
}

}  // namespace legslam::sim
