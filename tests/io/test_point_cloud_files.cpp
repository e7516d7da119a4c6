// Point-cloud files on real data (a Hesai-style PCD pair, KITTI scans, small_gicp PLYs) and round trips.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "legslam/core/error.hpp"
#include "legslam/io/point_cloud_files.hpp"

namespace fs = std::filesystem;
using namespace legslam;
using namespace legslam::io;

namespace {

const std::string kData = LEGSLAM_DATA_DIR;
const std::string kPcd468 = kData + "/pcd/2021-10-26-16-21-29-468.pcd";
const std::string kPcd568 = kData + "/pcd/2021-10-26-16-21-29-568.pcd";

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("legslam_pcf_test_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(reinterpret_cast<uintptr_t>(this)));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

// The value of a header key, read independently of the library.
std::string headerValue(const std::string& path, const std::string& key) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + " ", 0) == 0) return line.substr(key.size() + 1);
    if (line.rfind("DATA", 0) == 0 || line == "end_header") break;
  }
  return "";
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

TEST(PcdRealData, BinaryCompressedHesaiFramesDecodeWithRingAndTime) {
  for (const std::string& path : {kPcd468, kPcd568}) {
    size_t dropped = 0;
    const Scan s = readPcd(path, &dropped);
    const size_t declared = std::stoul(headerValue(path, "POINTS"));
    EXPECT_GT(declared, 70000u);
    EXPECT_EQ(s.points.size() + dropped, declared) << path;
    EXPECT_TRUE(s.has_ring);
    EXPECT_TRUE(s.has_time);
    uint16_t ring_min = 65535, ring_max = 0;
    float t_max = 0, t_min = 1;
    for (const auto& p : s.points) {
      ring_min = std::min(ring_min, p.ring);
      ring_max = std::max(ring_max, p.ring);
      t_min = std::min(t_min, p.time);
      t_max = std::max(t_max, p.time);
    }
    EXPECT_EQ(ring_min, 0);
    EXPECT_GE(ring_max, 31);  // a multi-beam sensor (32..128 rings)
    EXPECT_LT(ring_max, 128);
    EXPECT_EQ(t_min, 0.0f);  // stamp = earliest point
    // A 10 Hz sensor: one sweep spans just under 100 ms.
    EXPECT_GT(t_max, 0.08f);
    EXPECT_LT(t_max, 0.11f);
    // Absolute epoch time (Hesai `timestamp` float64), 2021-10-26.
    EXPECT_GT(s.stamp, 1635206400.0);
    EXPECT_LT(s.stamp, 1635292800.0);
    // The file is named after the sweep's end time (hh-mm-ss-ms, local time with a whole-hour offset):
    // the last point's time must match the seconds and milliseconds of the name.
    const double name_seconds = path == kPcd468 ? 29.468 : 29.568;
    EXPECT_NEAR(std::fmod(s.stamp + t_max, 60.0), name_seconds, 0.003) << path;
    for (const auto& p : s.points)
      ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  }
  // Consecutive frames of a 10 Hz sensor start 100 ms apart.
  EXPECT_NEAR(readPcd(kPcd568).stamp - readPcd(kPcd468).stamp, 0.1, 0.002);
}

