// Reliability of `legslam run` on imperfect bags (docs/robustness.md lists every case and its test).
// A short simulated bag (12 s, fixed seed) is read once; each case writes a variant of it with
// TestBagWriter (e.g. NaN IMU samples, a 2 s IMU gap, clouds without ring/time, IMU in g), runs the real
// command and checks the exit code, the one-line error or the warnings, and the summary's numbers.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "legslam/io/bag_reader.hpp"
#include "legslam/io/testing/bag_fixtures.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace fs = std::filesystem;
using namespace legslam;
using namespace legslam::io;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* kLidar = "/points_raw";
const char* kImu = "/imu/data";
const char* kLeg = "/leg_odom";

/// The simulated bag's measurements; a variant is a modified copy written back with TestBagWriter.
struct Recording {
  std::vector<Scan> scans;
  std::vector<ImuSample> imu;
  std::vector<LegOdometry> legs;
  std::map<size_t, double> scan_delay, imu_delay, leg_delay;  ///< extra receive delay (s) of some messages
};

enum class CloudLayout { kVelodyne, kXyzIntensityOnly };

fixtures::RawCloud toRawCloud(const Scan& s, CloudLayout layout) {
  fixtures::RawCloud c;
  c.stamp = s.stamp;
  const bool full = layout == CloudLayout::kVelodyne;
  c.fields = {{"x", 0, kPointFloat32, 1}, {"y", 4, kPointFloat32, 1}, {"z", 8, kPointFloat32, 1},
              {"intensity", 12, kPointFloat32, 1}};
  if (full) {
    c.fields.push_back({"ring", 16, kPointUint16, 1});
    c.fields.push_back({"time", 18, kPointFloat32, 1});
  }
  c.point_step = full ? 22 : 16;
  c.width = static_cast<uint32_t>(s.points.size());
  c.row_step = c.point_step * c.width;
  c.data.resize(c.row_step);
  for (size_t i = 0; i < s.points.size(); ++i) {
    const LidarPoint& p = s.points[i];
    uint8_t* d = c.data.data() + i * c.point_step;
    std::memcpy(d + 0, &p.x, 4);
    std::memcpy(d + 4, &p.y, 4);
    std::memcpy(d + 8, &p.z, 4);
    std::memcpy(d + 12, &p.intensity, 4);
    if (full) {
      std::memcpy(d + 16, &p.ring, 2);
      std::memcpy(d + 18, &p.time, 4);
    }
  }
  return c;
}

/// Writes the recording; every message is recorded at its stamp (a scan at the end of its sweep), so
/// header stamps that go back or jump show up exactly as a driver would produce them.
void writeBag(const std::string& path, const Recording& r, CloudLayout layout = CloudLayout::kVelodyne) {
  struct Rec {
    double bag_time;
    int kind;
    size_t index;
  };
  std::vector<Rec> recs;
  auto delay = [](const std::map<size_t, double>& d, size_t i) {
    const auto it = d.find(i);
    return it == d.end() ? 0.0 : it->second;
  };
  for (size_t i = 0; i < r.scans.size(); ++i) recs.push_back({r.scans[i].stamp + 0.1 + delay(r.scan_delay, i), 0, i});
  for (size_t i = 0; i < r.imu.size(); ++i) recs.push_back({r.imu[i].t + delay(r.imu_delay, i), 1, i});
  for (size_t i = 0; i < r.legs.size(); ++i) recs.push_back({r.legs[i].t + delay(r.leg_delay, i), 2, i});
  // Receive order follows the original sequence per topic; stable sort keeps it for equal times.
  std::stable_sort(recs.begin(), recs.end(), [](const Rec& a, const Rec& b) { return a.bag_time < b.bag_time; });
  fixtures::TestBagWriter w(path);
  for (const Rec& rec : recs) {
    const double bt = std::max(1.0, std::isfinite(rec.bag_time) ? rec.bag_time : 1.0);
    if (rec.kind == 0) w.writeCloud(kLidar, bt, toRawCloud(r.scans[rec.index], layout));
    if (rec.kind == 1) w.writeImu(kImu, bt, r.imu[rec.index]);
    if (rec.kind == 2) w.writeOdometry(kLeg, bt, r.legs[rec.index]);
  }
  w.close();
}

