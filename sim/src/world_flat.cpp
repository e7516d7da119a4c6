// The `flat` world: a level plane (z = 0) inside four walls around a rounded-square loop. Its surfaces are
// known in closed form, which makes it the oracle world for sensor-model tests and calibration studies.
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {

WorldDescription buildFlat(const WorldConfig& config) {
  const double target = config.length_m > 0 ? config.length_m : kFlatFullLength;
  WorldDescription w;
  w.name = "flat";
  const double side = target / 4.0;
  double scale = 1.0;
  std::vector<Eigen::Vector2d> dense;
  for (int iter = 0; iter < 4; ++iter) {
    const double a = side * scale;
    dense = roundedPolygon({{-a / 2, 0}, {a / 2, 0}, {a / 2, a}, {-a / 2, a}}, 4.0);
    scale *= target / polylineLength(dense);
  }
  w.loop = resampleClosed(dense, 0.5);
  normalizeStart(w.loop);
  addGround(w, kFlatWallMargin + 10.0, 2.0);
  Eigen::Vector2d lo = w.loop.front(), hi = w.loop.front();
  for (const auto& p : w.loop) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo -= Eigen::Vector2d::Constant(kFlatWallMargin);
  hi += Eigen::Vector2d::Constant(kFlatWallMargin);
  // Walls: inner faces exactly at x = lo.x, hi.x and y = lo.y, hi.y; 20 m tall (the top beams of a
  // 16-ring sensor stay below them), 0.5 m thick, from z = -1.
  TriangleMesh& walls = w.mesh(Material::kBuilding);
  const Eigen::Vector2d mid = (lo + hi) / 2, half = (hi - lo) / 2;
  walls.addBox({lo.x() - 0.25, mid.y(), 9.0}, {0.25, half.y() + 0.5, 10.0}, 0.0);
  walls.addBox({hi.x() + 0.25, mid.y(), 9.0}, {0.25, half.y() + 0.5, 10.0}, 0.0);
  walls.addBox({mid.x(), lo.y() - 0.25, 9.0}, {half.x() + 0.5, 0.25, 10.0}, 0.0);
  walls.addBox({mid.x(), hi.y() + 0.25, 9.0}, {half.x() + 0.5, 0.25, 10.0}, 0.0);
  (void)config.seed;  // nothing random: the flat world is the same for every seed
  return w;
}

}  // namespace legslam::sim
