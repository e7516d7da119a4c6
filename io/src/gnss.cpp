#include "legslam/io/gnss.hpp"

#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>

#include "legslam/core/error.hpp"

namespace legslam::io {

struct EnuConverter::Impl {
  GeographicLib::LocalCartesian local;
  bool has_origin = false;
};

EnuConverter::EnuConverter() : impl_(std::make_unique<Impl>()) {}
EnuConverter::~EnuConverter() = default;
EnuConverter::EnuConverter(EnuConverter&&) noexcept = default;
EnuConverter& EnuConverter::operator=(EnuConverter&&) noexcept = default;

void EnuConverter::setOrigin(double latitude, double longitude, double altitude) {
  if (!(std::abs(latitude) <= 90.0) || !std::isfinite(longitude) || !std::isfinite(altitude)) {
    throw Error("GNSS origin: expected latitude in [-90, 90] deg and finite longitude/altitude");
  }
  impl_->local.Reset(latitude, longitude, altitude);
  impl_->has_origin = true;
}

bool EnuConverter::hasOrigin() const { return impl_->has_origin; }

std::optional<GnssPosition> EnuConverter::convert(const GnssFix& fix, double default_sigma) {
  if (fix.status < 0 || !std::isfinite(fix.latitude) || !std::isfinite(fix.longitude) ||
      !std::isfinite(fix.altitude) || std::abs(fix.latitude) > 90.0) {
    return std::nullopt;
  }
  if (!impl_->has_origin) setOrigin(fix.latitude, fix.longitude, fix.altitude);
  GnssPosition p;
  p.t = fix.t;
  impl_->local.Forward(fix.latitude, fix.longitude, fix.altitude, p.enu.x(), p.enu.y(), p.enu.z());
  p.covariance = fix.covariance ? *fix.covariance : Eigen::Matrix3d::Identity() * default_sigma * default_sigma;
  return p;
}

Eigen::Vector3d EnuConverter::toGeodetic(const Eigen::Vector3d& enu) const {
  Eigen::Vector3d g;
  impl_->local.Reverse(enu.x(), enu.y(), enu.z(), g.x(), g.y(), g.z());
  return g;
}

}  // namespace legslam::io
