// End to end on a short simulated loop with ground truth (fixed seed): `legslam sim` then `legslam run`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <vector>
#include <nlohmann/json.hpp>
#include <string>

#include "legslam/io/point_cloud_files.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace fs = std::filesystem;

namespace {

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

// LEGSLAM_E2E_FORMAT=mcap runs every scenario on ROS 2 recordings (`sim --format mcap`) instead of ROS 1 bags.
bool mcapScenarios() {
  const char* f = std::getenv("LEGSLAM_E2E_FORMAT");
  return f && std::string(f) == "mcap";
}
std::string simFormat() { return mcapScenarios() ? " --format mcap" : ""; }
std::string recording() { return mcapScenarios() ? "data.mcap" : "data.bag"; }

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  nlohmann::json j;
  in >> j;
  return j;
}

/// loops.csv: one row per attempt, each a map from column name to text.
std::vector<std::map<std::string, std::string>> readLoopsCsv(const fs::path& p) {
  std::ifstream f(p);
  EXPECT_TRUE(f) << p;
  const auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::stringstream ss(l);
    for (std::string c; std::getline(ss, c, ',');) v.push_back(c);
    return v;
  };
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line.rfind("t_candidate,t_newest,candidate,newest,outcome,", 0), 0u) << line;
  const std::vector<std::string> header = split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(f, line)) {
    const std::vector<std::string> v = split(line);
    EXPECT_EQ(v.size(), header.size()) << line;
    auto& row = rows.emplace_back();
    for (size_t i = 0; i < std::min(v.size(), header.size()); ++i) row[header[i]] = v[i];
  }
  return rows;
}

/// How far each accepted loop's (loops.csv) or revisit factor's (revisits.csv: outcome "factor") registered
/// relative pose (translation) is from the ground truth's between the two keyframes' stamps: a false loop is
/// metres off, a true one centimetres.
std::vector<double> acceptedLoopErrors(const std::vector<std::map<std::string, std::string>>& loops,
                                       const fs::path& ground_truth, const std::string& outcome = "accepted") {
  const auto gt = legslam::io::readTum(ground_truth.string());
  const auto truthAt = [&](double t) {
    const auto it = std::min_element(gt.begin(), gt.end(), [t](const auto& a, const auto& b) {
      return std::abs(a.t - t) < std::abs(b.t - t);
    });
    EXPECT_LT(std::abs(it->t - t), 0.006) << t;
    return it->pose;
  };
  std::vector<double> errors;
  for (const auto& r : loops) {
    if (r.at("outcome") != outcome) continue;
    const Eigen::Vector3d t_meas(std::stod(r.at("x")), std::stod(r.at("y")), std::stod(r.at("z")));
    const legslam::Pose3 truth = truthAt(std::stod(r.at("t_candidate"))).inverse() * truthAt(std::stod(r.at("t_newest")));
    errors.push_back((t_meas - truth.t).norm());
  }
  return errors;
}

class EndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("legslam_e2e_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string bin = LEGSLAM_BINARY;
    ASSERT_EQ(sh(bin + " sim --world factory --seed 7 --length-m 50" + simFormat() + " --out " + (dir_ / "sim").string() +
                     " > /dev/null"),
              0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  /// Runs once per (mode, extra arguments); later calls reuse the summary unless fresh is asked for.
  static nlohmann::json run(const std::string& mode, const std::string& extra_args = "", bool fresh = false) {
    const fs::path out =
        dir_ / (extra_args.empty() ? "run_" + mode
                                   : "run_" + mode + "_" + std::to_string(std::hash<std::string>{}(extra_args)));
    if (!fresh && fs::exists(out / "summary.json")) return readJson(out / "summary.json");
    const std::string cmd = std::string(LEGSLAM_BINARY) + " run " + (dir_ / "sim" / recording()).string() +
                            " --config " + (dir_ / "sim" / "config.yaml").string() + " --out " + out.string() +
                            " --mode " + mode + " --gt " + (dir_ / "sim" / "ground_truth.tum").string() +
                            " --quiet " + extra_args;
    EXPECT_EQ(sh(cmd), 0) << cmd;
    return readJson(out / "summary.json");
  }

  static fs::path dir_;
};
fs::path EndToEnd::dir_;

TEST_F(EndToEnd, BaselineCompletesWithinOnePercentAte) {
  const auto s = run("off");
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_FALSE(s["diverged"].get<bool>());
  const double path = s["metrics"]["path_length_m"].get<double>();
  EXPECT_GT(path, 40.0);
  EXPECT_LT(s["metrics"]["ate_rmse"].get<double>(), 0.01 * path);
  EXPECT_GT(s["counts"]["keyframes"].get<int>(), 20);
  EXPECT_TRUE(s["diagnostics"].contains("degenerate_scans"));
  // The output contract's files exist and the trajectory has a pose per scan.
  const fs::path out = dir_ / "run_off";
  for (const char* f : {"trajectory.tum", "keyframes.tum", "map.pcd", "summary.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_EQ(legslam::io::readTum((out / "trajectory.tum").string()).size(), s["counts"]["scans"].get<size_t>());
}

TEST_F(EndToEnd, ParallelLaneHoldsElevation) {
  // On 50 m the LiDAR lane barely drifts in z (measured max |dz| 0.070 m off, 0.073 m parallel: both the
  // contact chain's per-step noise); the lane's gain shows on longer loops (EndToEndImuTilt, docs/results.md).
  // Here it must hold elevation along the whole run and cost nothing beyond noise.
  const auto off = run("off");
  const auto par = run("parallel");
  EXPECT_TRUE(par["completed"].get<bool>());
  EXPECT_TRUE(par["diagnostics"]["kinematic_lane_active"].get<bool>());
  EXPECT_LT(par["metrics"]["max_abs_dz"].get<double>(), 0.1);
  EXPECT_LT(par["metrics"]["max_abs_dz"].get<double>(), off["metrics"]["max_abs_dz"].get<double>() + 0.01);
  EXPECT_LT(par["metrics"]["dz"].get<double>(), 0.1);
  const double path = par["metrics"]["path_length_m"].get<double>();
  EXPECT_LT(par["metrics"]["ate_rmse"].get<double>(), 0.01 * path);
}

TEST_F(EndToEnd, LoopClosureBringsTheLoopEndNearZero) {
  // The simulated loop ends where it started: with loop closure the end-of-loop discrepancy vanishes in
  // every mode (measured 0.003-0.017 m against 0.02-0.05 m without).
  for (const char* mode : {"off", "serial", "parallel"}) {
    const auto lc = run(mode, "--loop-closure");
    EXPECT_TRUE(lc["completed"].get<bool>()) << mode;
    EXPECT_GE(lc["loop_closure"]["accepted"].get<int>(), 1) << mode;
    EXPECT_LT(lc["metrics"]["dz"].get<double>(), 0.03) << mode;
    EXPECT_LT(lc["metrics"]["dxy"].get<double>(), 0.03) << mode;
  }
  EXPECT_FALSE(run("off")["loop_closure"]["enabled"].get<bool>()) << "off by default";
  EXPECT_LT(run("off", "--loop-closure")["metrics"]["dz"].get<double>(), run("off")["metrics"]["dz"].get<double>());
}

TEST_F(EndToEnd, LoopsCsvListsEveryAttemptAndAcceptedLoopsMatchTheGroundTruth) {
  // loops.csv has a row per attempt with its outcome; an accepted loop's registered relative pose is checked
  // against the simulator's ground truth at the two keyframes' stamps: a false loop is metres off, a true one
  // centimetres (here up to 0.052 m; on two laps of the 706 m factory loop the 137 accepted loops were off by
  // 0.016 m median, 0.067 m at most, in height 5 mm median).
  const auto s = run("parallel", "--loop-closure");
  const fs::path out = dir_ / ("run_parallel_" + std::to_string(std::hash<std::string>{}("--loop-closure")));
  const auto loops = readLoopsCsv(out / "loops.csv");
  const std::set<std::string> outcomes = {"accepted", "unregistered", "fitness", "gate",
                                           "ambiguous", "inconsistent", "pending"};
  for (const auto& r : loops) EXPECT_EQ(outcomes.count(r.at("outcome")), 1u) << r.at("outcome");
  const std::vector<double> errors = acceptedLoopErrors(loops, dir_ / "sim" / "ground_truth.tum");
  for (double e : errors) EXPECT_LT(e, 0.1);
  EXPECT_EQ(loops.size(), s["loop_closure"]["candidates"].get<size_t>());
  EXPECT_EQ(errors.size(), s["loop_closure"]["accepted"].get<size_t>());
  EXPECT_GE(errors.size(), 1u);
  run("off");
  EXPECT_FALSE(fs::exists(dir_ / "run_off" / "loops.csv")) << "written only with loop closure on";
}

TEST_F(EndToEnd, MapSavingKeepsTheUsersFilesAndWritesKeyframeClouds) {
  const fs::path out = dir_ / "map_saving";
  fs::create_directories(out / "keyframe_clouds");
  { std::ofstream(out / "notes.txt") << "mine"; }
  { std::ofstream(out / "keyframe_clouds" / "README") << "mine too"; }
  const std::string sim = (dir_ / "sim").string();
  const std::string cmd = std::string(LEGSLAM_BINARY) + " run " + sim + "/" + recording() + " --config " + sim +
                          "/config.yaml --mode off --quiet --keyframe-clouds --map-leaf 0.5 --out " + out.string();
  ASSERT_EQ(sh(cmd), 0) << cmd;
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  EXPECT_TRUE(fs::exists(out / "keyframe_clouds" / "README"));
  const auto keyframes = legslam::io::readTum((out / "keyframes.tum").string());
  const auto poses = legslam::io::readTum((out / "keyframe_clouds" / "poses.tum").string());
  ASSERT_EQ(poses.size(), keyframes.size());
  ASSERT_TRUE(fs::exists(out / "keyframe_clouds" / "000000.pcd"));
  for (size_t k = 0; k < poses.size(); ++k) {
    EXPECT_DOUBLE_EQ(poses[k].t, keyframes[k].t);
    // T_world_lidar = T_world_base * T_base_lidar, with the simulator's LiDAR 0.1 m ahead and 0.25 m up.
    EXPECT_NEAR((poses[k].pose.t - keyframes[k].pose.t).norm(), std::hypot(0.1, 0.25), 1e-6) << k;
  }
  const auto first = legslam::io::readPcd((out / "keyframe_clouds" / "000000.pcd").string());
  EXPECT_GT(first.points.size(), 1000u);
  // A coarser voxel gives a smaller global map than the default 0.2 m one.
  const size_t coarse = legslam::io::readPcd((out / "map.pcd").string()).points.size();
  run("off");
  const size_t fine = legslam::io::readPcd((dir_ / "run_off" / "map.pcd").string()).points.size();
  EXPECT_LT(coarse, fine / 2);
}

TEST_F(EndToEnd, SymmetricFusionWeighsFkStepsByTheirCovariance) {
  // FK odometry from raw joints reports a covariance that grows with the contact quality: every step is
  // weighted by it. The simulated controller publishes a constant covariance: its steps fall back to the
  // configured sigmas, and the summary says how many did.
  const auto off = run("off");
  const auto fk = run("symmetric", "--set kinematic.source=joints");
  EXPECT_EQ(fk["mode"].get<std::string>(), "symmetric");
  EXPECT_TRUE(fk["completed"].get<bool>());
  EXPECT_TRUE(fk["diagnostics"]["kinematic_lane_active"].get<bool>());
  EXPECT_EQ(fk["diagnostics"]["leg_steps_without_covariance"].get<int>(), 0);
  EXPECT_LT(fk["metrics"]["max_abs_dz"].get<double>(), off["metrics"]["max_abs_dz"].get<double>());
  EXPECT_LT(fk["metrics"]["ate_rmse"].get<double>(), 0.01 * fk["metrics"]["path_length_m"].get<double>());
  const auto controller = run("symmetric");
  EXPECT_GT(controller["diagnostics"]["leg_steps_without_covariance"].get<int>(), 10);
}

TEST_F(EndToEnd, MissingLegOdometryDegradesToTheBaseline) {
  const auto off = run("off");
  // Point the leg-odometry topic at one the bag lacks: the run completes as the baseline and says so.
  const fs::path patched = dir_ / "missing_leg.yaml";
  {
    std::ifstream in(dir_ / "sim" / "config.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string key = "leg_odometry: /leg_odom";
    const auto pos = text.find(key);
    ASSERT_NE(pos, std::string::npos) << "sim config changed its leg odometry topic";
    text.replace(pos, key.size(), "leg_odometry: /not_in_bag");
    std::ofstream(patched) << text;
  }
  const fs::path out = dir_ / "run_missing";
  const std::string cmd = std::string(LEGSLAM_BINARY) + " run " + (dir_ / "sim" / recording()).string() + " --config " +
                          patched.string() + " --out " + out.string() + " --mode parallel --no-map --quiet";
  ASSERT_EQ(sh(cmd), 0);
  const auto s = readJson(out / "summary.json");
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_FALSE(s["diagnostics"]["kinematic_lane_active"].get<bool>());
  ASSERT_FALSE(s["warnings"].empty());
  EXPECT_NE(s["warnings"][0].get<std::string>().find("/not_in_bag"), std::string::npos);
  // Same answer as the baseline, pose for pose.
  const auto a = legslam::io::readTum((dir_ / "run_off" / "trajectory.tum").string());
  const auto b = legslam::io::readTum((out / "trajectory.tum").string());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i].pose.t - b[i].pose.t).norm(), 1e-9) << i;
}

TEST_F(EndToEnd, NineAxisImuOrientationInitializesAsWell) {
  // The simulator publishes an AHRS-like orientation; initializing roll/pitch from it must work as well as
  // gravity alignment from the accelerometer (6-axis).
  const auto s = run("off", "--set imu.use_orientation=true");
  EXPECT_TRUE(s["completed"].get<bool>());
  const double path = s["metrics"]["path_length_m"].get<double>();
  EXPECT_LT(s["metrics"]["ate_rmse"].get<double>(), 0.01 * path);
}

TEST_F(EndToEnd, ContactsFromJointEffortMatchTheFootForceTopic) {
  // robot.contact_from_effort: the foot forces come from the joint efforts through the URDF's Jacobians
  // instead of the /foot_contacts topic. The simulator's efforts hold its foot forces, so contact switches
  // and results must agree.
  const auto topic = run("parallel", "--set kinematic.source=joints");
  const auto effort = run("parallel", "--set kinematic.source=joints robot.contact_from_effort=true");
  const double switches = topic["kinematic_fk"]["contact_switches"].get<double>();
  EXPECT_GT(switches, 100);
  EXPECT_NEAR(effort["kinematic_fk"]["contact_switches"].get<double>(), switches, 0.01 * switches);
  EXPECT_NEAR(effort["metrics"]["max_abs_dz"].get<double>(), topic["metrics"]["max_abs_dz"].get<double>(), 0.01);
}

TEST_F(EndToEnd, LegOdometryFromRawJointsAlsoHoldsElevation) {
  // kinematic.source joints: legslam's own FK leg odometry (joint states + foot contacts through the URDF)
  // replaces the controller's; the kinematic lane must still beat the baseline's elevation error.
  const auto off = run("off");
  const auto fk = run("parallel", "--set kinematic.source=joints");
  EXPECT_TRUE(fk["completed"].get<bool>());
  EXPECT_TRUE(fk["diagnostics"]["kinematic_lane_active"].get<bool>());
  EXPECT_GT(fk["kinematic_fk"]["samples"].get<size_t>(), 1000u);
  EXPECT_LT(fk["metrics"]["max_abs_dz"].get<double>(), off["metrics"]["max_abs_dz"].get<double>());
  const double path = fk["metrics"]["path_length_m"].get<double>();
  EXPECT_LT(fk["metrics"]["ate_rmse"].get<double>(), 0.01 * path);
}

TEST_F(EndToEnd, BadGroundTruthFileFailsBeforeTheRun) {
  // A malformed --gt file is an error naming it, found before the bag is processed (not after its outputs).
  const fs::path gt = dir_ / "bad_gt.tum";
  std::ofstream(gt) << "0.0 1 2 3\n";
  const fs::path out = dir_ / "run_bad_gt";
  const fs::path err = dir_ / "bad_gt.err";
  const std::string cmd = std::string(LEGSLAM_BINARY) + " run " + (dir_ / "sim" / recording()).string() + " --config " +
                          (dir_ / "sim" / "config.yaml").string() + " --out " + out.string() + " --gt " + gt.string() +
                          " --quiet 2> " + err.string();
  EXPECT_NE(sh(cmd), 0);
  std::ifstream in(err);
  std::string line;
  std::getline(in, line);
  EXPECT_NE(line.find(gt.string()), std::string::npos) << line;
  EXPECT_FALSE(fs::exists(out / "trajectory.tum"));
}

TEST_F(EndToEnd, SameInputSameAnswer) {
  const auto first = run("parallel");
  const auto a = legslam::io::readTum((dir_ / "run_parallel" / "trajectory.tum").string());
  const auto second = run("parallel", "", /*fresh=*/true);
  const auto b = legslam::io::readTum((dir_ / "run_parallel" / "trajectory.tum").string());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].pose.t, b[i].pose.t) << i;
}