struct RunOutcome {
  int exit_code = -1;
  std::string err;  ///< stderr
  nlohmann::json summary;
  fs::path out;
};

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return {};
  nlohmann::json j;
  in >> j;
  return j;
}

RunOutcome runCommand(const std::string& args, const fs::path& out) {
  RunOutcome o;
  o.out = out;
  const std::string cmd = std::string(LEGSLAM_BINARY) + " " + args + " 2>&1 1>/dev/null";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return o;
  char buf[1024];
  while (std::fgets(buf, sizeof(buf), pipe)) o.err += buf;
  const int status = ::pclose(pipe);
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  o.summary = readJson(out / "summary.json");
  return o;
}

/// A warning containing needle, in the run's `warnings` or the estimator's `diagnostics.warnings`.
bool hasWarning(const nlohmann::json& s_in, const std::string& needle) {
  nlohmann::json s = s_in;  // a copy: operator[] on a const json asserts on a missing key
  for (const nlohmann::json* list : {&s["warnings"], &s["diagnostics"]["warnings"]}) {
    if (!list->is_array()) continue;
    for (const auto& w : *list)
      if (w.get<std::string>().find(needle) != std::string::npos) return true;
  }
  return false;
}

size_t lineCount(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

#define EXPECT_HAS(haystack, needle) EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

class Robustness : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("legslam_robust_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string sim = std::string(LEGSLAM_BINARY) + " sim --world factory --seed 3 --length-m 50 --duration-s 12 -q --out " +
                            (dir_ / "sim").string();
    ASSERT_EQ(std::system(sim.c_str()), 0) << sim;
    BagTopics topics;
    topics.lidar = kLidar;
    topics.imu = kImu;
    topics.leg_odometry = kLeg;
    MeasurementSink sink;
    sink.on_scan = [](const Scan& s) { rec_.scans.push_back(s); };
    sink.on_imu = [](const ImuSample& s) { rec_.imu.push_back(s); };
    sink.on_leg_odometry = [](const LegOdometry& o) { rec_.legs.push_back(o); };
    readBag((dir_ / "sim" / "data.bag").string(), topics, sink);
    ASSERT_GT(rec_.scans.size(), 100u);
    ASSERT_GT(rec_.imu.size(), 5000u);
    ASSERT_GT(rec_.legs.size(), 2000u);
  }
  static void TearDownTestSuite() {
    if (!std::getenv("LEGSLAM_KEEP_TEST_DIR")) fs::remove_all(dir_);
    rec_ = {};
  }

  static std::string simBag() { return (dir_ / "sim" / "data.bag").string(); }
  static std::string simConfig() { return (dir_ / "sim" / "config.yaml").string(); }
  static std::string groundTruth() { return (dir_ / "sim" / "ground_truth.tum").string(); }

  /// `legslam run` on a bag; extra arguments appended.
  static RunOutcome run(const std::string& bag, const std::string& name, const std::string& extra = "") {
    const fs::path out = dir_ / ("out_" + name);
    return runCommand("run " + bag + " --config " + simConfig() + " --out " + out.string() + " --gt " +
                          groundTruth() + " --mode parallel --no-map --quiet " + extra,
                      out);
  }
  /// Writes `variant` as a bag and runs it.
  static RunOutcome runVariant(const std::string& name, const Recording& variant,
                               CloudLayout layout = CloudLayout::kVelodyne, const std::string& extra = "") {
    const std::string bag = (dir_ / (name + ".bag")).string();
    writeBag(bag, variant, layout);
    RunOutcome o = run(bag, name, extra);
    fs::remove(bag);
    return o;
  }
  /// The unmodified run, for comparisons (once).
  static const RunOutcome& reference() {
    static RunOutcome ref;
    if (ref.summary.is_null()) ref = run(simBag(), "reference");
    return ref;
  }

  /// A graceful run: exit 0, completed, not diverged, ATE below max(ate_factor x reference, ate_floor m).
  static void expectGraceful(const RunOutcome& o, double ate_factor = 2.0, double ate_floor = 0.08) {
    ASSERT_EQ(o.exit_code, 0) << o.err;
    ASSERT_TRUE(o.summary.is_object());
    EXPECT_TRUE(o.summary["completed"].get<bool>());
    EXPECT_FALSE(o.summary["diverged"].get<bool>());
    const double ref_ate = reference().summary["metrics"]["ate_rmse"].get<double>();
    const double ate = o.summary["metrics"]["ate_rmse"].get<double>();
    EXPECT_LT(ate, std::max(ate_factor * ref_ate, ate_floor)) << "reference ATE " << ref_ate;
  }

  static fs::path dir_;
  static Recording rec_;
};
fs::path Robustness::dir_;
Recording Robustness::rec_;

