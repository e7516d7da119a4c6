#include "legslam/core/lidar/lidar_model.hpp"

#include <algorithm>
#include <cmath>

namespace legslam {

uint16_t ringFromElevation(const LidarModel& model, float x, float y, float z) {
  const double elevation_deg = std::atan2(double(z), std::hypot(double(x), double(y))) * 180.0 / M_PI;
  const double span = model.vertical_fov_max_deg - model.vertical_fov_min_deg;
  if (model.rings <= 1 || span <= 0) return 0;
  const double step = span / (model.rings - 1);
  const long ring = std::lround((elevation_deg - model.vertical_fov_min_deg) / step);
  return static_cast<uint16_t>(std::clamp<long>(ring, 0, model.rings - 1));
}

int columnFromAzimuth(const LidarModel& model, float x, float y) {
  // Azimuth measured clockwise from -x, in [0, 2 pi]; a is >= 0 so adding 0.5 and truncating rounds.
  const double a = M_PI - std::atan2(double(y), double(x));
  int column = static_cast<int>(a * (model.columns / (2.0 * M_PI)) + 0.5);
  if (column >= model.columns) column -= model.columns;
  if (column < 0) column += model.columns;
  return column;
}

}  // namespace legslam