// PNG width and height from the IHDR chunk (bytes 16..23, big-endian): the file is a PNG of the asked size.
std::pair<uint32_t, uint32_t> pngSize(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  unsigned char b[24] = {};
  in.read(reinterpret_cast<char*>(b), 24);
  if (!in || b[1] != 'P' || b[2] != 'N' || b[3] != 'G') return {0, 0};
  const auto be = [&](int o) { return (uint32_t(b[o]) << 24) | (uint32_t(b[o + 1]) << 16) | (uint32_t(b[o + 2]) << 8) | b[o + 3]; };
  return {be(16), be(20)};
}

TEST_F(EndToEnd, ReportDrawsTheRunsAndTabulatesTheirSummaries) {
  const auto off = run("off"), parallel = run("parallel");
  const fs::path report = dir_ / "report";
  const std::string cmd = std::string(LEGSLAM_BINARY) + " report " + (dir_ / "run_off").string() + " " +
                          (dir_ / "run_parallel").string() + " --out " + report.string() + " --quiet";
  ASSERT_EQ(sh(cmd), 0) << cmd;
  // One set of figures for the bag (ground truth recorded in the summaries), one map per run.
  for (const char* f : {"sim_top_view.png", "sim_error.png", "sim_map_run_off__baseline__off__.png",
                        "sim_map_run_parallel__parallel_.png"}) {
    EXPECT_EQ(pngSize(report / f), (std::pair<uint32_t, uint32_t>{1100, 800})) << f;
  }
  EXPECT_EQ(pngSize(report / "sim_elevation.png"), (std::pair<uint32_t, uint32_t>{1100, 560}));
  std::ifstream in(report / "index.html");
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto* s : {&off, &parallel}) {
    char dz[32];
    std::snprintf(dz, sizeof(dz), "<td>%.3f</td>", (*s)["metrics"]["dz"].get<double>());
    EXPECT_NE(html.find(dz), std::string::npos) << "index.html lacks " << dz;
  }
  EXPECT_NE(html.find("ground_truth.tum"), std::string::npos);
  EXPECT_NE(html.find("<img src=\"sim_top_view.png\""), std::string::npos);
  // Not a run directory: one line naming it, non-zero exit, nothing written.
  const fs::path err = dir_ / "report.err";
  EXPECT_NE(sh(std::string(LEGSLAM_BINARY) + " report " + (dir_ / "sim").string() + " --out " +
               (dir_ / "report_bad").string() + " 2> " + err.string()),
            0);
  std::ifstream e(err);
  std::string line;
  std::getline(e, line);
  EXPECT_NE(line.find((dir_ / "sim").string()), std::string::npos) << line;
  EXPECT_FALSE(fs::exists(dir_ / "report_bad" / "index.html"));
}

