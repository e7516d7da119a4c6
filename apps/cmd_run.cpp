// `legslam run BAG --config FILE --out DIR [--mode M] [--gt FILE]`
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/config_loader.hpp"
#include "run_pipeline.hpp"

namespace legslam::apps {

namespace {
std::string fmt(const nlohmann::json& j, const char* key, const char* unit) {
  if (!j.contains(key) || j[key].is_null()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3f%s", j[key].get<double>(), unit);
  return buf;
}
}  // namespace

io::RunConfig loadRunConfig(const std::string& config_path, const std::string& mode, const std::string& coupling,
                            const std::vector<std::string>& overrides, bool loop_closure) {
  io::RunConfig config =
      config_path.empty() ? io::parseConfig("", "--set", overrides) : io::loadConfig(config_path, overrides);
  if (!mode.empty()) config.estimator.kinematic.mode = fusionModeFromString(mode);
  if (coupling == "body") config.estimator.kinematic.coupling_frame = CouplingFrame::kBody;
  else if (coupling == "world") config.estimator.kinematic.coupling_frame = CouplingFrame::kWorld;
  else if (!coupling.empty()) throw Error("--coupling-frame '" + coupling + "': expected body or world");
  if (loop_closure) config.estimator.loop.enabled = true;
  return config;
}

int runRun(const RunOptions& o) {
  installInterruptHandler();
  RunRequest req;
  req.bag = o.bag;
  req.config = loadRunConfig(o.config, o.mode, o.coupling_frame, o.overrides, o.loop_closure);
  req.out_dir = o.out;
  req.ground_truth_file = o.ground_truth;
  req.only_scans_file = o.only_scans;
  req.quiet = o.quiet;
  req.write_map = !o.no_map;
  req.map_leaf = o.map_leaf;
  req.write_keyframe_clouds = o.keyframe_clouds;
  req.threads = o.threads;
  req.label = "run " + std::string(toString(req.config.estimator.kinematic.mode));
  const nlohmann::json s = runPipeline(req);
  if (!o.quiet) {
    const auto& m = s.contains("metrics") ? s["metrics"] : nlohmann::json::object();
    std::printf("legslam run: mode %s, %s, %zu scans, %zu keyframes, %.1f s wall (%.1fx real time)\n",
                s["mode"].get<std::string>().c_str(), s["completed"].get<bool>() ? "completed" : "INCOMPLETE",
                s["counts"]["scans"].get<size_t>(), s["counts"]["keyframes"].get<size_t>(),
                s["timing"]["wall_s"].get<double>(), s["timing"]["realtime_factor"].get<double>());
    std::printf("  dz %s  dxy %s  ATE %s  max|dz| %s  path %s%s\n", fmt(m, "dz", " m").c_str(),
                fmt(m, "dxy", " m").c_str(), fmt(m, "ate_rmse", " m").c_str(), fmt(m, "max_abs_dz", " m").c_str(),
                fmt(m, "path_length_m", " m").c_str(), s["diverged"].get<bool>() ? "  DIVERGED" : "");
    for (const auto& w : s["warnings"]) std::fprintf(stderr, "legslam: warning: %s\n", w.get<std::string>().c_str());
    std::printf("  outputs in %s\n", o.out.c_str());
  }
  return s["completed"].get<bool>() ? 0 : 3;
}

}  // namespace legslam::apps
