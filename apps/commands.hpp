#pragma once
// The subcommands of `legslam`. main.cpp parses the command line (CLI11) into these option structs and
// calls the matching function; each function lives in its own cmd_*.cpp and returns the exit code.
#include <string>
#include <vector>

namespace legslam::apps {

// Each subcommand adds its options struct and run function here, e.g.
//   struct InfoOptions { std::string bag; };
//   int runInfo(const InfoOptions&);

/// `legslam eval`: metrics of an estimated trajectory against ground truth (or alone).
struct EvalOptionsCli {
  std::string estimate;      ///< TUM or KITTI file
  std::string ground_truth;  ///< TUM or KITTI file; empty: metrics that need no ground truth
  bool json = false;         ///< print the summary.json "metrics" object instead of a table
  double max_time_gap = 0.1;
  double rpe_segment_m = 100.0;
};
int runEval(const EvalOptionsCli& options);

}  // namespace legslam::apps