TEST_F(EndToEnd, TwoThreadsSameAnswer) {
  // --threads 2: the bag read ahead on a second thread, the neighbour search on two; the same trajectory.
  run("parallel");
  const auto a = legslam::io::readTum((dir_ / "run_parallel" / "trajectory.tum").string());
  const auto s = run("parallel", "--threads 2");
  EXPECT_EQ(s["timing"]["threads"], 2);
  const fs::path dir = dir_ / ("run_parallel_" + std::to_string(std::hash<std::string>{}("--threads 2")));
  const auto b = legslam::io::readTum((dir / "trajectory.tum").string());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].pose.t, b[i].pose.t) << i;
    EXPECT_EQ(a[i].pose.q.coeffs(), b[i].pose.q.coeffs()) << i;
  }
}

TEST_F(EndToEnd, Ros2RecordingSameAnswer) {
  // The same simulated run recorded as ROS 2 MCAP (`sim --format mcap`, zstd chunks): the same trajectory bytes.
  run("parallel");
  const fs::path mcap_dir = dir_ / "sim_mcap";
  const std::string bin = LEGSLAM_BINARY;
  ASSERT_EQ(sh(bin + " sim --world factory --seed 7 --length-m 50 --format mcap --lz4 --out " + mcap_dir.string() +
               " > /dev/null"),
            0);
  const fs::path out = dir_ / "run_parallel_mcap";
  const std::string cmd = bin + " run " + (mcap_dir / "data.mcap").string() + " --config " +
                          (mcap_dir / "config.yaml").string() + " --out " + out.string() + " --mode parallel --gt " +
                          (mcap_dir / "ground_truth.tum").string() + " --quiet";
  ASSERT_EQ(sh(cmd), 0) << cmd;
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const std::string a = bytes(dir_ / "run_parallel" / "trajectory.tum"), b = bytes(out / "trajectory.tum");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(bytes(dir_ / "sim" / "ground_truth.tum"), bytes(mcap_dir / "ground_truth.tum"));
}

double metric(const nlohmann::json& s, const char* key) { return s["metrics"][key].get<double>(); }

/// A simulated bag of its own in a temporary directory (removed at the end), for tests that need other
/// simulator options than the EndToEnd fixture's.
class SimulatedSequence {
 public:
  SimulatedSequence(const std::string& name, const std::string& sim_args)
      : dir_(fs::temp_directory_path() / ("legslam_e2e_" + name + "_" + std::to_string(::getpid()))),
        sim_((dir_ / "sim").string()) {
    fs::remove_all(dir_);
    ok_ = sh(std::string(LEGSLAM_BINARY) + " sim " + sim_args + simFormat() + " --quiet --out " + sim_) == 0;
  }
  ~SimulatedSequence() { fs::remove_all(dir_); }
  bool ok() const { return ok_; }
  /// Where run(name, ...) writes its outputs, and the simulation's ground truth.
  fs::path out(const std::string& name) const { return dir_ / name; }
  fs::path groundTruth() const { return fs::path(sim_) / "ground_truth.tum"; }