TEST(PcdRoundTrip, AsciiBinaryAndCompressedAgree) {
  // Rewrite the real frame as ascii and as binary PCDs (written here, independently of the reader), with the
  // original field types, and check that all three encodings decode to the same scan.
  const Scan ref = readPcd(kPcd468);
  TempDir dir;
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity ring timestamp\nSIZE 4 4 4 4 2 8\nTYPE F F F F U F\n"
      "COUNT 1 1 1 1 1 1\nWIDTH " +
      std::to_string(ref.points.size()) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
      std::to_string(ref.points.size()) + "\n";
  const std::string ascii_path = (dir.path / "a.pcd").string(), bin_path = (dir.path / "b.pcd").string();
  {
    std::ofstream a(ascii_path), b(bin_path, std::ios::binary);
    a << header << "DATA ascii\n";
    b << header << "DATA binary\n";
    a.precision(9);
    for (const auto& p : ref.points) {
      const double ts = ref.stamp + p.time;
      char buf[200];
      std::snprintf(buf, sizeof(buf), "%.9g %.9g %.9g %.9g %u %.6f\n", p.x, p.y, p.z, p.intensity, p.ring,
                    ts);
      a << buf;
      b.write(reinterpret_cast<const char*>(&p.x), 4);
      b.write(reinterpret_cast<const char*>(&p.y), 4);
      b.write(reinterpret_cast<const char*>(&p.z), 4);
      b.write(reinterpret_cast<const char*>(&p.intensity), 4);
      b.write(reinterpret_cast<const char*>(&p.ring), 2);
      b.write(reinterpret_cast<const char*>(&ts), 8);
    }
  }
  for (const std::string& path : {ascii_path, bin_path}) {
    const Scan s = readPcd(path);
    ASSERT_EQ(s.points.size(), ref.points.size()) << path;
    EXPECT_NEAR(s.stamp, ref.stamp, 2e-6);
    for (size_t i = 0; i < s.points.size(); i += 97) {
      EXPECT_EQ(s.points[i].x, ref.points[i].x);
      EXPECT_EQ(s.points[i].y, ref.points[i].y);
      EXPECT_EQ(s.points[i].z, ref.points[i].z);
      EXPECT_EQ(s.points[i].intensity, ref.points[i].intensity);
      EXPECT_EQ(s.points[i].ring, ref.points[i].ring);
      EXPECT_NEAR(s.points[i].time, ref.points[i].time, 3e-6);
    }
  }
}

TEST(PcdFiles, AsciiWithoutTimeOrRingAndWithNaN) {
  TempDir dir;
  const std::string path = (dir.path / "plain.pcd").string();
  std::ofstream(path)
      << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n"
         "1 2 3\nnan nan nan\n-4.5 0 1e2\n";
  size_t dropped = 0;
  const Scan s = readPcd(path, &dropped);
  ASSERT_EQ(s.points.size(), 2u);
  EXPECT_EQ(dropped, 1u);
  EXPECT_FALSE(s.has_time);
  EXPECT_FALSE(s.has_ring);
  EXPECT_EQ(s.points[1].x, -4.5f);
  EXPECT_EQ(s.points[1].z, 100.0f);
}

TEST(PcdFiles, HeaderErrorsNameTheFile) {
  TempDir dir;
  const std::string path = (dir.path / "bad.pcd").string();
  std::ofstream(path) << "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n";
  std::string e = errorOf([&] { readPcd(path); });
  EXPECT_NE(e.find(path), std::string::npos);
  EXPECT_NE(e.find("'z'"), std::string::npos);
  std::ofstream(path)
      << "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 10\nHEIGHT 1\nPOINTS 10\nDATA binary\n0123";
  e = errorOf([&] { readPcd(path); });
  EXPECT_NE(e.find("truncated"), std::string::npos);
  e = errorOf([&] { readPcd((dir.path / "missing.pcd").string()); });
  EXPECT_NE(e.find("missing.pcd"), std::string::npos);
  // A COUNT whose byte size wraps 32 bits (found by fuzz_pcd): refused, not allocated.
  std::ofstream(path) << "FIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 10000000000000\n"
                         "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3 4\n";
  e = errorOf([&] { readPcd(path); });
  EXPECT_NE(e.find("implausible point layout (field 'intensity'"), std::string::npos) << e;
}

TEST(Lzf, HandEncodedLiteralAndOverlappingBackReference) {
  // "ab" as a literal run, then a back reference of length 9 at distance 2 (overlapping), then literal "Z":
  // ctrl 0x01 'a' 'b' | ctrl (7 << 5) | 0, extra length 0 (7 + 0 + 2 = 9), distance byte 1 | ctrl 0x00 'Z'.
  const std::vector<uint8_t> in = {0x01, 'a', 'b', 0xE0, 0x00, 0x01, 0x00, 'Z'};
  const std::vector<uint8_t> out = lzfDecompress(in.data(), in.size(), 12, "lzf test");
  EXPECT_EQ(std::string(out.begin(), out.end()), "abababababaZ");
  // Short back reference: ctrl (1 << 5) | 0 = length 3 at distance 1.
  const std::vector<uint8_t> in2 = {0x00, 'q', 0x20, 0x00};
  const auto out2 = lzfDecompress(in2.data(), in2.size(), 4, "lzf test");
  EXPECT_EQ(std::string(out2.begin(), out2.end()), "qqqq");
  // Malformed: a reference before the start, a wrong declared size, a cut-off literal.
  const std::vector<uint8_t> before = {0x20, 0x05};
  EXPECT_THROW(lzfDecompress(before.data(), before.size(), 3, "lzf"), Error);
  EXPECT_THROW(lzfDecompress(in.data(), in.size(), 11, "lzf"), Error);
  EXPECT_THROW(lzfDecompress(in.data(), in.size(), 13, "lzf"), Error);
  const std::vector<uint8_t> cut = {0x05, 'a'};
  EXPECT_THROW(lzfDecompress(cut.data(), cut.size(), 6, "lzf"), Error);
}

