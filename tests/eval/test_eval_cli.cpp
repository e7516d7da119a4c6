// `legslam eval` end to end: files written to a temp dir, the binary run as a user runs it.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "legslam/eval/metrics.hpp"
#include "legslam/io/metrics_json.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace legslam::eval {
namespace {

namespace fs = std::filesystem;

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("legslam_eval_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  RunResult run(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string command =
        std::string(LEGSLAM_BINARY) + " eval " + args + " >" + out.string() + " 2>" + err.string();
    const int status = std::system(command.c_str());
    RunResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// A loop with a hill at 20 Hz, and an estimate at 10 Hz, offset in time by 0.025 s, that drifts up and
// is rotated and shifted as a whole.
void makeTrajectories(Trajectory& gt, Trajectory& est) {
  for (int k = 0; k <= 2400; ++k) {
    const double t = 100.0 + 0.05 * k;
    const double a = 2.0 * M_PI * k / 2400.0;
    gt.push_back({t, Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())),
                           Eigen::Vector3d(25 * std::sin(a), 25 * (1 - std::cos(a)), 2 * std::sin(2 * a)))});
  }
  const Pose3 shift(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
                    Eigen::Vector3d(1, 2, 3));
  for (int k = 0; k < 1200; ++k) {
    const double t = 100.025 + 0.1 * k;
    const double a = 2.0 * M_PI * (t - 100.0) / 120.0;
    const Pose3 p(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())),
                  Eigen::Vector3d(25 * std::sin(a), 25 * (1 - std::cos(a)), 2 * std::sin(2 * a) + 0.002 * k));
    est.push_back({t, shift * p});
  }
}

TEST_F(EvalCli, JsonIsTheMetricsObjectOfSummaryJson) {
  Trajectory gt, est;
  makeTrajectories(gt, est);
  io::writeTum(path("gt.tum"), gt);
  io::writeTum(path("est.tum"), est);
  const RunResult r = run("--est " + path("est.tum") + " --gt " + path("gt.tum") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"dz", "dxy", "ate_rmse", "rpe_per_100m", "max_abs_dz", "path_length_m"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_TRUE(j[key].is_number()) << key;
  }
  // Exactly what the library gives for the same files (JSON numbers round-trip doubles).
  EXPECT_EQ(j, io::metricsToJson(evaluate(io::readTum(path("est.tum")), io::readTum(path("gt.tum")))));
  // And the numbers are the ones built in: the estimate climbs 0.002 m per pose over 1199 poses.
  EXPECT_NEAR(j["dz"].get<double>(), 0.002 * 1199, 1e-3);
  EXPECT_EQ(j["matched"].get<size_t>(), est.size());
  // Path length of the hilly arc between the first and last estimate stamp, integrated finely here.
  double arc = 0.0;
  const double a0 = 2 * M_PI * 0.025 / 120.0, a1 = 2 * M_PI * (0.025 + 119.9) / 120.0;
  const int steps = 200000;
  for (int i = 0; i < steps; ++i) {
    const double a = a0 + (a1 - a0) * (i + 0.5) / steps;
    arc += std::hypot(25.0, 4 * std::cos(2 * a)) * (a1 - a0) / steps;
  }
  EXPECT_NEAR(j["path_length_m"].get<double>(), arc, 1e-3);
}

TEST_F(EvalCli, TableAndKittiEstimateWithoutGroundTruth) {
  Trajectory gt, est;
  makeTrajectories(gt, est);
  io::writeKitti(path("est.txt"), est);
  const RunResult table = run("--est " + path("est.txt"));
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("path length"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("ground truth:  none"), std::string::npos) << table.out;
  const RunResult json = run("--est " + path("est.txt") + " --json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json j = nlohmann::json::parse(json.out);
  EXPECT_TRUE(j["ate_rmse"].is_null());  // undefined without ground truth: null, never NaN
  EXPECT_TRUE(j["max_abs_dz"].is_null());
  EXPECT_FALSE(j["has_ground_truth"].get<bool>());
  EXPECT_NEAR(j["dxy"].get<double>(), (est.back().pose.t - est.front().pose.t).head<2>().norm(), 1e-9);
}

TEST_F(EvalCli, KittiFilesWithTimesMatchTheTumResult) {
  Trajectory gt, est;
  makeTrajectories(gt, est);
  std::vector<double> gt_stamps, est_stamps;
  for (const auto& p : gt) gt_stamps.push_back(p.t);
  for (const auto& p : est) est_stamps.push_back(p.t);
  io::writeKitti(path("gt.txt"), gt);
  io::writeTimes(path("gt_times.txt"), gt_stamps);
  io::writeKitti(path("est.txt"), est);
  io::writeTimes(path("est_times.txt"), est_stamps);
  const RunResult r = run("--est " + path("est.txt") + " --est-times " + path("est_times.txt") + " --gt " +
                          path("gt.txt") + " --gt-times " + path("gt_times.txt") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const Metrics m = evaluate(est, gt);
  EXPECT_EQ(j["matched"].get<size_t>(), m.matched);
  // KITTI keeps rotations to ~1e-16 and translations exactly: the same metrics up to rounding.
  for (const char* key : {"dz", "dxy", "ate_rmse", "rpe_per_100m", "max_abs_dz", "path_length_m"})
    EXPECT_NEAR(j[key].get<double>(), io::metricsToJson(m)[key].get<double>(), 1e-9) << key;
}

TEST_F(EvalCli, MissingFileIsOneLineNamingItAndExitOne) {
  Trajectory gt, est;
  makeTrajectories(gt, est);
  io::writeTum(path("gt.tum"), gt);
  const std::string missing = path("no_such_estimate.tum");
  const RunResult r = run("--est " + missing + " --gt " + path("gt.tum") + " --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // exactly one line
}

TEST_F(EvalCli, DisjointTimeSpansNameBothFiles) {
  Trajectory gt, est;
  makeTrajectories(gt, est);
  for (auto& p : est) p.t += 1000.0;
  io::writeTum(path("gt.tum"), gt);
  io::writeTum(path("est.tum"), est);
  const RunResult r = run("--est " + path("est.tum") + " --gt " + path("gt.tum"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(path("est.tum")), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(path("gt.tum")), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
}

TEST(MetricsJson, NaNBecomesNullAndRequiredKeysExist) {
  Metrics m;
  m.dz = 0.5;
  const nlohmann::json j = io::metricsToJson(m);
  EXPECT_EQ(j["dz"].get<double>(), 0.5);
  for (const char* key : {"dxy", "ate_rmse", "rpe_per_100m", "max_abs_dz", "path_length_m"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_TRUE(j[key].is_null()) << key;
  }
  EXPECT_EQ(j.dump().find("NaN"), std::string::npos);
}

}  // namespace
}  // namespace legslam::eval