  /// `legslam info --json` on the recording.
  nlohmann::json info() const {
    const fs::path out = dir_ / "info.json";
    EXPECT_EQ(sh(std::string(LEGSLAM_BINARY) + " info --json " + sim_ + "/" + recording() + " > " + out.string()), 0);
    return readJson(out);
  }

  /// `legslam run` on the bag with its ground truth; returns summary.json.
  nlohmann::json run(const std::string& name, const std::string& args) const {
    const std::string out = (dir_ / name).string();
    const std::string cmd = std::string(LEGSLAM_BINARY) + " run " + sim_ + "/" + recording() + " --config " + sim_ +
                            "/config.yaml --gt " + sim_ + "/ground_truth.tum --quiet --no-map --out " + out + " " +
                            args;
    EXPECT_EQ(sh(cmd), 0) << cmd;
    return readJson(fs::path(out) / "summary.json");
  }

 private:
  fs::path dir_;
  std::string sim_;
  bool ok_ = false;
};

}  // namespace

TEST(EndToEndGnss, GnssFactorsRemoveHorizontalDrift) {
  // 250 m factory loop with a 5 Hz GNSS receiver (0.3 m horizontal noise). Measured: dxy 0.56 m without
  // GNSS, 0.14 m with; with gnss.use_elevation dz also drops (1.25 -> 0.84 m).
  // Revisits off: their pull at the loop's end would take the drift away before GNSS could.
  const SimulatedSequence seq("gnss", "--world factory --seed 1 --length-m 250 --gnss");
  ASSERT_TRUE(seq.ok());
  const std::string off = "--mode off --set revisit.enabled=false";
  const auto without = seq.run("without", off + " --set 'topics.gnss=\"\"'");
  const auto with = seq.run("with", off);
  const auto with_z = seq.run("with_z", off + " --set gnss.use_elevation=true");
  EXPECT_FALSE(without.contains("gnss"));
  EXPECT_TRUE(with["gnss"]["aligned"].get<bool>());
  EXPECT_GT(with["gnss"]["factors"].get<int>(), 30);
  EXPECT_LT(metric(with, "dxy"), 0.5 * metric(without, "dxy"));
  EXPECT_LT(metric(with, "dxy"), 0.3);
  EXPECT_NEAR(metric(with, "dz"), metric(without, "dz"), 0.1) << "GNSS elevation is ignored by default";
  EXPECT_LT(metric(with_z, "dz"), metric(without, "dz") - 0.2);
}

TEST(EndToEndRevisit, TheOldMapPullsTheLoopsEndBackWithLoopClosureOff) {
  // 150 m factory loop whose last metres walk over its start. With revisit registration (the default) each of
  // those keyframes is registered against the first pass and pulls the pose back; the final solve spreads the
  // correction over the loop. Measured (off): end dz 0.422 -> 0.016 m, dxy 0.040 -> 0.016 m, ATE 0.105 ->
  // 0.034 m, max |dz| 0.494 -> 0.057 m, 12 factors; parallel max |dz| 0.114 -> 0.122 m (2026-12-24).
  const SimulatedSequence seq("revisit", "--world factory --seed 1 --length-m 150");
  ASSERT_TRUE(seq.ok());
  const auto off = seq.run("off", "--mode off");
  const auto drift = seq.run("off_no_revisits", "--mode off --set revisit.enabled=false");
  const auto parallel = seq.run("parallel", "--mode parallel");
  const auto parallel_drift = seq.run("parallel_no_revisits", "--mode parallel --set revisit.enabled=false");
  EXPECT_TRUE(off["revisit"]["enabled"].get<bool>()) << "on by default";
  EXPECT_GE(off["revisit"]["factors"].get<int>(), 5);
  EXPECT_EQ(drift["revisit"]["factors"].get<int>(), 0);
  EXPECT_GT(metric(drift, "dz"), 0.2) << "the drift the revisits take out";
  EXPECT_LT(metric(off, "dz"), 0.05);
  EXPECT_LT(metric(off, "dxy"), 0.05);
  EXPECT_LT(metric(off, "max_abs_dz"), 0.5 * metric(drift, "max_abs_dz")) << "along the whole run, not only at its end";
  EXPECT_LT(metric(off, "ate_rmse"), 0.6 * metric(drift, "ate_rmse"));
  EXPECT_LE(metric(parallel, "max_abs_dz"), metric(parallel_drift, "max_abs_dz") + 0.02);
  EXPECT_LT(metric(parallel, "dz"), 0.05);
  EXPECT_LT(metric(parallel, "dxy"), 0.05);
  // revisits.csv lists every registration tried; those that became factors are the true relative poses.
  const auto tried = readLoopsCsv(seq.out("off") / "revisits.csv");
  EXPECT_EQ(static_cast<int>(tried.size()), off["revisit"]["candidates"].get<int>());
  const std::vector<double> errors = acceptedLoopErrors(tried, seq.groundTruth(), "factor");
  EXPECT_EQ(static_cast<int>(errors.size()), off["revisit"]["factors"].get<int>());
  for (double e : errors) EXPECT_LT(e, 0.1) << "a false revisit";
  EXPECT_FALSE(fs::exists(seq.out("off_no_revisits") / "revisits.csv")) << "written only with revisits on";
}