// --- reference ----------------------------------------------------------------------------------

TEST_F(Robustness, ReferenceRunIsAccurate) {
  const RunOutcome& o = reference();
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(o.summary["completed"].get<bool>());
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size());
  EXPECT_LT(o.summary["metrics"]["ate_rmse"].get<double>(), 0.05);
  EXPECT_TRUE(o.summary["warnings"].empty()) << o.summary["warnings"];
}

// --- bag-level errors through the command -------------------------------------------------------

TEST_F(Robustness, TruncatedBagFailsWithOneLineAndAnIncompleteSummary) {
  const std::string bag = (dir_ / "truncated.bag").string();
  fs::copy_file(simBag(), bag, fs::copy_options::overwrite_existing);
  fs::resize_file(bag, fs::file_size(bag) * 2 / 3);
  const RunOutcome o = run(bag, "truncated");
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(lineCount(o.err), 1u) << o.err;
  EXPECT_HAS(o.err, bag);
  EXPECT_HAS(o.err, "truncated");
  fs::remove(bag);
}

TEST_F(Robustness, MissingLidarTopicFailsWithOneLineNamingIt) {
  const fs::path out = dir_ / "out_missing_topic";
  const RunOutcome o = runCommand("run " + simBag() + " --config " + simConfig() + " --out " + out.string() +
                                      " --set topics.lidar=/velodyne_points --no-map --quiet",
                                  out);
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(lineCount(o.err), 1u) << o.err;
  EXPECT_HAS(o.err, "/velodyne_points");
  EXPECT_HAS(o.err, "not in the bag");
}

TEST_F(Robustness, WrongMessageTypeFailsWithOneLineNamingBothTypes) {
  const fs::path out = dir_ / "out_wrong_type";
  const RunOutcome o = runCommand("run " + simBag() + " --config " + simConfig() + " --out " + out.string() +
                                      " --set topics.imu=/leg_odom --no-map --quiet",
                                  out);
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(lineCount(o.err), 1u) << o.err;
  EXPECT_HAS(o.err, "/leg_odom");
  EXPECT_HAS(o.err, "nav_msgs/Odometry");
  EXPECT_HAS(o.err, "sensor_msgs/Imu");
}

TEST_F(Robustness, ConfigValueOutOfRangeFailsBeforeReading) {
  for (const std::string set : {"imu.max_gap=-0.1", "lidar.max_range=0", "keyframes.distance=nan"}) {
    const fs::path out = dir_ / "out_bad_config";
    const RunOutcome o = runCommand("run " + simBag() + " --config " + simConfig() + " --out " + out.string() +
                                        " --set " + set + " --no-map --quiet",
                                    out);
    EXPECT_EQ(o.exit_code, 1) << set;
    EXPECT_EQ(lineCount(o.err), 1u) << o.err;
    EXPECT_HAS(o.err, set.substr(set.find('.') + 1, set.find('=') - set.find('.') - 1));
    EXPECT_FALSE(fs::exists(out / "summary.json")) << set;
  }
}

