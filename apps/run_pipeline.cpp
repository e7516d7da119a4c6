#include "run_pipeline.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "legslam/core/error.hpp"
#include "legslam/core/estimator/estimator.hpp"
#include "legslam/eval/metrics.hpp"
#include "legslam/io/atomic_file.hpp"
#include "legslam/io/bag_reader.hpp"
#include "legslam/io/gnss.hpp"
#include "legslam/io/estimator_feed.hpp"
#include "legslam/io/metrics_json.hpp"
#include "legslam/io/process_memory.hpp"
#include "legslam/io/run_setup.hpp"
#include "legslam/io/summary_json.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace legslam::apps {

namespace {

std::atomic<bool> g_interrupted{false};  // the one process-wide flag a signal handler can set

void onSigint(int) { g_interrupted = true; }

/// Progress on stderr: a bar on a terminal, a line every 10% otherwise, nothing when quiet.
class Progress {
 public:
  Progress(bool quiet, std::string label) : quiet_(quiet), tty_(isatty(STDERR_FILENO)), label_(std::move(label)) {}
  void update(double fraction, double bag_seconds, double wall_seconds) {
    if (quiet_) return;
    const int pct = static_cast<int>(fraction * 100.0);
    const double rtf = wall_seconds > 0 ? bag_seconds / wall_seconds : 0.0;
    const double eta = fraction > 1e-3 ? wall_seconds * (1.0 - fraction) / fraction : 0.0;
    if (tty_) {
      if (pct == last_pct_) return;
      const int width = 30, filled = pct * width / 100;
      std::fprintf(stderr, "\r%s [%s%s] %3d%%  %.1fx real time  ETA %.0f s ", label_.c_str(),
                   std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), pct, rtf, eta);
      std::fflush(stderr);
    } else if (pct / 10 != last_pct_ / 10) {
      std::fprintf(stderr, "%s: %d%% (%.1fx real time, ETA %.0f s)\n", label_.c_str(), pct, rtf, eta);
    }
    last_pct_ = pct;
  }
  void done() {
    if (!quiet_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_, tty_;
  std::string label_;
  int last_pct_ = -1;
};

}  // namespace

void installInterruptHandler() { std::signal(SIGINT, onSigint); }
bool interrupted() { return g_interrupted; }

nlohmann::json runPipeline(const RunRequest& req) {
  namespace fs = std::filesystem;
  const auto wall_start = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(req.out_dir, ec);
  if (ec || !fs::is_directory(req.out_dir)) throw Error(req.out_dir + ": cannot create output directory");

  EstimatorConfig ec_cfg = req.config.estimator;
  ec_cfg.matcher.threads = std::max(ec_cfg.matcher.threads, req.threads);
  // Every keyframe's cloud was asked for: none is released on the way (memory then grows with the run).
  if (req.write_keyframe_clouds) ec_cfg.map.retirement.settle_time = 0.0;
  Estimator estimator(ec_cfg);
  // The topics to read, and the FK leg odometry from raw joints when the config asks for it (io/run_setup.hpp).
  io::RunInputs inputs = io::runInputsFor(req.config);
  io::BagTopics& topics = inputs.topics;
  std::optional<io::LegOdometryFromJoints>& fk = inputs.fk;
  // A ground-truth file is read before the run, so a bad one fails in a second, not after the whole bag.
  Trajectory gt_from_file;
  if (!req.ground_truth_file.empty()) {
    gt_from_file = io::readTrajectory(req.ground_truth_file);
    topics.ground_truth.clear();
  }

  // Leg odometry is optional: a configured topic that the bag lacks leaves the baseline running (the bag
  // reader skips it and says so in stats.missing_optional).
  topics.leg_odometry_optional = true;

  Trajectory gt_from_bag;
  Progress progress(req.quiet, req.label.empty() ? "run" : req.label);
  io::MeasurementSink sink;
  // Checks at the boundary, before the estimator sees a message (IMU units and gaps, stamps leaping ahead),
  // and FK leg odometry from joint states: io/estimator_feed.hpp, shared with the online node.
  io::EstimatorFeed feed(estimator, req.config, inputs);
  sink.on_imu = [&](const ImuSample& s) { feed.addImu(s); };
  sink.on_leg_odometry = [&](const LegOdometry& o) { feed.addLegOdometry(o); };
  // --only-scans: the stamps of the scans to keep (sorted), matched to 1 us (TUM files hold 9 decimals).
  std::vector<double> only_scans;
  if (!req.only_scans_file.empty()) {
    for (const StampedPose& p : io::readTum(req.only_scans_file)) only_scans.push_back(p.t);
    std::sort(only_scans.begin(), only_scans.end());
  }
  size_t scans_skipped = 0;
  io::MemoryTimeline memory;  // memory against data time (a long run's growth: docs/performance.md)
  sink.on_scan = [&](Scan&& s) {
    if (!req.only_scans_file.empty()) {
      const auto it = std::lower_bound(only_scans.begin(), only_scans.end(), s.stamp - 1e-6);
      if (it == only_scans.end() || *it > s.stamp + 1e-6) {
        ++scans_skipped;
        return;
      }
    }
    feed.addScan(std::move(s));
    memory.onScan(feed.lastScanStamp() - feed.firstScanStamp(), estimator.diagnostics());
  };
  sink.on_ground_truth = [&](const StampedPose& p) { gt_from_bag.push_back(p); };
  io::EnuConverter enu;  // GNSS: the first valid fix is the ENU origin
  size_t gnss_no_fix = 0;
  sink.on_gnss = [&](const GnssFix& f) {
    if (auto p = enu.convert(f, ec_cfg.gnss.default_sigma)) feed.addGnss(*p);
    else ++gnss_no_fix;
  };
  if (fk) {  // FK leg odometry: joint states become leg-odometry samples
    sink.on_foot_contacts = [&](const JointState& c) { feed.addFootContacts(c); };
    sink.on_joint_state = [&](const JointState& js) { feed.addJointState(js); };
  }
  sink.on_progress = [&](double fraction) {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    progress.update(fraction, std::max(0.0, feed.lastScanStamp() - feed.firstScanStamp()), wall);
    return !interrupted();
  };

  io::BagReadStats stats;
  std::optional<Error> read_error;
  try {
    stats = req.threads > 1 ? io::readBagAhead(req.bag, topics, sink) : io::readBag(req.bag, topics, sink);
    feed.flush();
  } catch (const Error& e) {
    read_error = e;
  }
  progress.done();
  estimator.finish();
  const bool completed = !read_error && !stats.stopped_early && !interrupted();

  const Trajectory trajectory = estimator.trajectory();
  const size_t map_points =
      io::writeRunOutputs(estimator, trajectory, {req.out_dir, req.write_map, req.map_leaf, req.write_keyframe_clouds});

  const EstimatorDiagnostics& d = estimator.diagnostics();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double data_s = std::max(0.0, feed.lastScanStamp() - feed.firstScanStamp());

  nlohmann::json j;
  j["mode"] = toString(ec_cfg.kinematic.mode);
  j["coupling_frame"] = ec_cfg.kinematic.coupling_frame == CouplingFrame::kBody ? "body" : "world";
  j["bag"] = fs::absolute(req.bag).lexically_normal().string();
  // Where the metrics' ground truth came from (legslam report plots against it).
  if (!req.ground_truth_file.empty()) {
    j["ground_truth"] = {{"source", "file"}, {"path", fs::absolute(req.ground_truth_file).lexically_normal().string()}};
  } else if (!gt_from_bag.empty()) {
    j["ground_truth"] = {{"source", "bag"}, {"topic", topics.ground_truth}};
  } else {
    j["ground_truth"] = nullptr;
  }
  j["config"] = req.config.source;
  j["completed"] = completed;
  j["counts"] = {{"scans", d.scans},
                 {"keyframes", d.keyframes},
                 {"keyframes_retired", d.keyframes_retired},
                 {"factors", d.factors},
                 {"imu", stats.imu},
                 {"leg_odometry", stats.leg_odometry},
                 {"map_points", map_points}};
  if (!req.only_scans_file.empty()) j["counts"]["scans_skipped_by_only_scans"] = scans_skipped;
  j["timing"] = io::estimatorTimingJson(d);
  j["timing"]["wall_s"] = wall_s;
  j["timing"]["data_s"] = data_s;
  j["timing"]["realtime_factor"] = wall_s > 0 ? data_s / wall_s : 0.0;
  j["timing"]["threads"] = req.threads;
  j["memory"] = memory.json();
  j["diagnostics"] = io::estimatorDiagnosticsJson(d);
  j["diagnostics"]["dropped_points"] = stats.dropped_points;
  j["diagnostics"]["noise_points"] = stats.noise_points;  // Livox noise tags
  j["diagnostics"]["dropped_messages"] = stats.dropped_messages;
  j["diagnostics"]["input_order"] = io::inputOrderJson(feed.ordering(), req.config.input.reorder_window);
  if (!topics.gnss.empty()) j["gnss"] = io::gnssJson(d, stats.gnss, gnss_no_fix);
  j["loop_closure"] = io::loopClosureJson(d, estimator.config().loop.enabled);
  j["revisit"] = io::revisitJson(d, estimator.config().revisit.enabled);
  if (fk) j["kinematic_fk"] = io::kinematicFkJson(fk->stats());  // FK leg odometry
  std::vector<std::string> warnings;
  for (const std::string& t : stats.missing_optional)
    warnings.push_back(req.bag + ": leg-odometry topic '" + t + "' is not in the bag: running without the kinematic lane");
  warnings.insert(warnings.end(), stats.warnings.begin(), stats.warnings.end());
  for (const std::string& w : feed.warnings()) warnings.push_back(w);
  if (ec_cfg.kinematic.mode != FusionMode::kOff && !d.kinematic.active) {
    warnings.push_back("no usable leg odometry on '" + req.config.topics.leg_odometry +
                       "': the kinematic lane was inactive and the run is the baseline");
  }
  if (const std::string w = untiltedElevationWarning(d.kinematic, ec_cfg.kinematic); !w.empty()) warnings.push_back(w);
  if (d.scans_without_time > 0) warnings.push_back("scans without per-point time: deskewing was off for them");
  if (d.lost) {
    warnings.push_back("the LiDAR-inertial lane was lost when the run ended (no scan matched for the last " +
                       std::to_string(ec_cfg.lidar_odometry.tracking.lost_after_s) +
                       " s or more): the last poses are carried by the IMU and the legs; the run counts as diverged");
  }
  j["warnings"] = warnings;

  // Metrics: against ground truth when there is one, else the loop discrepancy of the estimate alone.
  const Trajectory& gt = req.ground_truth_file.empty() ? gt_from_bag : gt_from_file;
  // Diverged: the run stopped on bad data, ended with the LiDAR lane lost, or (with ground truth) its error
  // grew past --divergence-error.
  bool diverged = (!completed && !interrupted()) || d.lost;
  eval::Metrics metrics;
  bool have_metrics = false;
  if (trajectory.size() >= 2) {
    try {
      metrics = gt.empty() ? eval::evaluateWithoutGroundTruth(trajectory) : eval::evaluate(trajectory, gt);
      have_metrics = true;
    } catch (const Error& e) {
      warnings.push_back(std::string("metrics not computed: ") + e.what());
      j["warnings"] = warnings;
    }
  }
  for (const StampedPose& p : trajectory) {
    if (!p.pose.t.allFinite()) diverged = true;
  }
  if (have_metrics) {
    j["metrics"] = io::metricsToJson(metrics);
    if (metrics.has_ground_truth && std::isfinite(metrics.ate_max) && metrics.ate_max > req.divergence_error_m) {
      diverged = true;
    }
  }
  j["diverged"] = diverged;
  io::writeFileAtomically((fs::path(req.out_dir) / "summary.json").string(),
                          [&](std::ostream& f) { f << j.dump(2) << "\n"; });
  if (read_error) throw *read_error;
  return j;
}

}  // namespace legslam::apps
