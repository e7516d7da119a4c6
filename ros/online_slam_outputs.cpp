// What the node writes and reports: summary.json and the run's outputs (at shutdown and on the save service),
// the latency figures, and /diagnostics once a second.
#include <diagnostic_msgs/DiagnosticArray.h>


#include <cmath>
#include <filesystem>
#include <sstream>

#include "legslam/core/error.hpp"
#include "legslam/eval/metrics.hpp"
#include "legslam/eval/percentile.hpp"
#include "legslam/io/atomic_file.hpp"
#include "legslam/io/metrics_json.hpp"
#include "legslam/io/summary_json.hpp"
#include "online_slam.hpp"

namespace legslam::ros_node {

bool OnlineSlam::onSave(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
  std::lock_guard<std::mutex> lock(estimator_mutex_);  // a snapshot between two scans
  try {
    response.message = writeOutputs(false);
    response.success = true;
  } catch (const std::exception& e) {
    response.message = e.what();
    response.success = false;
  }
  return true;
}

std::string OnlineSlam::writeOutputs(bool final) {
  const Trajectory trajectory = estimator_.trajectory();
  const size_t map_points =
      io::writeRunOutputs(estimator_, trajectory, {options_.out_dir, options_.write_map, options_.map_leaf, false});
  const EstimatorDiagnostics& d = estimator_.diagnostics();
  nlohmann::json j;
  j["mode"] = toString(options_.config.estimator.kinematic.mode);
  j["bag"] = "(online: " + ros::master::getURI() + ")";
  j["ground_truth"] = nullptr;
  j["config"] = options_.config.source;
  j["source"] = "legslam_node";
  j["completed"] = final && error_.empty();  // a save on request is a snapshot of a run still going
  if (!error_.empty()) j["error"] = error_;
  j["counts"] = {{"scans", d.scans},
                 {"keyframes", d.keyframes},
                 {"keyframes_retired", d.keyframes_retired},
                 {"factors", d.factors},
                 {"scan_messages", scan_messages_.load()},
                 {"imu", imu_},
                 {"leg_odometry", leg_odometry_},
                 {"joint_states", joint_states_},
                 {"gnss", gnss_},
                 {"gnss_no_fix", gnss_no_fix_},
                 {"map_points", map_points}};
  j["timing"] = io::estimatorTimingJson(d);
  j["memory"] = memory_.json();
  j["diagnostics"] = io::estimatorDiagnosticsJson(d);
  j["diagnostics"]["dropped_points"] = dropped_points_;
  j["diagnostics"]["scans_lost"] = scans_lost_.load();
  nlohmann::json inputs_lost = nlohmann::json::object();
  for (const auto& [topic, gaps] : input_seq_) inputs_lost[topic] = gaps.lost;
  j["diagnostics"]["inputs_lost"] = inputs_lost;
  std::vector<std::string> warnings;
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    j["diagnostics"]["online"] = onlineJson();
    j["diagnostics"]["input_order"] = io::inputOrderJson(feed_.ordering(), options_.config.input.reorder_window);
    warnings = feed_.warnings();
  }
  j["diagnostics"]["dropped_messages"] = dropped_messages_;
  j["diagnostics"]["zero_stamps"] = zero_stamps_;
  if (!inputs_.topics.gnss.empty()) j["gnss"] = io::gnssJson(d, gnss_, gnss_no_fix_);
  j["loop_closure"] = io::loopClosureJson(d, estimator_.config().loop.enabled);
  j["revisit"] = io::revisitJson(d, estimator_.config().revisit.enabled);
  if (inputs_.fk) j["kinematic_fk"] = io::kinematicFkJson(inputs_.fk->stats());
  if (const std::string w = untiltedElevationWarning(d.kinematic, estimator_.config().kinematic); !w.empty()) {
    warnings.push_back(w);
  }
  j["warnings"] = warnings;
  if (scans_lost_ > 0) {
    j["warnings"].push_back(std::to_string(scans_lost_.load()) + " scan(s) on " + inputs_.topics.lidar +
                            " lost before reaching the node (it fell behind the data: fewer scans were matched)");
  }
  for (const auto& [topic, gaps] : input_seq_) {
    if (gaps.lost == 0) continue;
    j["warnings"].push_back(std::to_string(gaps.lost) + " message(s) on " + topic +
                            " lost before reaching the node (its callbacks fell behind the data)");
  }
  if (scans_dropped_ > 0) {
    j["warnings"].push_back(std::to_string(scans_dropped_) + " scan(s) dropped: the node was more than "
                            "input.max_scan_lag behind the data (legslam run --only-scans trajectory_online.tum "
                            "reproduces this estimate)");
  }
  if (trajectory.size() >= 2) {
    try {
      j["metrics"] = io::metricsToJson(eval::evaluateWithoutGroundTruth(trajectory));
    } catch (const Error& e) {
      j["warnings"].push_back(std::string("metrics not computed: ") + e.what());
    }
  }
  j["diverged"] = d.lost || std::any_of(trajectory.begin(), trajectory.end(),
                                        [](const StampedPose& p) { return !p.pose.t.allFinite(); });
  io::writeFileAtomically((std::filesystem::path(options_.out_dir) / "summary.json").string(),
                          [&](std::ostream& f) { f << j.dump(2) << "\n"; });
  std::ostringstream msg;
  msg << "wrote " << trajectory.size() << " poses, " << d.keyframes << " keyframes"
      << (options_.write_map ? ", map of " + std::to_string(map_points) + " points" : std::string()) << " to "
      << options_.out_dir;
  return msg.str();
}