TEST(KittiRealData, ScansDecodeToFileSizeOver16Points) {
  for (int k = 0; k < 3; ++k) {
    const std::string path = kData + "/kitti00/00000" + std::to_string(k) + ".bin";
    const Scan s = readKittiBin(path);
    const auto bytes = fs::file_size(path);
    EXPECT_EQ(s.points.size(), bytes / 16) << path;
    EXPECT_GT(s.points.size(), 120000u);
    EXPECT_FALSE(s.has_time);
    EXPECT_FALSE(s.has_ring);
    // First point equals the file's first 16 bytes.
    std::ifstream in(path, std::ios::binary);
    float first[4];
    in.read(reinterpret_cast<char*>(first), 16);
    EXPECT_EQ(s.points[0].x, first[0]);
    EXPECT_EQ(s.points[0].y, first[1]);
    EXPECT_EQ(s.points[0].z, first[2]);
    EXPECT_EQ(s.points[0].intensity, first[3]);
    // HDL-64 on a car: returns within 120 m, intensity in [0, 1].
    float max_range = 0;
    for (const auto& p : s.points) {
      max_range = std::max(max_range, std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z));
      ASSERT_GE(p.intensity, 0.0f);
      ASSERT_LE(p.intensity, 1.0f);
    }
    EXPECT_LT(max_range, 130.0f);
    EXPECT_GT(max_range, 50.0f);
  }
}

TEST(KittiFiles, SizeNotMultipleOf16IsAnError) {
  TempDir dir;
  const std::string path = (dir.path / "short.bin").string();
  std::ofstream(path, std::ios::binary) << std::string(16 * 3 + 5, '\0');
  const std::string e = errorOf([&] { readKittiBin(path); });
  EXPECT_NE(e.find(path), std::string::npos);
  EXPECT_NE(e.find("multiple of 16"), std::string::npos);
}