TEST(EndToEndLaps, OldPassesReleaseTheirCloudsAndTheEstimateStaysAsItWas) {
  // Three laps of a 60 m factory loop (~95 s each with the stop between), keyframe retirement on (the
  // default, mapping.retire_after: 60) and off: the keyframes of lap two release their clouds where lap three
  // has passed the same place more than a minute ago; the first lap keeps its clouds, and the run ends before
  // the rest of lap two could go. The estimate must not suffer: the submap only ever used the newest keyframe
  // of each cell, and revisits find the first lap.
  // Measured: 20 of 183 keyframes retired; parallel ATE 0.023 / 0.023 m, max abs dz 0.098 / 0.098 m with
  // retirement and without (2026-12-24).
  const SimulatedSequence seq("laps", "--world factory --seed 1 --length-m 60 --laps 3 --lidar-columns 900");
  ASSERT_TRUE(seq.ok());
  const auto kept = seq.run("kept", "--mode parallel --set mapping.retire_after=0");
  const auto retired = seq.run("retired", "--mode parallel");
  EXPECT_EQ(kept["counts"]["keyframes_retired"].get<int>(), 0);
  const int keyframes = retired["counts"]["keyframes"].get<int>();
  const int released = retired["counts"]["keyframes_retired"].get<int>();
  EXPECT_GT(released, keyframes / 20) << keyframes;
  EXPECT_LT(released, keyframes / 3) << "the first lap and the unsettled end keep theirs";
  EXPECT_NEAR(metric(retired, "ate_rmse"), metric(kept, "ate_rmse"), 0.02);
  EXPECT_NEAR(metric(retired, "max_abs_dz"), metric(kept, "max_abs_dz"), 0.03);
  EXPECT_LT(metric(retired, "ate_rmse"), 0.1);
}

TEST(EndToEndCity, LoopsCloseInARepetitiveStreetAndNoneIsFalse) {
  // 400 m around a city block whose facades are one module repeated (pillars exactly every 5 m), with the
  // simulator's biased LiDAR (2.1 m of elevation drift and 0.9 m horizontally without help). The alignment one
  // pillar spacing off fits as many features as the true one, which made every attempt ambiguous before loop
  // closure compared alignments by the features only one of them explains. Measured (900 columns): loop closure
  // (revisits off) 5 accepted, all within 0.03 m of the truth, one false registration (2.4 m off) refused as
  // ambiguous, end dxy 0.006 m; revisits alone: off end dxy 0.038 m, parallel 0.017 m.
  const SimulatedSequence seq("city", "--world city --seed 1 --lidar-columns 900");
  ASSERT_TRUE(seq.ok());
  const auto drift = seq.run("drift", "--mode off --set revisit.enabled=false");
  const auto lc = seq.run("lc", "--mode off --loop-closure --set revisit.enabled=false");
  const auto revisits = seq.run("revisits", "--mode off");
  const auto parallel = seq.run("parallel", "--mode parallel");
  EXPECT_GT(metric(drift, "dxy"), 0.3) << "the drift loop closure and revisits take out";
  const auto loops = readLoopsCsv(seq.out("lc") / "loops.csv");
  const std::vector<double> errors = acceptedLoopErrors(loops, seq.groundTruth());
  EXPECT_GE(errors.size(), 2u);
  for (double e : errors) EXPECT_LT(e, 0.1) << "a false loop";
  // What the inlier count alone said: a rival alignment with 0.8 of the inliers made a loop ambiguous.
  int rivals_as_good = 0;
  for (const auto& r : loops) {
    rivals_as_good += r.at("outcome") == "accepted" &&
                      std::stod(r.at("alternative_inliers")) >= 0.8 * std::stod(r.at("inliers"));
  }
  EXPECT_GE(rivals_as_good, 1) << "accepted loops whose rival fits nearly as many features";
  EXPECT_LT(metric(lc, "dxy"), 0.05);
  EXPECT_LT(metric(lc, "dz"), 0.05);
  EXPECT_GE(revisits["revisit"]["factors"].get<int>(), 3);
  EXPECT_LT(metric(revisits, "dxy"), 0.05);
  EXPECT_LT(metric(parallel, "dxy"), 0.05);
  EXPECT_LT(metric(revisits, "ate_rmse"), 0.5 * metric(drift, "ate_rmse"));
}

/// The preset `legslam info` proposes for `topic` (null when none fits).
nlohmann::json proposedPreset(const nlohmann::json& info, const std::string& topic) {
  for (const auto& t : info["topics"])
    if (t["name"] == topic) return t.value("lidar_preset", nlohmann::json(nullptr));
  ADD_FAILURE() << "no topic " << topic;
  return nullptr;
}

TEST(EndToEndSensors, AMid360WithoutRingsTracksAndTheLaneHoldsItsElevation) {
  // 100 m factory walk with the simulated Livox Mid-360 (non-repetitive, CustomMsg and PointCloud2 forms; its
  // config names lidar_preset: mid360, so the point extractor registers it without rings). Measured: ATE off
  // 0.036 m, parallel 0.027 m; max |dz| off 0.054 m, parallel 0.074 m; the PointCloud2 form gives the same.
  const SimulatedSequence seq("mid360", "--world factory --seed 3 --length-m 100 --lidar mid360");
  ASSERT_TRUE(seq.ok());
  const auto info = seq.info();
  EXPECT_EQ(proposedPreset(info, "/livox/lidar"), "mid360");
  EXPECT_EQ(proposedPreset(info, "/livox/lidar_points"), "mid360");
  const auto off = seq.run("off", "--mode off");
  const auto parallel = seq.run("parallel", "--mode parallel");
  const auto cloud = seq.run("cloud", "--mode off --set topics.lidar=/livox/lidar_points");
  const double path = metric(off, "path_length_m");
  EXPECT_GT(path, 90.0);
  for (const auto* s : {&off, &parallel, &cloud}) {
    EXPECT_FALSE((*s)["diverged"].get<bool>());
    EXPECT_EQ((*s)["diagnostics"]["failed_matches"].get<int>(), 0);
    EXPECT_LT(metric(*s, "ate_rmse"), 0.005 * path);
  }
  EXPECT_LT(metric(parallel, "max_abs_dz"), 0.1);
  EXPECT_NEAR(metric(cloud, "ate_rmse"), metric(off, "ate_rmse"), 0.002) << "both message forms are one scan";
}

