// PointCloud2 decoding on synthesized buffers: the three per-point time layouts, arbitrary field order and
// padding, big-endian data, float64 coordinates, organized clouds, and layout errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "io/cloud_builder.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/pointcloud2.hpp"

using namespace legslam;
using namespace legslam::io;
using legslam::io::test::CloudBuilder;

namespace {

Scan decode(const CloudBuilder& b, double stamp, size_t* dropped = nullptr) {
  return decodePointCloud2(b.fields(), b.data().data(), b.data().size(), b.width(), 1, b.pointStep(),
                           b.rowStep(), b.bigEndian(), stamp, "test cloud", dropped);
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(PointCloud2, VelodyneRelativeFloatSecondsMayBeNegative) {
  CloudBuilder b(test::velodyneFields(), test::kVelodynePointStep);
  const std::vector<double> rel = {-0.0999, -0.05, 0.0, -0.07, 0.0001};
  for (size_t i = 0; i < rel.size(); ++i)
    b.add({{"x", 1.5 * i},
           {"y", -0.25 * i},
           {"z", 0.125},
           {"intensity", 3.0 * i},
           {"ring", 15.0 - i},
           {"time", rel[i]}});
  const double header = 1634000000.5;
  size_t dropped = 99;
  const Scan s = decode(b, header, &dropped);
  EXPECT_EQ(dropped, 0u);
  EXPECT_TRUE(s.has_time);
  EXPECT_TRUE(s.has_ring);
  ASSERT_EQ(s.points.size(), rel.size());
  const double earliest = header + static_cast<double>(static_cast<float>(-0.0999));
  EXPECT_NEAR(s.stamp, earliest, 1e-6);
  for (size_t i = 0; i < rel.size(); ++i) {
    EXPECT_EQ(s.points[i].x, static_cast<float>(1.5 * i));
    EXPECT_EQ(s.points[i].y, static_cast<float>(-0.25 * i));
    EXPECT_EQ(s.points[i].z, 0.125f);
    EXPECT_EQ(s.points[i].intensity, static_cast<float>(3.0 * i));
    EXPECT_EQ(s.points[i].ring, 15 - i);
    EXPECT_NEAR(s.points[i].time, static_cast<float>(rel[i]) - static_cast<float>(-0.0999), 1e-6);
    EXPECT_GE(s.points[i].time, 0.0f);
  }
}

TEST(PointCloud2, OusterRelativeUint32Nanoseconds) {
  // ouster_ros PointOS1 layout: x y z pad, intensity f32 @16, t u32 @20, reflectivity u16 @24, ring u8 @26,
  // ambient u16 @28, range u32 @32, point_step 48.
  const std::vector<PointFieldDesc> fields = {
      {"x", 0, kPointFloat32, 1},    {"y", 4, kPointFloat32, 1},
      {"z", 8, kPointFloat32, 1},    {"intensity", 16, kPointFloat32, 1},
      {"t", 20, kPointUint32, 1},    {"reflectivity", 24, kPointUint16, 1},
      {"ring", 26, kPointUint8, 1},  {"ambient", 28, kPointUint16, 1},
      {"range", 32, kPointUint32, 1}};
  CloudBuilder b(fields, 48);
  const std::vector<uint32_t> t_ns = {0, 48828, 99951172, 50000000, 1};
  for (size_t i = 0; i < t_ns.size(); ++i)
    b.add({{"x", -3.0 + i},
           {"y", 2.0},
           {"z", -1.0},
           {"intensity", 100.0 + i},
           {"t", double(t_ns[i])},
           {"reflectivity", 7.0},
           {"ring", double(63 - i)},
           {"ambient", 12.0},
           {"range", 3000.0}});
  const double header = 100.25;
  const Scan s = decode(b, header);
  ASSERT_EQ(s.points.size(), t_ns.size());
  EXPECT_TRUE(s.has_time);
  EXPECT_DOUBLE_EQ(s.stamp, header);  // the earliest point has t = 0
  for (size_t i = 0; i < t_ns.size(); ++i) {
    EXPECT_EQ(s.points[i].x, static_cast<float>(-3.0 + i));
    EXPECT_EQ(s.points[i].intensity, static_cast<float>(100 + i));
    EXPECT_EQ(s.points[i].ring, 63 - i);
    EXPECT_NEAR(s.points[i].time, t_ns[i] * 1e-9, 1e-8);  // float resolution at 0.1 s
  }
}

TEST(PointCloud2, HesaiAbsoluteFloat64Seconds) {
  // hesai_lidar layout: x y z intensity f32, timestamp f64 @16, ring u16 @24, point_step 32.
  const std::vector<PointFieldDesc> fields = {
      {"x", 0, kPointFloat32, 1},          {"y", 4, kPointFloat32, 1},
      {"z", 8, kPointFloat32, 1},          {"intensity", 12, kPointFloat32, 1},
      {"timestamp", 16, kPointFloat64, 1}, {"ring", 24, kPointUint16, 1}};
  CloudBuilder b(fields, 32);
  const double first = 1635236489.468123;
  const std::vector<double> ts = {first + 0.02, first, first + 0.0999, first + 0.05};
  for (size_t i = 0; i < ts.size(); ++i)
    b.add({{"x", 10.0 * i},
           {"y", 1.0},
           {"z", 2.0},
           {"intensity", 5.0},
           {"timestamp", ts[i]},
           {"ring", double(i)}});
  const double header = first + 0.1;  // drivers often stamp the end of the sweep
  const Scan s = decode(b, header);
  ASSERT_EQ(s.points.size(), ts.size());
  EXPECT_DOUBLE_EQ(s.stamp, first);
  for (size_t i = 0; i < ts.size(); ++i) EXPECT_NEAR(s.points[i].time, ts[i] - first, 1e-6);
  EXPECT_EQ(s.points[2].ring, 2);
}

TEST(PointCloud2, LivoxFloat64EpochNanosecondsAreDetected) {
  const std::vector<PointFieldDesc> fields = {{"x", 0, kPointFloat32, 1},
                                              {"y", 4, kPointFloat32, 1},
                                              {"z", 8, kPointFloat32, 1},
                                              {"timestamp", 16, kPointFloat64, 1}};
  CloudBuilder b(fields, 24);
  const double first_ns = 1.6e18;
  b.add({{"x", 1}, {"timestamp", first_ns + 5e6}});
  b.add({{"x", 2}, {"timestamp", first_ns}});
  const Scan s = decode(b, 1.6e9);
  EXPECT_NEAR(s.stamp, 1.6e9, 1e-6);
  EXPECT_NEAR(s.points[0].time, 0.005, 1e-6);
  EXPECT_NEAR(s.points[1].time, 0.0, 1e-6);
  EXPECT_FALSE(s.has_ring);
}

TEST(PointCloud2, EpochSecondsInARelativeFieldAreTakenAsAbsolute) {
  const std::vector<PointFieldDesc> fields = {{"x", 0, kPointFloat32, 1},
                                              {"y", 4, kPointFloat32, 1},
                                              {"z", 8, kPointFloat32, 1},
                                              {"time", 16, kPointFloat64, 1}};
  CloudBuilder b(fields, 24);
  b.add({{"x", 1}, {"time", 1.7e9 + 0.03}});
  b.add({{"x", 2}, {"time", 1.7e9 + 0.01}});
  const Scan s = decode(b, 1.7e9);
  EXPECT_NEAR(s.stamp, 1.7e9 + 0.01, 1e-6);
  EXPECT_NEAR(s.points[0].time, 0.02, 1e-6);
}

TEST(PointCloud2, ShuffledFieldsWithPaddingBigEndianFloat64) {
  // Fields in a scrambled order, gaps between them, an unused field, float64 coordinates, big-endian.
  const std::vector<PointFieldDesc> fields = {{"time", 36, kPointFloat32, 1},    {"z", 0, kPointFloat64, 1},
                                              {"noise", 44, kPointInt16, 1},     {"x", 20, kPointFloat64, 1},
                                              {"ring", 41, kPointUint8, 1},      {"y", 8, kPointFloat64, 1},
                                              {"intensity", 30, kPointUint16, 1}};
  for (bool big_endian : {false, true}) {
    CloudBuilder b(fields, 52, big_endian);
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-80.0, 80.0);
    std::vector<std::array<double, 6>> want;
    for (int i = 0; i < 200; ++i) {
      const std::array<double, 6> v = {u(rng), u(rng), u(rng), double(i % 1000), double(i % 128), 0.0005 * i};
      b.add({{"x", v[0]},
             {"y", v[1]},
             {"z", v[2]},
             {"intensity", v[3]},
             {"ring", v[4]},
             {"time", v[5]},
             {"noise", -7}});
      want.push_back(v);
    }
    const Scan s = decode(b, 5.0);
    ASSERT_EQ(s.points.size(), want.size()) << big_endian;
    EXPECT_NEAR(s.stamp, 5.0, 1e-12);
    for (size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(s.points[i].x, static_cast<float>(want[i][0])) << i << " be=" << big_endian;
      EXPECT_EQ(s.points[i].y, static_cast<float>(want[i][1]));
      EXPECT_EQ(s.points[i].z, static_cast<float>(want[i][2]));
      EXPECT_EQ(s.points[i].intensity, static_cast<float>(want[i][3]));
      EXPECT_EQ(s.points[i].ring, static_cast<uint16_t>(want[i][4]));
      EXPECT_NEAR(s.points[i].time, static_cast<float>(want[i][5]), 1e-6);
    }
  }
}

TEST(PointCloud2, BigEndianBytesAreSwapped) {
  // A hand-written big-endian point: x = 1.0f (3F800000), y = -2.0f (C0000000), z = 0.5f (3F000000),
  // ring uint16 = 258 (0102).
  const std::vector<PointFieldDesc> fields = {{"x", 0, kPointFloat32, 1},
                                              {"y", 4, kPointFloat32, 1},
                                              {"z", 8, kPointFloat32, 1},
                                              {"ring", 12, kPointUint16, 1}};
  const std::vector<uint8_t> data = {0x3F, 0x80, 0, 0, 0xC0, 0, 0, 0, 0x3F, 0, 0, 0, 0x01, 0x02, 0, 0};
  const Scan s = decodePointCloud2(fields, data.data(), data.size(), 1, 1, 16, 16, true, 0.0, "be");
  ASSERT_EQ(s.points.size(), 1u);
  EXPECT_EQ(s.points[0].x, 1.0f);
  EXPECT_EQ(s.points[0].y, -2.0f);
  EXPECT_EQ(s.points[0].z, 0.5f);
  EXPECT_EQ(s.points[0].ring, 258);
  EXPECT_FALSE(s.has_time);
}

TEST(PointCloud2, OrganizedCloudWithRowPaddingAndNaNs) {
  const std::vector<PointFieldDesc> fields = {
      {"x", 0, kPointFloat32, 1}, {"y", 4, kPointFloat32, 1}, {"z", 8, kPointFloat32, 1}};
  const uint32_t width = 4, height = 3, point_step = 12, row_step = 56;  // 8 padding bytes per row
  std::vector<uint8_t> data(row_step * height, 0xEE);
  size_t expected_kept = 0;
  for (uint32_t r = 0; r < height; ++r)
    for (uint32_t c = 0; c < width; ++c) {
      const bool missing = (r + c) % 3 == 0;  // an Ouster/Velodyne "no return"
      const float v[3] = {missing ? std::numeric_limits<float>::quiet_NaN() : float(r), float(c),
                          (r == 2 && c == 1) ? std::numeric_limits<float>::infinity() : 1.0f};
      std::memcpy(&data[r * row_step + c * point_step], v, 12);
      if (!missing && !(r == 2 && c == 1)) ++expected_kept;
    }
  size_t dropped = 0;
  const Scan s = decodePointCloud2(fields, data.data(), data.size(), width, height, point_step, row_step,
                                   false, 7.0, "organized", &dropped);
  EXPECT_EQ(s.points.size(), expected_kept);
  EXPECT_EQ(dropped, width * height - expected_kept);
  EXPECT_FALSE(s.has_time);
  EXPECT_FALSE(s.has_ring);
  EXPECT_DOUBLE_EQ(s.stamp, 7.0);
  for (const auto& p : s.points) EXPECT_EQ(p.time, 0.0f);
}

TEST(PointCloud2, LayoutErrorsNameSourceAndField) {
  const std::vector<PointFieldDesc> good = {
      {"x", 0, kPointFloat32, 1}, {"y", 4, kPointFloat32, 1}, {"z", 8, kPointFloat32, 1}};
  std::vector<uint8_t> data(24, 0);
  // row_step too small for point_step * width
  std::string e = errorOf([&] { decodePointCloud2(good, data.data(), 24, 2, 1, 12, 20, false, 0, "src A"); });
  EXPECT_NE(e.find("src A"), std::string::npos);
  EXPECT_NE(e.find("row_step"), std::string::npos);
  // data shorter than row_step * height
  e = errorOf([&] { decodePointCloud2(good, data.data(), 24, 2, 2, 12, 24, false, 0, "src B"); });
  EXPECT_NE(e.find("src B"), std::string::npos);
  EXPECT_NE(e.find("24 bytes"), std::string::npos);
  // unknown datatype
  auto bad_type = good;
  bad_type.push_back({"weird", 0, 9, 1});
  e = errorOf([&] { decodePointCloud2(bad_type, data.data(), 24, 2, 1, 12, 24, false, 0, "src C"); });
  EXPECT_NE(e.find("weird"), std::string::npos);
  EXPECT_NE(e.find("datatype"), std::string::npos);
  // integer coordinates are not silently rescaled
  auto int_x = good;
  int_x[0].datatype = kPointInt16;
  e = errorOf([&] { decodePointCloud2(int_x, data.data(), 24, 2, 1, 12, 24, false, 0, "src D"); });
  EXPECT_NE(e.find("'x'"), std::string::npos);
  EXPECT_NE(e.find("int16"), std::string::npos);
  // a count > 1 field reaching past point_step
  auto wide = good;
  wide.push_back({"normal", 4, kPointFloat32, 3});
  e = errorOf([&] { decodePointCloud2(wide, data.data(), 24, 2, 1, 12, 24, false, 0, "src E"); });
  EXPECT_NE(e.find("normal"), std::string::npos);
  EXPECT_NE(e.find("point_step"), std::string::npos);
}

TEST(PointCloud2, EmptyCloudKeepsHeaderStamp) {
  const Scan s = decodePointCloud2(test::velodyneFields(), nullptr, 0, 0, 1, test::kVelodynePointStep, 0,
                                   false, 12.5, "empty");
  EXPECT_TRUE(s.points.empty());
  EXPECT_DOUBLE_EQ(s.stamp, 12.5);
  EXPECT_TRUE(s.has_time);
}

TEST(PointCloud2, RandomLayoutsAndBytesNeverCrash) {
  // Property: for random layouts and random bytes, decoding either throws legslam::Error or returns points
  // whose coordinates are finite; it never reads outside the buffer (run under ASan in the sanitizer build).
  std::mt19937 rng(7);
  size_t decoded = 0, rejected = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const uint32_t point_step = 8 + rng() % 40;
    std::vector<PointFieldDesc> fields;
    const char* names[] = {"x", "y", "z", "intensity", "ring", "time", "t", "timestamp", "foo"};
    if (rng() % 5 != 0)  // mostly clouds that have coordinates, so that decoding gets exercised
      for (const char* c : {"x", "y", "z"})
        fields.push_back({c, static_cast<uint32_t>(rng() % 32), static_cast<uint8_t>(7 + rng() % 2), 1});
    const int n_fields = static_cast<int>(rng() % 5);
    for (int f = 0; f < n_fields; ++f)
      fields.push_back({names[rng() % 9], static_cast<uint32_t>(rng() % 40), static_cast<uint8_t>(rng() % 10),
                        static_cast<uint32_t>(rng() % 3)});
    const uint32_t width = rng() % 20, height = 1 + rng() % 3;
    const uint32_t row_step = point_step * width + rng() % 5;
    size_t size = size_t{row_step} * height;
    if (rng() % 4 == 0 && size > 0) size -= 1;  // sometimes one byte short
    std::vector<uint8_t> data(size);
    for (auto& byte : data) byte = static_cast<uint8_t>(rng());
    try {
      const Scan s = decodePointCloud2(fields, data.data(), data.size(), width, height, point_step, row_step,
                                       rng() % 2, 100.0, "fuzz");
      for (const auto& p : s.points)
        ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
      for (const auto& p : s.points) ASSERT_GE(p.time, 0.0f);
      ++decoded;
    } catch (const Error&) {
      ++rejected;
    }
  }
  EXPECT_GT(decoded, 10u);
  EXPECT_GT(rejected, 10u);
}
