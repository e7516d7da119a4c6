// `legslam eval`: reads two trajectory files, prints the metrics as a table or as the summary.json
// "metrics" object.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "legslam/core/error.hpp"
#include "legslam/eval/metrics.hpp"
#include "legslam/io/metrics_json.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace legslam::apps {
namespace {

std::string formatValue(double value, const char* unit) {
  if (!std::isfinite(value)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.4f %s", value, unit);
  return buffer;
}

void printTable(const eval::Metrics& m, const EvalOptionsCli& options) {
  auto row = [](const char* name, const std::string& value) {
    std::printf("  %-22s %s\n", name, value.c_str());
  };
  std::printf("estimate:      %s (%zu poses)\n", options.estimate.c_str(), m.estimate_poses);
  if (m.has_ground_truth) {
    std::printf("ground truth:  %s\n", options.ground_truth.c_str());
    std::printf("matched:       %zu poses (%zu outside the ground-truth span, %zu in gaps > %g s)\n",
                m.matched, m.skipped_outside, m.skipped_gap, options.max_time_gap);
  } else {
    std::printf("ground truth:  none (dz/dxy are the estimate's own start-to-end displacement)\n");
  }
  row("duration", formatValue(m.duration_s, "s"));
  row("path length", formatValue(m.path_length_m, "m"));
  row("dz (end)", formatValue(m.dz, "m"));
  row("dxy (end)", formatValue(m.dxy, "m"));
  row("max |dz|", formatValue(m.max_abs_dz, "m"));
  row("ATE rmse", formatValue(m.ate_rmse, "m"));
  row("ATE mean", formatValue(m.ate_mean, "m"));
  row("ATE median", formatValue(m.ate_median, "m"));
  row("ATE max", formatValue(m.ate_max, "m"));
  std::string drift = formatValue(m.rpe_per_100m, "m / 100 m");
  if (m.rpe_segments > 0) {
    drift += " (mean of " + std::to_string(m.rpe_segments) + " segment(s) of " +
             formatValue(m.rpe_segment_length_m, "m") + " on average)";
  }
  row("RPE drift", drift);
}

}  // namespace

int runEval(const EvalOptionsCli& options) {
  eval::EvalOptions eval_options;
  eval_options.max_time_gap = options.max_time_gap;
  eval_options.rpe_segment_m = options.rpe_segment_m;
  eval_options.estimate_name = "'" + options.estimate + "'";
  eval_options.ground_truth_name = "'" + options.ground_truth + "'";

  auto stampsFrom = [](const std::string& times) {
    return times.empty() ? std::vector<double>{} : io::readTimes(times);
  };
  const Trajectory estimate = io::readTrajectory(options.estimate, stampsFrom(options.estimate_times));
  Trajectory ground_truth;
  if (options.ground_truth.empty() && !options.ground_truth_times.empty())
    throw Error("--gt-times '" + options.ground_truth_times + "' given without --gt");
  if (!options.ground_truth.empty()) {
    ground_truth = io::readTrajectory(options.ground_truth, stampsFrom(options.ground_truth_times));
    if (ground_truth.empty())
      throw Error("ground-truth file '" + options.ground_truth + "' holds no poses (expected at least 2)");
  }
  const eval::Metrics metrics = eval::evaluate(estimate, ground_truth, eval_options);
  if (options.json) {
    std::cout << io::metricsToJson(metrics).dump(2) << "\n";
  } else {
    printTable(metrics, options);
  }
  return 0;
}

}  // namespace legslam::apps