// --- point clouds --------------------------------------------------------------------------------

TEST_F(Robustness, CloudsWithoutRingOrTimeRunWithComputedRingsAndNoDeskew) {
  const RunOutcome o = runVariant("no_ring_time", rec_, CloudLayout::kXyzIntensityOnly);
  expectGraceful(o, 3.0);
  EXPECT_EQ(o.summary["diagnostics"]["scans_without_time"].get<size_t>(), o.summary["counts"]["scans"].get<size_t>());
  EXPECT_TRUE(hasWarning(o.summary, "without per-point time"));
}

TEST_F(Robustness, NonFinitePointsAndImuSamplesAreDroppedAndCounted) {
  Recording v = rec_;
  size_t bad_points = 0, bad_imu = 0;
  for (size_t k = 0; k < v.scans.size(); ++k) {
    auto& pts = v.scans[k].points;
    for (size_t i = 1; i < pts.size(); i += 97) {  // never the first point: it defines the stamp
      pts[i].x = (i % 2) ? static_cast<float>(kNaN) : static_cast<float>(kInf);
      ++bad_points;
    }
  }
  for (size_t i = 600; i < v.imu.size(); i += 101) {
    if (i % 3 == 0) v.imu[i].acc.y() = kNaN;
    else if (i % 3 == 1) v.imu[i].gyro.z() = -kInf;
    else v.imu[i].acc.x() = kInf;
    ++bad_imu;
  }
  const RunOutcome o = runVariant("nonfinite", v);
  expectGraceful(o);
  EXPECT_EQ(o.summary["diagnostics"]["dropped_points"].get<size_t>(), bad_points);
  EXPECT_EQ(o.summary["diagnostics"]["dropped_messages"].get<size_t>(), bad_imu);
  EXPECT_EQ(o.summary["counts"]["imu"].get<size_t>(), rec_.imu.size() - bad_imu);
  EXPECT_TRUE(hasWarning(o.summary, kImu));
}

TEST_F(Robustness, EmptyScansAreSkippedWithAWarning) {
  Recording v = rec_;
  const std::vector<size_t> emptied = {30, 31, 60};
  for (size_t k : emptied) v.scans[k].points.clear();
  const RunOutcome o = runVariant("empty_scans", v);
  expectGraceful(o);
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size() - emptied.size());
  EXPECT_TRUE(hasWarning(o.summary, "empty scan"));
}

// --- timestamps ------------------------------------------------------------------------------------

TEST_F(Robustness, DuplicatedStampsAreDroppedAndCounted) {
  Recording v = rec_;
  // Every 50th IMU sample twice, and scan 40 twice.
  std::vector<ImuSample> imu;
  size_t dup_imu = 0;
  for (size_t i = 0; i < rec_.imu.size(); ++i) {
    imu.push_back(rec_.imu[i]);
    if (i % 50 == 25) {
      imu.push_back(rec_.imu[i]);
      ++dup_imu;
    }
  }
  v.imu = imu;
  v.scans.insert(v.scans.begin() + 41, rec_.scans[40]);
  const RunOutcome o = runVariant("duplicates", v);
  expectGraceful(o);
  EXPECT_EQ(o.summary["diagnostics"]["imu_out_of_order"].get<size_t>(), dup_imu);
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size());
  EXPECT_TRUE(hasWarning(o.summary, "not after the previous one"));
}

