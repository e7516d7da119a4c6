#pragma once
// One SLAM run: bag -> Estimator -> output directory (trajectory, keyframes, map, summary.json).
// Shared by `legslam run` and `legslam compare`.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "legslam/core/estimator/estimator_config.hpp"
#include "legslam/io/config_loader.hpp"

namespace legslam::apps {

struct RunRequest {
  std::string bag;
  io::RunConfig config;
  std::string out_dir;
  std::string ground_truth_file;  ///< TUM; empty: the config's ground_truth topic if any
  /// TUM file whose stamps are the only scans to process (e.g. a node's trajectory_online.tum, to reproduce a
  /// run that dropped scans); empty: every scan
  std::string only_scans_file;
  double divergence_error_m = 20.0;  ///< with ground truth: a position error beyond this marks the run diverged
  bool quiet = false;
  bool write_map = true;
  double map_leaf = 0.0;              ///< voxel of map.pcd, m; 0: the config's map.map_leaf
  bool write_keyframe_clouds = false; ///< also DIR/keyframe_clouds/NNNNNN.pcd and their poses
  std::string label;  ///< shown in progress lines
  /// Threads of the run: 1 = all on this one; more: the bag is read and decoded on its own thread and the
  /// scan matcher's neighbour search uses this many (matcher.threads, when the config asks for fewer).
  /// The result is the same for any count.
  int threads = 1;
};

/// Runs the estimator over the bag and writes the outputs of DESIGN.md's output contract. Returns the summary
/// (also written to out_dir/summary.json). A failure while reading keeps what was computed: the outputs are
/// written, the summary says completed=false, and the error is rethrown afterwards.
nlohmann::json runPipeline(const RunRequest& request);

/// Set by SIGINT: the run stops reading, writes what it has, and reports completed=false.
void installInterruptHandler();
bool interrupted();

}  // namespace legslam::apps
