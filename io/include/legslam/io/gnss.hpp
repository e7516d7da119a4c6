#pragma once
// GNSS fixes to a local east-north-up frame (GeographicLib's LocalCartesian on the WGS84 ellipsoid), with
// the first valid fix as origin.
#include <memory>
#include <optional>

#include "legslam/core/measurements.hpp"

namespace legslam::io {

class EnuConverter {
 public:
  EnuConverter();
  ~EnuConverter();
  EnuConverter(EnuConverter&&) noexcept;
  EnuConverter& operator=(EnuConverter&&) noexcept;

  /// Converts a fix; nullopt when it says there is no fix (status < 0) or is not finite. A fix without a
  /// covariance gets default_sigma^2 on each axis.
  std::optional<GnssPosition> convert(const GnssFix& fix, double default_sigma);
  /// Fixes the origin explicitly (the simulator's reference point); otherwise the first valid fix is used.
  void setOrigin(double latitude, double longitude, double altitude);
  bool hasOrigin() const;
  /// Geodetic position of an ENU point (for writing simulated fixes): latitude, longitude (deg), altitude (m).
  Eigen::Vector3d toGeodetic(const Eigen::Vector3d& enu) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace legslam::io