TEST_F(Robustness, OutOfOrderStampsAreReorderedOrDroppedAndCounted) {
  Recording v = rec_;
  // Some IMU samples arrive 3 ms late (after the next one): within the input ordering's window, so put back in
  // stamp order (io/input_ordering.hpp), nothing lost.
  size_t late_imu = 0;
  for (size_t i = 700; i + 1 < v.imu.size(); i += 200) {
    v.imu_delay[i] = 0.003;
    ++late_imu;
  }
  // One IMU sample 3 s late, beyond input.reorder_window (2 s), and scan 50 after scan 51 (whose arrival let
  // the IMU across scan 50's sweep go on): passed on out of order, dropped by the estimator's checks, counted.
  v.imu_delay[1601] = 3.0;
  v.scan_delay[50] = 0.15;
  const RunOutcome o = runVariant("out_of_order", v);
  expectGraceful(o);
  EXPECT_EQ(o.summary["diagnostics"]["input_order"]["reordered"].get<size_t>(), late_imu);
  EXPECT_EQ(o.summary["diagnostics"]["input_order"]["late"].get<size_t>(), 2u);
  EXPECT_EQ(o.summary["diagnostics"]["imu_out_of_order"].get<size_t>(), 1u);
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size() - 1);
  EXPECT_TRUE(hasWarning(o.summary, "not after the previous one"));
  EXPECT_TRUE(hasWarning(o.summary, "2 message(s) arrived behind inputs already passed on (first: scan"));
}

// --- IMU ---------------------------------------------------------------------------------------------

std::vector<ImuSample> withoutImuBetween(const std::vector<ImuSample>& imu, double t0, double t1) {
  std::vector<ImuSample> out;
  for (const ImuSample& s : imu)
    if (s.t < t0 || s.t > t1) out.push_back(s);
  return out;
}

TEST_F(Robustness, ImuGapOfATenthOfASecondIsBridged) {
  Recording v = rec_;
  const double t0 = rec_.imu.front().t + 6.0;
  v.imu = withoutImuBetween(rec_.imu, t0, t0 + 0.1);
  const RunOutcome o = runVariant("imu_gap_0_1", v);
  expectGraceful(o);
  EXPECT_TRUE(hasWarning(o.summary, "1 IMU gap(s) longer than 0.100 s, the largest 0.10"));
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size());
}

TEST_F(Robustness, ImuGapOfTwoSecondsIsReportedAndTheRunContinues) {
  Recording v = rec_;
  const double t0 = rec_.imu.front().t + 6.0;
  v.imu = withoutImuBetween(rec_.imu, t0, t0 + 2.0);
  const RunOutcome o = runVariant("imu_gap_2", v);
  // Degraded, not lost: the motion across the gap is extrapolated from the last sample, the IMU factor across
  // it is loose (imu.gap_noise_scale) and so is the match's prior, and scan matching pulls the pose back.
  // Measured ATE 0.028 m (0.35-0.45 m before 2026-12-22) against 0.025 m without the gap (12 m of path).
  expectGraceful(o, 3.0, 0.1);
  EXPECT_GE(o.summary["diagnostics"]["imu_gaps"].get<size_t>(), 1u);
  EXPECT_TRUE(hasWarning(o.summary, "1 IMU gap(s) longer than 0.100 s, the largest 2.00"));
  EXPECT_GE(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size() - 2);
}

TEST_F(Robustness, AccelerometerInGIsAnErrorNamingTheTopic) {
  Recording v = rec_;
  for (ImuSample& s : v.imu) s.acc /= 9.80665;
  const RunOutcome o = runVariant("imu_in_g", v);
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(lineCount(o.err), 1u) << o.err;
  EXPECT_HAS(o.err, kImu);
  EXPECT_HAS(o.err, "accelerometer looks like g, expected m/s^2");
  ASSERT_TRUE(o.summary.is_object());  // outputs written, marked incomplete
  EXPECT_FALSE(o.summary["completed"].get<bool>());
}