TEST(PlyRealData, SmallGicpScans) {
  const std::vector<Eigen::Vector3f> target = readPly(kData + "/small_gicp/target.ply");
  EXPECT_EQ(target.size(), 69088u);
  const std::string source_path = kData + "/small_gicp/source.ply";
  const std::string vertex_line = headerValue(source_path, "element");  // "vertex N"
  ASSERT_EQ(vertex_line.rfind("vertex ", 0), 0u);
  const std::vector<Eigen::Vector3f> source = readPly(source_path);
  EXPECT_EQ(source.size(), std::stoul(vertex_line.substr(7)));
  Eigen::Vector3f lo = target[0], hi = target[0];
  for (const auto& p : target) {
    ASSERT_TRUE(p.allFinite());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  EXPECT_GT((hi - lo).norm(), 10.0f);  // a real scene spans metres, not a unit cube
}

TEST(PlyFiles, AsciiAndBigEndianWithExtraPropertiesAndLists) {
  TempDir dir;
  const std::string a = (dir.path / "a.ply").string();
  std::ofstream(a)
      << "ply\nformat ascii 1.0\ncomment test\nelement camera 1\nproperty float fx\n"
         "element vertex 2\nproperty uchar red\nproperty double x\nproperty list uchar int idx\n"
         "property double y\nproperty double z\nelement face 0\nproperty list uchar int v\nend_header\n"
         "500\n7 1.25 2 3 4 -2.5 3.75\n8 -1 0 0.5 1e3\n";
  const auto va = readPly(a);
  ASSERT_EQ(va.size(), 2u);
  EXPECT_EQ(va[0], Eigen::Vector3f(1.25f, -2.5f, 3.75f));
  EXPECT_EQ(va[1], Eigen::Vector3f(-1.0f, 0.5f, 1000.0f));

  const std::string b = (dir.path / "b.ply").string();
  {
    std::ofstream out(b, std::ios::binary);
    out << "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
           "property float z\nproperty ushort flags\nend_header\n";
    const uint8_t bytes[] = {0x3F, 0x80, 0, 0, 0xC0, 0, 0, 0, 0x3F, 0, 0, 0, 0x12, 0x34};  // 1, -2, 0.5
    out.write(reinterpret_cast<const char*>(bytes), sizeof(bytes));
  }
  const auto vb = readPly(b);
  ASSERT_EQ(vb.size(), 1u);
  EXPECT_EQ(vb[0], Eigen::Vector3f(1.0f, -2.0f, 0.5f));

  const std::string c = (dir.path / "c.ply").string();
  std::ofstream(c, std::ios::binary)
      << "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\n"
         "property float y\nproperty float z\nend_header\n"
      << std::string(20, '\0');
  const std::string e = errorOf([&] { readPly(c); });
  EXPECT_NE(e.find(c), std::string::npos);
  EXPECT_NE(e.find("truncated"), std::string::npos);
}

TEST(PcdWriter, BinaryRoundTripAndNoTemporaryLeft) {
  TempDir dir;
  const std::string path = (dir.path / "map.pcd").string();
  std::vector<Eigen::Vector4f> pts;
  for (int i = 0; i < 1000; ++i) pts.emplace_back(0.1f * i, -0.2f * i, std::sin(0.01f * i), float(i % 256));
  writePcdBinary(path, pts);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_EQ(headerValue(path, "FIELDS"), "x y z intensity");
  EXPECT_EQ(headerValue(path, "POINTS"), "1000");
  const Scan s = readPcd(path);
  ASSERT_EQ(s.points.size(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(s.points[i].x, pts[i].x());
    EXPECT_EQ(s.points[i].y, pts[i].y());
    EXPECT_EQ(s.points[i].z, pts[i].z());
    EXPECT_EQ(s.points[i].intensity, pts[i].w());
  }
  // Header (including DATA line) followed by exactly 16 bytes per point.
  std::ifstream in(path, std::ios::binary);
  std::string line;
  size_t header_bytes = 0;
  while (std::getline(in, line)) {
    header_bytes += line.size() + 1;
    if (line.rfind("DATA", 0) == 0) break;
  }
  EXPECT_EQ(fs::file_size(path), header_bytes + 16 * pts.size());
  // An empty map is a valid file too.
  writePcdBinary(path, {});
  EXPECT_TRUE(readPcd(path).points.empty());
}

TEST(PcdWriter, FailedWriteLeavesNoFile) {
  TempDir dir;
  const std::string path = (dir.path / "no_such_dir" / "map.pcd").string();
  const std::string e = errorOf([&] { writePcdBinary(path, {Eigen::Vector4f::Ones()}); });
  EXPECT_NE(e.find("map.pcd"), std::string::npos);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  // /dev/full accepts the open and fails the write: the error is reported, nothing is renamed over.
  if (fs::exists("/dev/full")) {
    const std::string target = (dir.path / "full.pcd").string();
    fs::create_symlink("/dev/full", target + ".tmp");
    std::vector<Eigen::Vector4f> many(200000, Eigen::Vector4f::Ones());
    EXPECT_THROW(writePcdBinary(target, many), Error);
    EXPECT_FALSE(fs::exists(target));
  }
}

TEST(PcdFiles, RandomCorruptionsNeverCrash) {
  // Byte flips in the header and in the LZF stream of the real binary_compressed frame, and truncations:
  // reading either succeeds or throws legslam::Error naming the file.
  std::ifstream in(kPcd468, std::ios::binary);
  const std::vector<char> original((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  TempDir dir;
  const std::string path = (dir.path / "fuzzed.pcd").string();
  std::mt19937 rng(99);
  size_t errors = 0;
  for (int trial = 0; trial < 24; ++trial) {
    std::vector<char> bytes = original;
    const int mode = trial % 3;
    if (mode == 0) {
      for (int i = 0; i < 4; ++i) bytes[rng() % 400] = static_cast<char>(rng());  // header region
    } else if (mode == 1) {
      for (int i = 0; i < 8; ++i) bytes[300 + rng() % (bytes.size() - 300)] = static_cast<char>(rng());
    } else {
      bytes.resize(rng() % bytes.size());
    }
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    bool threw = false;
    try {
      const Scan s = readPcd(path);
      for (const auto& p : s.points) ASSERT_TRUE(std::isfinite(p.x));
    } catch (const Error& e) {
      threw = true;
      ++errors;
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    if (mode == 2) {
      EXPECT_TRUE(threw) << "a truncated PCD must be rejected";
    }
  }
  EXPECT_GE(errors, 8u);
}