TEST(EndToEndSensors, ADenseOusterIsThinnedAndTracksAsWell) {
  // 60 m factory walk with the simulated OS1-64 (64 rings x 1024, Ouster's uint32 ns `t`): its preset thins
  // each scan to ~20000 points for the point extractor. Measured: ATE 0.023 m off and parallel, max |dz| 0.029 m.
  const SimulatedSequence seq("os1", "--world factory --seed 3 --length-m 60 --lidar os1-64");
  ASSERT_TRUE(seq.ok());
  EXPECT_EQ(proposedPreset(seq.info(), "/ouster/points"), "os1-64");
  const auto off = seq.run("off", "--mode off");
  const auto parallel = seq.run("parallel", "--mode parallel");
  const double path = metric(off, "path_length_m");
  EXPECT_GT(path, 50.0);
  for (const auto* s : {&off, &parallel}) {
    EXPECT_FALSE((*s)["diverged"].get<bool>());
    EXPECT_LT(metric(*s, "ate_rmse"), 0.005 * path);
    EXPECT_LT(metric(*s, "max_abs_dz"), 0.1);
  }
}

TEST(EndToEndOcclusion, ParallelCompletesTheLoopThroughAnOccludedStretch) {
  // 50 m factory loop whose LiDAR sees only a 10 deg sector ahead for 5 s (scans 20-25 s after the start):
  // ~50 scans cannot be matched, the estimator carries on with IMU and leg odometry and re-registers when the
  // view clears. The keyframes the LiDAR could not register are held by the legs in every axis (parallel);
  // the baseline has the IMU alone. Measured: parallel ATE 0.021 m (0.020 m on the same loop unoccluded),
  // largest error 0.061 m, max |dz| 0.074 m; off ATE 0.026 m, largest error 0.075 m (0.237 m before the
  // prediction's covariance was tracked, 2026-12-22).
  const SimulatedSequence seq("occluded", "--world factory --seed 7 --length-m 50 --occlude 20:5");
  ASSERT_TRUE(seq.ok());
  const auto parallel = seq.run("parallel", "--mode parallel");
  const auto off = seq.run("off", "--mode off");
  for (const auto* s : {&parallel, &off}) {
    EXPECT_TRUE((*s)["completed"].get<bool>());
    EXPECT_FALSE((*s)["diverged"].get<bool>());
    EXPECT_GE((*s)["diagnostics"]["failed_matches"].get<int>(), 45);
    EXPECT_GE((*s)["diagnostics"]["divergence_episodes"].get<int>(), 1);
  }
  EXPECT_LT(metric(parallel, "ate_rmse"), 0.05);
  EXPECT_LT(metric(parallel, "ate_max"), 0.1);
  EXPECT_LT(metric(parallel, "max_abs_dz"), 0.12);
  EXPECT_LT(metric(off, "ate_rmse"), 0.1);
  EXPECT_LT(metric(parallel, "ate_max"), metric(off, "ate_max"));
}

TEST(EndToEndPark, ABlindStretchInTheParkIsAnEpisodeAndTheRunComesBack) {
  // 100 m park loop (legslam sim --world park) whose LiDAR sees nothing for 8 s, 40 s in (a forced loss): the
  // stretch is reported as an episode, the pose is carried by the IMU (and the legs in parallel mode), the
  // LiDAR lane re-registers when the view comes back, and the run ends within 1 % ATE. Measured: ATE 0.067 /
  // 0.068 m (parallel / off), largest error 0.27 / 0.12 m, 80 scans unmatched.
  const SimulatedSequence seq("park_blind", "--world park --seed 1 --length-m 100 --occlude 40:8:0");
  ASSERT_TRUE(seq.ok());
  for (const char* mode : {"off", "parallel"}) {
    const auto s = seq.run(std::string("blind_") + mode, std::string("--mode ") + mode);
    EXPECT_TRUE(s["completed"].get<bool>()) << mode;
    EXPECT_FALSE(s["diverged"].get<bool>()) << mode;
    EXPECT_FALSE(s["diagnostics"]["lost_at_end"].get<bool>()) << mode;
    EXPECT_EQ(s["diagnostics"]["divergence_episodes"].get<int>(), 1) << mode;
    EXPECT_GE(s["diagnostics"]["failed_matches"].get<int>(), 75) << mode;
    EXPECT_LT(metric(s, "ate_rmse"), 0.01 * metric(s, "path_length_m")) << mode;
    EXPECT_LT(metric(s, "ate_max"), 0.5) << mode;
  }
}

TEST(EndToEndSlip, SlipDetectionKeepsTheFkLaneFromDraggingElevation) {
  // 100 m factory loop with 12 foot slips per minute, leg odometry from raw joints (kinematic.source joints),
  // the FK odometry's IMU corrected by the estimator's bias (robot.estimator_imu_bias, which gives it its
  // best attitude on a run this short). Slips are caught twice: by the FK odometry (a stance foot moving) and
  // by the kinematic lane (a step whose height disagrees with the LiDAR's or jumps against the IMU). Measured
  // max |dz| (2026-12-24, revisits on, the lane re-levelled only since its previous correction): baseline
  // 0.112 m; neither 0.102 m; the lane only 0.063 m; both (with the climb state) 0.057 m (before revisits:
  // 0.238, 0.380, 0.092, 0.099 m; before the window's prior stopped folding revisits in when rebuilt,
  // smoother.cpp: 0.111, 0.084, 0.044, 0.055 m).
  const SimulatedSequence seq("slip", "--world factory --seed 3 --length-m 100 --slip-rate 12");
  ASSERT_TRUE(seq.ok());
  const auto off = seq.run("off", "--mode off");
  const std::string fk = "--mode parallel --set kinematic.source=joints robot.estimator_imu_bias=true";
  const auto both = seq.run("detect", fk);
  // Without the FK odometry's own check the chain drifts by the slips the lane misses, which the climb state
  // (on by default for FK odometry) would follow: it goes with the FK check (docs/kinematic_lane.md).
  const std::string unchecked = " robot.slip_velocity=1000 kinematic.lidar_climb=false";
  const auto lane_only = seq.run("blind", fk + unchecked);
  const auto neither = seq.run("neither", fk + unchecked + " kinematic.slip_detect=false");
  std::printf("max |dz|: off %.3f, both %.3f, lane only %.3f, neither %.3f\n", metric(off, "max_abs_dz"),
              metric(both, "max_abs_dz"), metric(lane_only, "max_abs_dz"), metric(neither, "max_abs_dz"));
  EXPECT_GT(both["kinematic_fk"]["slips"].get<int>(), 5);
  EXPECT_EQ(lane_only["kinematic_fk"]["slips"].get<int>(), 0);
  EXPECT_GT(lane_only["diagnostics"]["kinematic_lane"]["slips"].get<int>(), 0);
  EXPECT_LT(metric(lane_only, "max_abs_dz"), 0.7 * metric(neither, "max_abs_dz"));
  EXPECT_LT(metric(both, "max_abs_dz"), metric(off, "max_abs_dz"));
  EXPECT_LT(metric(lane_only, "max_abs_dz"), metric(off, "max_abs_dz"));
  EXPECT_LT(metric(both, "dz"), 0.1);
}

