// The `cocopark` world: a ~600 m loop over hilly parkland (about 15 m of relief, slopes up to ~10 %), lined and
// dotted with trees (trunks and noisy foliage), bike racks, benches, lamp posts and pedestrians walking about.
#include <algorithm>
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {
namespace {

constexpr double kFullLength = 600.0;
constexpr double kFullRelief = 15.0;
constexpr double kMaxSlope = 0.11;

Terrain parkTerrain(WorldRng& rng, const std::vector<Eigen::Vector2d>& loop, double scale) {
  const double L = polylineLength(loop);
  const double R = L / (2 * M_PI);
  Terrain terrain;
  // A broad hill the path climbs over, a hollow elsewhere, and gentle ripples.
  const double s_hill = rng.uniform(0, L);
  const double s_hollow = s_hill + rng.uniform(0.4, 0.6) * L;
  // Broad features: relief / max slope of a Gaussian hill grows with its width, and the path must climb ~15 m
  // without exceeding ~10 %.
  terrain.hills.push_back({loopFrameAt(loop, s_hill).p, 1.0, 1.1 * R});
  terrain.hills.push_back({loopFrameAt(loop, s_hollow).p, -rng.uniform(0.25, 0.4), 0.8 * R});
  for (int k = 0; k < 2; ++k) {
    const double lambda = rng.uniform(30, 50) * std::max(scale, 0.3), dir = rng.uniform(0, 2 * M_PI);
    terrain.waves.push_back({2 * M_PI / lambda * Eigen::Vector2d(std::cos(dir), std::sin(dir)),
                             rng.uniform(0.004, 0.008), rng.uniform(0, 2 * M_PI)});
  }
  terrain.zeroAtOrigin();
  double zmin = 1e300, zmax = -1e300, max_slope = 0.0;
  for (const auto& p : loop) {
    const double z = terrain.height(p.x(), p.y());
    zmin = std::min(zmin, z), zmax = std::max(zmax, z);
  }
  // Shorter loops get proportionally less relief (same slopes); longer ones keep the park's 15 m.
  terrain.scaleRelief(kFullRelief * std::min(scale, 1.0) / (zmax - zmin));
  // Slopes stay walkable: measured over the loop's surroundings.
  for (const auto& p : loop) {
    for (double dx : {-10.0, 0.0, 10.0}) {
      for (double dy : {-10.0, 0.0, 10.0}) max_slope = std::max(max_slope, terrain.gradient(p.x() + dx, p.y() + dy).norm());
    }
  }
  if (max_slope > kMaxSlope) terrain.scaleRelief(kMaxSlope / max_slope);
  return terrain;
}

void addTree(WorldDescription& w, WorldRng& rng, const Eigen::Vector2d& p, double crown) {
  const double g = w.terrain.height(p.x(), p.y());
  const double trunk_height = rng.uniform(1.8, 3.0), trunk_radius = rng.uniform(0.12, 0.3);
  const double crown_z = g + trunk_height + 0.6 * crown;
  w.mesh(Material::kTrunk).addCylinder({p.x(), p.y(), g - 0.3}, trunk_radius, crown_z - g + 0.3, 8);
  w.mesh(Material::kFoliage)
      .addBlob({p.x(), p.y(), crown_z}, {crown, crown * rng.uniform(0.85, 1.15), crown * rng.uniform(0.7, 1.0)}, 0.25,
               2, rng);
}

}  // namespace

WorldDescription buildCocopark(const WorldConfig& config) {
  WorldRng rng(config.seed ^ 0xC0C0BA4Cull);
  const double target = config.length_m > 0 ? config.length_m : kFullLength;
  const double scale = target / kFullLength;
  WorldDescription w;
  w.name = "cocopark";
  w.loop = wobblyLoop(rng, target);
  w.terrain = parkTerrain(rng, w.loop, scale);
  addGround(w, 80.0, 1.0);
  const double L = polylineLength(w.loop);
  Placer placer{w.loop, {}};
  TriangleMesh& objects = w.mesh(Material::kObject);

  // Benches and bike racks first (they sit close to the path), then lamp posts and trees.
  const int benches = std::max(3, static_cast<int>(std::lround(15 * scale)));
  for (int k = 0; k < benches; ++k) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const Eigen::Vector2d c = f.p + side * f.left * 2.8;
    if (!placer.free(c, 1.0, 1.7)) continue;
    addBench(objects, w.terrain, f, side, c);
    placer.discs.push_back({c, 1.0});
  }
  const int racks = std::max(2, static_cast<int>(std::lround(6 * scale)));
  for (int k = 0; k < racks; ++k) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const int bars = rng.uniformInt(6, 10);
    const Eigen::Vector2d mid = f.p + side * f.left * 3.55 + f.tangent * (0.45 * (bars - 1));
    const double extent = 0.45 * bars + 0.5;
    if (!placer.free(mid, extent, 2.5 - extent)) continue;
    addBikeRack(objects, w.terrain, f, side, 3.2, 3.9, bars);
    placer.discs.push_back({mid, extent});
  }
  for (double s = rng.uniform(5, 20); s < L - 5; s += rng.uniform(30, 45)) {
    const LoopFrame f = loopFrameAt(w.loop, s);
    const Eigen::Vector2d p = f.p + (rng.bernoulli(0.5) ? 1.0 : -1.0) * f.left * 2.3;
    if (!placer.free(p, 0.2, 1.8)) continue;
    const double g = w.terrain.height(p.x(), p.y());
    objects.addCylinder({p.x(), p.y(), g - 0.3}, 0.08, 4.8, 8);
    placer.discs.push_back({p, 0.2});
  }
  // Trees lining the path, then scattered over the park.
  for (double side : {1.0, -1.0}) {
    for (double s = rng.uniform(0, 8); s < L; s += rng.uniform(5, 12)) {
      const LoopFrame f = loopFrameAt(w.loop, s);
      const double crown = rng.uniform(1.5, 3.0);
      const Eigen::Vector2d p = f.p + side * f.left * (crown + rng.uniform(1.8, 6.0));
      if (!placer.free(p, 0.8, crown + 1.0)) continue;
      addTree(w, rng, p, crown);
      placer.discs.push_back({p, 0.8});
    }
  }
  const Eigen::Vector4d b = w.ground_bounds;
  const double area = (b[2] - b[0] - 80) * (b[3] - b[1] - 80);
  const int scattered = static_cast<int>(area / 350.0);
  for (int k = 0; k < scattered; ++k) {
    const Eigen::Vector2d p(rng.uniform(b[0] + 40, b[2] - 40), rng.uniform(b[1] + 40, b[3] - 40));
    const double crown = rng.uniform(1.5, 3.5);
    if (!placer.free(p, 1.0, crown + 1.5)) continue;
    addTree(w, rng, p, crown);
    placer.discs.push_back({p, 1.0});
  }
  // Pedestrians pacing along straight stretches beside the path.
  const int people = std::max(6, static_cast<int>(std::lround(36 * scale)));
  for (int k = 0, attempts = 0; k < people && attempts < 20 * people; ++attempts) {
    const LoopFrame f = loopFrameAt(w.loop, rng.uniform(0, L));
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const double half = rng.uniform(4, 12);
    const Eigen::Vector2d c = f.p + side * f.left * rng.uniform(1.6, 3.5);
    Pedestrian ped{c - f.tangent * half, c + f.tangent * half, rng.uniform(0.8, 1.6), rng.uniform(0, 100), 0.25,
                   rng.uniform(1.55, 1.9), {}};
    bool clear = true;
    for (double u = 0; u <= 1.0 && clear; u += 0.05) clear = distanceToLoop(w.loop, ped.a + u * (ped.b - ped.a)) > 1.3;
    if (!clear) continue;
    w.pedestrians.push_back(ped);
    ++k;
  }
  return w;
}

}  // namespace legslam::sim
