// GNSS: NavSatFix through a bag, conversion to local ENU against the ellipsoid's radii of curvature (an
// independent first-order oracle), and the refusals (no fix, NaN).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "legslam/io/bag_reader.hpp"
#include "legslam/io/bag_writer.hpp"
#include "legslam/io/gnss.hpp"

namespace legslam {
namespace {

// WGS84 (NIMA TR8350.2): semi-major axis and flattening.
constexpr double kA = 6378137.0;
constexpr double kF = 1.0 / 298.257223563;

/// East/north of a small geodetic offset from first-order geometry: east = dlon (N + h) cos(lat),
/// north = dlat (M + h), with M and N the meridional and prime-vertical radii of curvature.
Eigen::Vector2d firstOrderEnu(double lat0, double lon0, double h0, double lat, double lon) {
  const double e2 = kF * (2 - kF);
  const double phi = lat0 * M_PI / 180.0;
  const double w = std::sqrt(1 - e2 * std::sin(phi) * std::sin(phi));
  const double N = kA / w, M = kA * (1 - e2) / (w * w * w);
  return {(lon - lon0) * M_PI / 180.0 * (N + h0) * std::cos(phi), (lat - lat0) * M_PI / 180.0 * (M + h0)};
}

TEST(Gnss, EnuMatchesTheFirstOrderGeometryNearTheOrigin) {
  io::EnuConverter c;
  GnssFix origin;
  origin.latitude = 47.3769;
  origin.longitude = 8.5417;
  origin.altitude = 400.0;
  ASSERT_TRUE(c.convert(origin, 1.0));  // the first fix becomes the origin
  for (const auto& [dlat, dlon] : {std::pair{0.0009, 0.0}, {0.0, 0.0013}, {-0.0006, 0.0008}}) {
    GnssFix f = origin;
    f.latitude += dlat;
    f.longitude += dlon;
    const auto p = c.convert(f, 1.0);
    ASSERT_TRUE(p);
    const Eigen::Vector2d expected = firstOrderEnu(47.3769, 8.5417, 400.0, f.latitude, f.longitude);
    EXPECT_NEAR(p->enu.x(), expected.x(), 5e-3) << dlat << " " << dlon;  // ~100 m away: 2nd order < 5 mm
    EXPECT_NEAR(p->enu.y(), expected.y(), 5e-3) << dlat << " " << dlon;
    EXPECT_LT(std::abs(p->enu.z()), 2e-3);  // the ellipsoid falls ~d^2 / 2R below the tangent plane
    // Back to geodetic and forward again.
    const Eigen::Vector3d geo = c.toGeodetic(p->enu);
    EXPECT_NEAR(geo.x(), f.latitude, 1e-10);
    EXPECT_NEAR(geo.y(), f.longitude, 1e-10);
    EXPECT_NEAR(geo.z(), f.altitude, 1e-6);
  }
}

TEST(Gnss, NoFixAndNonFiniteFixesAreRefused) {
  io::EnuConverter c;
  GnssFix f;
  f.latitude = 10.0;
  f.longitude = 20.0;
  f.status = -1;  // STATUS_NO_FIX
  EXPECT_FALSE(c.convert(f, 1.0));
  EXPECT_FALSE(c.hasOrigin());
  f.status = 0;
  f.latitude = std::nan("");
  EXPECT_FALSE(c.convert(f, 1.0));
  f.latitude = 10.0;
  const auto p = c.convert(f, 2.0);
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->covariance(0, 0), 4.0);  // no covariance in the message: default_sigma^2
}

TEST(Gnss, NavSatFixSurvivesABagRoundTrip) {
  const std::filesystem::path bag = std::filesystem::temp_directory_path() / "legslam_gnss_roundtrip.bag";
  {
    io::BagWriter w(bag.string(), false);
    GnssFix a;
    a.t = 100.5;
    a.latitude = 47.1;
    a.longitude = 8.2;
    a.altitude = 432.1;
    a.covariance = Eigen::Vector3d(0.09, 0.16, 0.36).asDiagonal().toDenseMatrix();
    w.writeNavSatFix("/fix", a, "gnss");
    GnssFix b = a;
    b.t = 100.7;
    b.covariance.reset();
    b.status = -1;
    w.writeNavSatFix("/fix", b, "gnss");
    w.close();
  }
  std::vector<GnssFix> got;
  io::BagTopics topics;
  topics.gnss = "/fix";
  io::MeasurementSink sink;
  sink.on_gnss = [&](const GnssFix& f) { got.push_back(f); };
  const io::BagReadStats stats = io::readBag(bag.string(), topics, sink);
  std::filesystem::remove(bag);
  EXPECT_EQ(stats.gnss, 2u);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_NEAR(got[0].t, 100.5, 1e-9);
  EXPECT_DOUBLE_EQ(got[0].latitude, 47.1);
  EXPECT_DOUBLE_EQ(got[0].longitude, 8.2);
  EXPECT_DOUBLE_EQ(got[0].altitude, 432.1);
  ASSERT_TRUE(got[0].covariance);
  EXPECT_DOUBLE_EQ((*got[0].covariance)(1, 1), 0.16);
  EXPECT_FALSE(got[1].covariance);
  EXPECT_EQ(got[1].status, -1);
}

}  // namespace
}  // namespace legslam
