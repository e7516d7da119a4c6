// The `factory` world: a ~700 m loop of straight streets on nearly flat ground, lined with warehouses whose
// facades repeat (pillars, window ledges, parapets), with gaps, open yards of containers and lamp posts.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {
namespace {

constexpr double kFullLength = 700.0;

struct Interval {
  double begin, end;
  bool contains(double s) const { return s >= begin && s <= end; }
};

std::vector<Eigen::Vector2d> factoryLoop(WorldRng& rng, double target) {
  const double W = rng.uniform(190, 230), H = rng.uniform(110, 140);
  const double u = rng.uniform(0.4, 0.6), notch = rng.uniform(0.3, 0.45) * H;
  std::vector<Eigen::Vector2d> unit = {{0, 0}, {W, 0}, {W, H}, {u * W, H}, {u * W, H - notch}, {0, H - notch}};
  if (target < 300.0) unit = {{0, 0}, {W, 0}, {W, H}, {0, H}};  // short loops: one block, no notch
  double scale = target / (2.0 * (W + H));
  std::vector<Eigen::Vector2d> dense;
  for (int iter = 0; iter < 4; ++iter) {  // corner rounding shortens the loop a little: refine the scale
    std::vector<Eigen::Vector2d> corners;
    for (const auto& c : unit) corners.push_back(c * scale);
    dense = roundedPolygon(corners, 6.0);
    scale *= target / polylineLength(dense);
  }
  std::vector<Eigen::Vector2d> loop = resampleClosed(dense, 0.5);
  normalizeStart(loop);
  return loop;
}

Terrain factoryTerrain(WorldRng& rng, const std::vector<Eigen::Vector2d>& loop) {
  Terrain terrain;
  const double slope_dir = rng.uniform(0, 2 * M_PI);
  terrain.slope = 0.004 * Eigen::Vector2d(std::cos(slope_dir), std::sin(slope_dir));
  for (int k = 0; k < 2; ++k) {
    const double lambda = rng.uniform(180, 320), dir = rng.uniform(0, 2 * M_PI);
    terrain.waves.push_back({2 * M_PI / lambda * Eigen::Vector2d(std::cos(dir), std::sin(dir)),
                             rng.uniform(0.8, 1.2), rng.uniform(0, 2 * M_PI)});
  }
  terrain.zeroAtOrigin();
  // Normalise the relief over the area around the loop to 3.5 m, whatever the loop's length (the long
  // wavelengths keep slopes below ~5 %, so short loops keep the gentle undulation).
  Eigen::Vector2d lo = loop.front(), hi = loop.front();
  for (const auto& p : loop) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  double zmin = 1e300, zmax = -1e300;
  for (double x = lo.x() - 60; x <= hi.x() + 60; x += 4.0) {
    for (double y = lo.y() - 60; y <= hi.y() + 60; y += 4.0) {
      const double z = terrain.height(x, y);
      zmin = std::min(zmin, z), zmax = std::max(zmax, z);
    }
  }
  if (zmax > zmin) terrain.scaleRelief(3.5 / (zmax - zmin));
  return terrain;
}

}  // namespace