TEST(EndToEndSlip, TheImuCheckCatchesTheControllersSinkingFeet) {
  // 100 m city loop whose gait controller's contact chain climbs 1-3 cm at each of ~6 slips (`sim --slip-rate 3
  // --slip-height 0.02`, a loaded foot sinking into soft ground, taken for fixed): below the LiDAR step check's
  // 0.04 m gate, so only the IMU check (the odometry's height jump against the IMU between two keyframes) sees
  // them. Measured: 6 slips, all by the IMU check, 0.091 m of height taken out; max |dz| off 0.079 m, parallel
  // 0.079 m.
  const SimulatedSequence seq("sinking", "--world city --seed 2 --length-m 100 --slip-rate 3 --slip-height 0.02");
  ASSERT_TRUE(seq.ok());
  const auto off = seq.run("off", "--mode off");
  const auto parallel = seq.run("parallel", "--mode parallel");
  const auto& lane = parallel["diagnostics"]["kinematic_lane"];
  std::printf("max |dz|: off %.3f, parallel %.3f; slips %d (IMU %d), %.3f m removed\n", metric(off, "max_abs_dz"),
              metric(parallel, "max_abs_dz"), lane["slips"].get<int>(), lane["imu_slips"].get<int>(),
              lane["slip_height_removed_m"].get<double>());
  EXPECT_GE(lane["imu_slips"].get<int>(), 4);
  EXPECT_LE(lane["imu_slips"].get<int>(), 9);
  EXPECT_GT(lane["slip_height_removed_m"].get<double>(), 0.05);
  EXPECT_LE(metric(parallel, "max_abs_dz"), metric(off, "max_abs_dz") + 0.02);
}

TEST(EndToEndImuTilt, TheLaneEstimatesTheTiltOfOdometryLevelledByTheImu) {
  // 150 m factory loop on which the gait controller's odometry levels its attitude with the robot's IMU
  // (`sim --controller-imu-tilt`: 0.26 deg roll, 0.19 deg pitch from the accelerometer bias and the IMU
  // mounting error), as a real controller's does; legslam's own FK odometry from the joints of the same bag
  // levels with the same IMU. Measured max |dz|: baseline 0.494 m; controller 0.088 m (0.350 m without the
  // tilt estimate, the paper's lane); FK 0.071 m (0.254 m); both with the climb state and the IMU slip check.
  // Revisits off, as in the paper's comparison: the loop's last metres over its start would pull the drift out.
  const SimulatedSequence seq("imu_tilt", "--world factory --seed 1 --length-m 150 --controller-imu-tilt");
  ASSERT_TRUE(seq.ok());
  const std::string paper_setting = " --set revisit.enabled=false";
  const auto off = seq.run("off", "--mode off" + paper_setting);
  const auto controller = seq.run("controller", "--mode parallel" + paper_setting);
  const auto fk = seq.run("fk", "--mode parallel --set kinematic.source=joints" + paper_setting);
  const auto paper = seq.run("paper", "--mode parallel --set kinematic.tilt_estimate=false" + paper_setting);
  const auto fk_paper = seq.run("fk_paper", "--mode parallel --set kinematic.source=joints --set kinematic.tilt_estimate=false" + paper_setting);
  std::printf("max |dz|: off %.3f, controller %.3f (uncorrected %.3f), FK %.3f (uncorrected %.3f)\n",
              metric(off, "max_abs_dz"), metric(controller, "max_abs_dz"), metric(paper, "max_abs_dz"),
              metric(fk, "max_abs_dz"), metric(fk_paper, "max_abs_dz"));
  // Never worse than the LiDAR lane alone, and the tilt estimate takes most of the climb out.
  EXPECT_LE(metric(controller, "max_abs_dz"), metric(off, "max_abs_dz") + 0.02);
  EXPECT_LE(metric(fk, "max_abs_dz"), metric(off, "max_abs_dz") + 0.02);
  EXPECT_LT(metric(controller, "max_abs_dz"), 0.6 * metric(paper, "max_abs_dz"));
  EXPECT_LT(metric(fk, "max_abs_dz"), metric(fk_paper, "max_abs_dz"));
  // The estimate is the simulated bias (0.26 deg roll, 0.19 deg pitch) within what the LiDAR lane's attitude
  // allows; pitch, which makes the chain climb when walking forward, is what matters.
  const auto& lane = controller["diagnostics"]["kinematic_lane"];
  EXPECT_TRUE(lane["odometry_tilt_applied"].get<bool>());
  EXPECT_NEAR(lane["odometry_tilt_pitch_deg"].get<double>(), 0.19, 0.05);
}
