// TUM / KITTI / times files: exact round trips, readable errors naming file and line, atomic writes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "legslam/core/error.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace legslam::io {
namespace {

namespace fs = std::filesystem;

class TrajectoryIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("legslam_traj_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& content) const {
    std::ofstream(file(name), std::ios::binary) << content;
    return file(name);
  }
  // The message of the legslam::Error that f throws ("" if none).
  template <class F>
  static std::string errorOf(F&& f) {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

Trajectory randomTrajectory(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Trajectory traj;
  double t = 1702378000.123456789;  // epoch-like stamps keep all their digits
  for (size_t i = 0; i < n; ++i) {
    t += 0.1 + 0.01 * u(rng);
    Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
    traj.push_back({t, Pose3(q.normalized(), Eigen::Vector3d(100 * u(rng), 100 * u(rng), u(rng) / 3.0))});
  }
  return traj;
}

TEST_F(TrajectoryIo, TumRoundTripIsBitExact) {
  const Trajectory traj = randomTrajectory(500, 7);
  writeTum(file("a.tum"), traj);
  const Trajectory back = readTum(file("a.tum"));
  ASSERT_EQ(back.size(), traj.size());
  for (size_t i = 0; i < traj.size(); ++i) {
    EXPECT_EQ(back[i].t, traj[i].t);
    EXPECT_EQ(back[i].pose.t, traj[i].pose.t);
    EXPECT_EQ(back[i].pose.q.coeffs(), traj[i].pose.q.coeffs());
  }
  EXPECT_FALSE(fs::exists(file("a.tum.tmp")));
  // Rewriting what was read gives the same bytes.
  writeTum(file("b.tum"), back);
  std::ifstream a(file("a.tum")), b(file("b.tum"));
  const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(sa, sb);
}

TEST_F(TrajectoryIo, KittiRoundTripWithTimes) {
  const Trajectory traj = randomTrajectory(200, 8);
  std::vector<double> stamps;
  for (const auto& p : traj) stamps.push_back(p.t);
  writeKitti(file("poses.txt"), traj);
  writeTimes(file("times.txt"), stamps);
  const Trajectory back = readKitti(file("poses.txt"), readTimes(file("times.txt")));
  ASSERT_EQ(back.size(), traj.size());
  for (size_t i = 0; i < traj.size(); ++i) {
    EXPECT_EQ(back[i].t, traj[i].t);
    EXPECT_EQ(back[i].pose.t, traj[i].pose.t);
    EXPECT_LT(back[i].pose.q.angularDistance(traj[i].pose.q), 1e-14);
  }
  // Without times the stamps are the line index.
  const Trajectory indexed = readKitti(file("poses.txt"));
  EXPECT_EQ(indexed[0].t, 0.0);
  EXPECT_EQ(indexed[199].t, 199.0);
}

TEST_F(TrajectoryIo, ReadsKittiAsPrintedByItsDevkit) {
  // First two poses of KITTI odometry ground truth 00 (six significant digits, as distributed).
  const std::string path =
      write("00.txt",
            "1.000000e+00 9.043680e-12 2.326809e-11 5.551115e-17 9.043683e-12 1.000000e+00 "
            "2.392370e-10 3.330669e-16 2.326810e-11 2.392370e-10 9.999999e-01 -4.440892e-16\n"
            "9.999978e-01 5.272628e-04 -2.066935e-03 -4.690294e-02 -5.296506e-04 "
            "9.999992e-01 -1.154865e-03 -2.839928e-02 2.066324e-03 1.155958e-03 "
            "9.999971e-01 8.586941e-01\n");
  const Trajectory traj = readTrajectory(path);  // recognized by its 12 numbers
  ASSERT_EQ(traj.size(), 2u);
  EXPECT_NEAR(traj[1].pose.t.z(), 0.8586941, 1e-12);
  EXPECT_NEAR(traj[1].pose.R()(0, 1), 5.272628e-04, 1e-6);
  EXPECT_NEAR((traj[1].pose.R().transpose() * traj[1].pose.R() - Eigen::Matrix3d::Identity()).norm(), 0,
              1e-14);
}

TEST_F(TrajectoryIo, TumCommentsBlankLinesAndNearUnitQuaternions) {
  const std::string path = write("c.tum",
                                 "# timestamp tx ty tz qx qy qz qw\n"
                                 "\n"
                                 "  # indented comment\r\n"
                                 "1.5 1 2 3 0 0 0 1.0005\r\n"
                                 "2.5\t4 5 6 0 0 0.7071068 0.7071068\n");
  const Trajectory traj = readTrajectory(path);
  ASSERT_EQ(traj.size(), 2u);
  EXPECT_EQ(traj[0].t, 1.5);
  EXPECT_NEAR(traj[0].pose.q.norm(), 1.0, 1e-15);  // normalized
  EXPECT_NEAR(traj[1].pose.q.z(), std::sqrt(0.5), 1e-7);
  EXPECT_EQ(traj[1].pose.t, Eigen::Vector3d(4, 5, 6));
}

TEST_F(TrajectoryIo, BadLinesNameFileAndLine) {
  const std::string short_line = write("short.tum", "# header\n1 0 0 0 0 0 0 1\n2 0 0 0 1\n");
  EXPECT_EQ(errorOf([&] { readTum(short_line); }),
            short_line + ":3: expected 8 numbers (t tx ty tz qx qy qz qw), got 5");

  const std::string word = write("word.tum", "1 0 0 0 0 0 0 1\n2 0 zero 0 0 0 0 1\n");
  EXPECT_EQ(errorOf([&] { readTum(word); }), word + ":2: 'zero' is not a number");

  const std::string nan = write("nan.tum", "1 0 0 nan 0 0 0 1\n");
  EXPECT_NE(errorOf([&] { readTum(nan); }).find(nan + ":1: non-finite value 'nan'"), std::string::npos);

  const std::string quat = write("quat.tum", "1 0 0 0 0 0 0 1\n\n2 0 0 0 0 0 0 0.5\n");
  EXPECT_NE(errorOf([&] { readTum(quat); }).find(quat + ":3: quaternion (qx qy qz qw) has norm 0.5"),
            std::string::npos);

  const std::string order = write("order.tum", "1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n");
  EXPECT_NE(errorOf([&] { readTum(order); }).find(order + ":2: stamp 1 is not after the previous stamp 1"),
            std::string::npos);

  const std::string kitti = write("k.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 2 0\n");
  EXPECT_NE(errorOf([&] { readKitti(kitti); }).find(kitti + ":2: the 3x3 part is not a rotation"),
            std::string::npos);
  const std::string reflection = write("r.txt", "1 0 0 0 0 1 0 0 0 0 -1 0\n");
  EXPECT_NE(errorOf([&] { readKitti(reflection); }).find(":1: the 3x3 part is not a rotation"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { readKitti(kitti, {0.0}); }).find("2 poses but 1 stamps"), std::string::npos);

  const std::string other = write("o.txt", "1 2 3\n");
  EXPECT_EQ(
      errorOf([&] { readTrajectory(other); }),
      other + ":1: expected 8 numbers (TUM: t tx ty tz qx qy qz qw) or 12 (KITTI: 3x4 matrix [R|t]), got 3");

  const std::string missing = file("does_not_exist.tum");
  EXPECT_EQ(errorOf([&] { readTrajectory(missing); }), "trajectory file '" + missing + "' does not exist");
}

TEST_F(TrajectoryIo, WritersNeverLeaveHalfFiles) {
  // A non-finite pose is refused before anything is written: the old file stays as it was.
  Trajectory good = randomTrajectory(3, 9);
  writeTum(file("keep.tum"), good);
  Trajectory bad = good;
  bad[1].pose.t.x() = std::nan("");
  EXPECT_THROW(writeTum(file("keep.tum"), bad), Error);
  EXPECT_EQ(readTum(file("keep.tum")).size(), 3u);
  EXPECT_FALSE(fs::exists(file("keep.tum.tmp")));
  // An unwritable destination is an error naming it, and leaves nothing behind.
  const std::string in_missing_dir = file("no/such/dir/x.tum");
  EXPECT_NE(errorOf([&] { writeTum(in_missing_dir, good); }).find(in_missing_dir + ".tmp"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(in_missing_dir));
}

}  // namespace
}  // namespace legslam::io