void OnlineSlam::shutdown() {
  if (finished_) return;
  finished_ = true;
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    feed_.finish();  // nothing more arrives: the ordering hands out everything it holds
    stop_ = true;
  }
  input_ready_.notify_one();
  worker_.join();
  std::lock_guard<std::mutex> lock(estimator_mutex_);
  try {
    publish(feed_.flush());  // the IMU checks conclude
  } catch (const Error& e) {
    fail(e.what());
  }
  publish(estimator_.finish());
  publishDiagnostics();
  const std::string account = writeOutputs(true);
  if (!options_.quiet) std::fprintf(stderr, "legslam_node: %s\n", account.c_str());
}

nlohmann::json OnlineSlam::onlineJson() const {
  auto quantiles = [](const std::vector<double>& v) -> nlohmann::json {
    if (v.empty()) return nullptr;
    return {{"p50", eval::percentileOf(v, 0.5)}, {"p99", eval::percentileOf(v, 0.99)},
            {"max", *std::max_element(v.begin(), v.end())}};
  };
  const io::InputOrdering& o = feed_.ordering();
  return {{"scans_dropped", scans_dropped_},
          {"max_scan_lag_s", options_.config.input.max_scan_lag},
          {"late_inputs", o.late()},
          {"held_inputs", o.held()},
          {"latency_ms", quantiles(latency_ms_)},
          {"latency_from_last_point_ms", quantiles(latency_last_point_ms_)}};
}

void OnlineSlam::publishDiagnostics() {
  last_diagnostics_ = wallNow();
  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros::Time::now();
  diagnostic_msgs::DiagnosticStatus status;
  status.name = "legslam: online SLAM";
  status.hardware_id = options_.config.source;
  const EstimatorDiagnostics& d = estimator_.diagnostics();
  nlohmann::json online;
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    online = onlineJson();
  }
  std::ostringstream msg;
  const size_t lost = scans_lost_;
  msg << d.scans << " scans processed, " << scans_dropped_ << " dropped, " << lost << " lost";
  if (!error_.empty()) {
    status.level = diagnostic_msgs::DiagnosticStatus::ERROR;
    msg << "; " << error_;
  } else if (d.lost) {
    status.level = diagnostic_msgs::DiagnosticStatus::WARN;
    msg << "; the LiDAR lane is lost (the pose is carried by the IMU and the legs)";
  } else if (scans_dropped_ > 0 || lost > 0) {
    status.level = diagnostic_msgs::DiagnosticStatus::WARN;
  } else {
    status.level = diagnostic_msgs::DiagnosticStatus::OK;
  }
  status.message = msg.str();
  auto add = [&](const std::string& key, const std::string& value) {
    diagnostic_msgs::KeyValue kv;
    kv.key = key;
    kv.value = value;
    status.values.push_back(kv);
  };
  add("scans_processed", std::to_string(d.scans));
  add("scan_messages", std::to_string(scan_messages_.load()));
  add("keyframes", std::to_string(d.keyframes));
  add("scans_dropped", std::to_string(scans_dropped_));
  add("scans_lost", std::to_string(lost));
  add("late_inputs", online["late_inputs"].dump());
  add("held_inputs", online["held_inputs"].dump());
  add("latency_ms", online["latency_ms"].dump());
  add("lidar_lane_lost", d.lost ? "true" : "false");
  array.status.push_back(status);
  diagnostics_pub_.publish(array);
}

}  // namespace legslam::ros_node
