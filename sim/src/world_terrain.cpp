// Smooth analytic terrain and its heightfield mesh.
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {


double Terrain::height(double x, double y) const {
  double h = slope.x() * x + slope.y() * y;
  for (const Hill& hill : hills) {
    const double dx = x - hill.centre.x(), dy = y - hill.centre.y();
    h += hill.amplitude * std::exp(-(dx * dx + dy * dy) / (2.0 * hill.sigma * hill.sigma));
  }
  for (const Wave& w : waves) h += w.amplitude * std::sin(w.k.x() * x + w.k.y() * y + w.phase);
  return h - offset;
}

Eigen::Vector2d Terrain::gradient(double x, double y) const {
  Eigen::Vector2d g = slope;
  for (const Hill& hill : hills) {
    const Eigen::Vector2d d(x - hill.centre.x(), y - hill.centre.y());
    const double s2 = hill.sigma * hill.sigma;
    g += -hill.amplitude * std::exp(-d.squaredNorm() / (2.0 * s2)) / s2 * d;
  }
  for (const Wave& w : waves) g += w.amplitude * std::cos(w.k.x() * x + w.k.y() * y + w.phase) * w.k;
  return g;
}

void Terrain::zeroAtOrigin() {
  offset = 0.0;
  offset = height(0.0, 0.0);
}

void Terrain::scaleRelief(double s) {
  slope *= s;
  for (Hill& h : hills) h.amplitude *= s;
  for (Wave& w : waves) w.amplitude *= s;
  zeroAtOrigin();
}

void addGround(WorldDescription& world, double margin, double cell) {
  Eigen::Vector2d lo = world.loop.front(), hi = world.loop.front();
  for (const auto& p : world.loop) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  lo -= Eigen::Vector2d::Constant(margin);
  hi += Eigen::Vector2d::Constant(margin);
  lo = (lo / cell).array().floor() * cell;
  hi = (hi / cell).array().ceil() * cell;
  world.ground_bounds << lo.x(), lo.y(), hi.x(), hi.y();
  world.mesh(Material::kGround).addHeightfield(world.terrain, lo.x(), lo.y(), hi.x(), hi.y(), cell);
}

}  // namespace legslam::sim