WorldDescription buildFactory(const WorldConfig& config) {
  WorldRng rng(config.seed ^ 0xFAC7041ull);
  const double target = config.length_m > 0 ? config.length_m : kFullLength;
  WorldDescription w;
  w.name = "factory";
  w.loop = factoryLoop(rng, target);
  w.terrain = factoryTerrain(rng, w.loop);
  addGround(w, 60.0, 1.0);
  const double L = polylineLength(w.loop);

  // Open yards: stretches without buildings, where vertical structure is sparse.
  std::vector<Interval> yards;
  const double yard_len = std::max(15.0, 0.07 * L);
  const double first = rng.uniform(0.15, 0.35) * L;
  yards.push_back({first, first + yard_len});
  const double second = first + rng.uniform(0.35, 0.5) * L;
  if (L >= 300.0) yards.push_back({second, second + yard_len});  // short loops have room for one yard only
  auto inYard = [&](double s) {
    for (const auto& y : yards) {
      if (y.contains(s) || y.contains(s + L) || y.contains(s - L)) return true;
    }
    return false;
  };
  // Buildings keep well away from the yards (also those lining the neighbouring streets).
  const double yard_clearance = std::clamp(0.04 * L, 8.0, 25.0);
  std::vector<Eigen::Vector2d> yard_points;
  for (size_t i = 0; i < w.loop.size(); ++i) {
    if (inYard(0.5 * i)) yard_points.push_back(w.loop[i]);
  }

  TriangleMesh& buildings = w.mesh(Material::kBuilding);
  TriangleMesh& objects = w.mesh(Material::kObject);
  std::vector<Footprint> placed;
  auto isFree = [&](const Footprint& fp, double clearance) {
    for (const auto& o : placed) {
      if (fp.overlaps(o, clearance)) return false;
    }
    return true;
  };
  for (double side : {1.0, -1.0}) {
    const double setback = rng.uniform(7.0, 10.0);  // street half width on this side
    for (double s = rng.uniform(0, 10); s < L;) {
      // Try a large building first, then smaller ones to fill the ends of streets; if none fits, move on.
      bool built = false;
      for (const double max_len : {60.0, 30.0, 15.0}) {
        const double len = rng.uniform(0.4 * max_len, max_len), depth = rng.uniform(15, 35);
        const double height = rng.uniform(10, 20), jitter = rng.uniform(0, 1.5);
        const LoopFrame f = loopFrameAt(w.loop, s + len / 2);
        // Streets run along x and y: buildings are aligned with the grid, also those beside a corner.
        const double yaw = std::round(std::atan2(f.tangent.y(), f.tangent.x()) / (M_PI / 2)) * (M_PI / 2);
        const Footprint fp{f.p + side * f.left * (setback + jitter + depth / 2), {len / 2, depth / 2}, yaw};
        if (fp.distanceTo(yard_points) < yard_clearance || fp.distanceTo(w.loop) < setback - 0.5 || !isFree(fp, 1.0)) {
          continue;
        }
        const auto [zlo, zhi] = fp.heightRange(w.terrain);
        addWarehouse(buildings, fp, side, zlo - 0.5, zhi + height, rng.uniform(4.0, 7.0));
        placed.push_back(fp);
        s += len + (rng.bernoulli(0.15) ? rng.uniform(10, 20) : rng.uniform(2, 6));  // alleys, some wide gaps
        built = true;
        break;
      }
      if (!built) s += 3.0;
    }
  }
  // Containers, scattered in the yards away from the path, sometimes stacked.
  for (const auto& yard : yards) {
    const int count = rng.uniformInt(3, 8);
    for (int k = 0; k < count; ++k) {
      const LoopFrame f = loopFrameAt(w.loop, rng.uniform(yard.begin, yard.end));
      const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
      const double half_len = rng.bernoulli(0.5) ? 6.06 / 2 : 12.19 / 2;
      const double yaw = std::atan2(f.tangent.y(), f.tangent.x()) + (rng.bernoulli(0.3) ? M_PI / 2 : 0.0) +
                         rng.uniform(-0.1, 0.1);
      const Footprint fp{f.p + side * f.left * rng.uniform(15, 35), {half_len, 1.22}, yaw};
      if (fp.distanceTo(w.loop) < 4.0 || !isFree(fp, 0.5)) continue;
      const auto [zlo, zhi] = fp.heightRange(w.terrain);
      const double bottom = zlo - 0.15, top = zhi + 2.59;  // a standard container is 2.59 m tall
      objects.addBox({fp.centre.x(), fp.centre.y(), (bottom + top) / 2}, {half_len, 1.22, (top - bottom) / 2}, yaw);
      if (rng.bernoulli(0.3)) objects.addBox({fp.centre.x(), fp.centre.y(), top + 1.295}, {half_len, 1.22, 1.295}, yaw);
      placed.push_back(fp);
    }
  }
  // Lamp posts along the streets (also in the yards: thin poles are the only verticals there).
  for (double s = rng.uniform(5, 20); s < L - 5; s += rng.uniform(25, 40)) {
    const LoopFrame f = loopFrameAt(w.loop, s);
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const Eigen::Vector2d p = f.p + side * f.left * 5.5;
    const Footprint fp{p, {0.15, 0.15}, 0.0};
    if (distanceToLoop(w.loop, p) < 4.0 || !isFree(fp, 0.3)) continue;
    const Eigen::Vector2d to_street = -side * f.left;
    addLampPost(objects, w.terrain, p, std::atan2(to_street.y(), to_street.x()));
  }
  return w;
}

}  // namespace legslam::sim