TEST_F(Robustness, AnErrorWhileReadingAheadOnASecondThreadIsTheSameOneLine) {
  // --threads 2 reads the bag on its own thread: the IMU check's error still ends the run the same way.
  Recording v = rec_;
  for (ImuSample& s : v.imu) s.acc /= 9.80665;
  const RunOutcome o = runVariant("imu_in_g_threads", v, CloudLayout::kVelodyne, "--threads 2");
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(lineCount(o.err), 1u) << o.err;
  EXPECT_HAS(o.err, "accelerometer looks like g, expected m/s^2");
  ASSERT_TRUE(o.summary.is_object());
  EXPECT_FALSE(o.summary["completed"].get<bool>());
  EXPECT_EQ(o.summary["timing"]["threads"], 2);
}

TEST_F(Robustness, GyroscopeInDegreesPerSecondIsReported) {
  // The first 4 s are enough (the robot starts walking at once); the run goes on and says why it is poor.
  Recording v;
  const double t_end = rec_.imu.front().t + 4.0;
  for (const Scan& s : rec_.scans)
    if (s.stamp < t_end) v.scans.push_back(s);
  for (const LegOdometry& o : rec_.legs)
    if (o.t < t_end) v.legs.push_back(o);
  for (ImuSample s : rec_.imu) {
    if (s.t >= t_end) continue;
    s.gyro *= 180.0 / M_PI;
    v.imu.push_back(s);
  }
  const RunOutcome o = runVariant("gyro_in_deg", v);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(o.summary["completed"].get<bool>());
  EXPECT_TRUE(hasWarning(o.summary, "is it in deg/s? expected rad/s")) << o.summary["warnings"];
  EXPECT_TRUE(hasWarning(o.summary, kImu));
}

TEST_F(Robustness, StampsLeapingAheadAreDroppedAsGlitches) {
  // One IMU sample, one leg-odometry message and one scan carry a stamp 100 s in the future but arrive in
  // their place; without the guard the IMU stream would end at that sample.
  Recording v = rec_;
  v.imu[3000].t += 100.0;
  v.imu_delay[3000] = -100.0;
  v.legs[1200].t += 100.0;
  v.scans[60].stamp += 100.0;
  v.scan_delay[60] = -100.0;
  v.leg_delay[1200] = -100.0;
  const RunOutcome o = runVariant("jumps", v);
  expectGraceful(o);
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size() - 1);
  EXPECT_EQ(o.summary["diagnostics"]["imu_out_of_order"].get<size_t>(), 0u);
  EXPECT_EQ(o.summary["diagnostics"]["leg_odometry_resets"].get<size_t>(), 0u);
  for (const char* topic : {kImu, kLeg, kLidar}) {
    EXPECT_TRUE(hasWarning(o.summary, std::string("topic ") + topic + ": 1 message(s) with a stamp leaping"))
        << topic << " " << o.summary["warnings"];
  }
}

// --- leg odometry ------------------------------------------------------------------------------------

TEST_F(Robustness, LegOdometryDropoutLeavesKeyframesWithoutKinematicFactors) {
  Recording v = rec_;
  const double t0 = rec_.legs.front().t + 4.0;
  std::vector<LegOdometry> legs;
  for (const LegOdometry& o : rec_.legs)
    if (o.t < t0 || o.t > t0 + 4.0) legs.push_back(o);
  v.legs = legs;
  const RunOutcome o = runVariant("leg_dropout", v);
  expectGraceful(o);
  EXPECT_GE(o.summary["diagnostics"]["leg_odometry_missing"].get<size_t>(), 1u);
  EXPECT_TRUE(o.summary["diagnostics"]["kinematic_lane_active"].get<bool>());
}

TEST_F(Robustness, LegOdometryResetStartsANewSegment) {
  Recording v = rec_;
  // At 6 s the controller restarts its odometry at the origin: later poses are relative to the pose then.
  const double t_reset = rec_.legs.front().t + 6.0;
  std::optional<Pose3> at_reset;
  for (LegOdometry& o : v.legs) {
    if (o.t < t_reset) continue;
    if (!at_reset) at_reset = o.pose;
    o.pose = at_reset->inverse() * o.pose;
  }
  ASSERT_GT(at_reset->t.norm(), 2.0) << "the reset must be a jump the buffer can see";
  const RunOutcome o = runVariant("leg_reset", v);
  expectGraceful(o);
  EXPECT_EQ(o.summary["diagnostics"]["leg_odometry_resets"].get<size_t>(), 1u);
}

// --- divergence --------------------------------------------------------------------------------------

TEST_F(Robustness, FailedScanMatchingIsAnEpisodeAndTheRunKeepsGoing) {
  Recording v = rec_;
  // Scans 50..59 (one second) see almost nothing: 30 points each, too few features to match.
  for (size_t k = 50; k < 60; ++k) v.scans[k].points.resize(30);
  const RunOutcome o = runVariant("blind_second", v);
  expectGraceful(o, 4.0);
  EXPECT_GE(o.summary["diagnostics"]["failed_matches"].get<size_t>(), 10u);
  EXPECT_EQ(o.summary["diagnostics"]["divergence_episodes"].get<size_t>(), 1u);
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size());
}

TEST_F(Robustness, ARunThatEndsBlindEndsLostAndCountsAsDiverged) {
  Recording v = rec_;
  // From scan 60 on (the last ~5 s) the LiDAR sees almost nothing: the run ends with its LiDAR lane lost.
  ASSERT_GT(v.scans.size(), 100u);
  for (size_t k = 60; k < v.scans.size(); ++k) v.scans[k].points.resize(30);
  const RunOutcome o = runVariant("blind_end", v);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(o.summary["completed"].get<bool>());
  EXPECT_TRUE(o.summary["diagnostics"]["lost_at_end"].get<bool>());
  EXPECT_TRUE(o.summary["diverged"].get<bool>());
  EXPECT_EQ(o.summary["diagnostics"]["divergence_episodes"].get<size_t>(), 1u);
  EXPECT_TRUE(hasWarning(o.summary, "lost when the run ended"));
  EXPECT_EQ(o.summary["counts"]["scans"].get<size_t>(), rec_.scans.size()) << "every scan still gets a pose";
}

// --- interruption ------------------------------------------------------------------------------------

TEST_F(Robustness, SigintWritesWhatItHasAndExitsIncomplete) {
  // A longer bag, so that 1.5 s of running is well before the end: 90 s of data take 4-5 s at the ~20x real
  // time of one thread (a 40 s bag was done before the signal once the run got faster).
  const fs::path sim = dir_ / "sim_long";
  ASSERT_EQ(std::system((std::string(LEGSLAM_BINARY) + " sim --world factory --seed 4 --length-m 50 --duration-s 90 -q --out " +
                         sim.string()).c_str()),
            0);
  const fs::path out = dir_ / "out_sigint";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    const std::string bag = (sim / "data.bag").string(), cfg = (sim / "config.yaml").string();
    ::execl(LEGSLAM_BINARY, LEGSLAM_BINARY, "run", bag.c_str(), "--config", cfg.c_str(), "--out", out.c_str(),
            "--quiet", static_cast<char*>(nullptr));
    ::_exit(127);
  }
#ifdef LEGSLAM_SANITIZED_BUILD
  std::this_thread::sleep_for(std::chrono::milliseconds(8000));  // the ASan binary is ~5x slower to get going
#else
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
#endif
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by a signal instead of stopping";
  EXPECT_EQ(WEXITSTATUS(status), 3);
  const nlohmann::json s = readJson(out / "summary.json");
  ASSERT_TRUE(s.is_object());
  EXPECT_FALSE(s["completed"].get<bool>());
  EXPECT_FALSE(s["diverged"].get<bool>());
  const Trajectory traj = readTum((out / "trajectory.tum").string());
  ASSERT_GT(traj.size(), 5u);
  EXPECT_EQ(traj.size(), s["counts"]["scans"].get<size_t>());
  EXPECT_LT(traj.back().t - traj.front().t, 80.0) << "the run must have stopped early";
  fs::remove_all(sim);
}

}  // namespace
