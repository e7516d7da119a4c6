#pragma once
// The subcommands of `legslam`. main.cpp parses the command line (CLI11) into these option structs and
// calls the matching function; each function lives in its own cmd_*.cpp and returns the exit code.
#include <string>
#include <vector>

namespace legslam::apps {

// Each subcommand adds its options struct and run function here, e.g.
//   struct InfoOptions { std::string bag; };
//   int runInfo(const InfoOptions&);

/// `legslam info`: what a bag holds (duration, compression, topics with types, counts, rates, point fields).
struct InfoOptions {
  std::string bag;
  bool json = false;  ///< print one JSON object instead of text
};
int runInfo(const InfoOptions& options);

/// `legslam convert`: a ROS 1 bag into an MCAP file (ROS 2).
struct ConvertOptions {
  std::string bag, out;
  bool compress = false;  ///< zstd chunks
};
int runConvert(const ConvertOptions& options);

/// `legslam eval`: metrics of an estimated trajectory against ground truth (or alone).
struct EvalOptionsCli {
  std::string estimate;      ///< TUM or KITTI file
  std::string ground_truth;  ///< TUM or KITTI file; empty: metrics that need no ground truth
  std::string estimate_times, ground_truth_times;  ///< KITTI times files (stamps); empty: line index
  bool json = false;         ///< print the summary.json "metrics" object instead of a table
  double max_time_gap = 0.1;
  double rpe_segment_m = 100.0;
};
int runEval(const EvalOptionsCli& options);


/// `legslam run`: one SLAM run over a bag.
struct RunOptions {
  std::string bag, config, out;
  std::string mode;            ///< off | serial | parallel; empty: the config's kinematic.mode
  std::string coupling_frame;  ///< body | world; empty: the config's
  std::string ground_truth;    ///< TUM file
  std::string only_scans;      ///< --only-scans: TUM file of the scan stamps to process
  std::vector<std::string> overrides;  ///< --set section.key=value
  bool loop_closure = false;   ///< --loop-closure: switch loop closure on
  double map_leaf = 0.0;       ///< --map-leaf: map.pcd voxel, m (0: the config's)
  bool keyframe_clouds = false;  ///< --keyframe-clouds
  int threads = 1;               ///< --threads (RunRequest::threads)
  bool quiet = false;
  bool no_map = false;
};
int runRun(const RunOptions& options);

/// `legslam compare`: off, serial and parallel on one bag, as the paper's table.
struct CompareOptions {
  std::string bag, config, out, ground_truth, name, coupling_frame;
  std::vector<std::string> modes;  ///< default off, serial, parallel
  std::vector<std::string> overrides;
  bool loop_closure = false;
  bool revisits = false;  ///< --revisits: keep revisit registration on (the paper's comparison has it off)
  int threads = 1;  ///< --threads, per run (the modes run one after the other)
  bool quiet = false;
  bool no_map = false;
};
int runCompare(const CompareOptions& options);

/// `legslam sim`: a simulated quadruped run -> DIR/data.bag, DIR/ground_truth.tum, DIR/config.yaml.
struct SimOptions {
  std::string world;          ///< factory | cocopark | park
  std::string out;            ///< output directory
  unsigned long long seed = 1;
  double length_m = 0.0;      ///< 0 = the world's full loop
  double operator_offset_m = 0.0;  ///< 0 = no operator walking beside the robot
  std::string lidar = "vlp16";     ///< sensor preset (sim/lidar_presets.hpp)
  int lidar_columns = 0;           ///< 0 = the simulated LiDAR's default
  double duration_s = 0.0;    ///< 0 = the whole loop
  int laps = 1;               ///< times round the loop
  double slip_rate_per_min = 0.0;
  double slip_height_m = 0.0;
  std::vector<std::string> occlusions;  ///< START:DURATION[:SECTOR_DEG] each
  bool gnss = false;          ///< also write a noisy GNSS topic (/gnss/fix)
  bool no_errors = false;     ///< switch every simulated error source off (ideal sensors)
  bool controller_imu_tilt = false;  ///< the controller odometry levels with the IMU
  std::vector<double> controller_tilt_deg;  ///< or is off by this roll, pitch (deg)
  bool lz4 = false;           ///< LZ4-compressed bag chunks (zstd in MCAP)
  std::string format = "bag";  ///< "bag" (ROS 1, DIR/data.bag) or "mcap" (ROS 2, DIR/data.mcap)
  bool quiet = false;
};
int runSim(const SimOptions& options);
/// The simulator's error sources and their defaults (the `legslam sim --help` footer).
std::string simHelpFooter();

/// `legslam frontend`: the LiDAR front end alone against ground truth (each scan matched from its true pose
/// against a keyframe map built from true poses), to tell the scene's and the features' share of an error
/// from the IMU's and the back end's.
struct FrontendOptions {
  std::string bag, config, ground_truth;
  std::vector<std::string> overrides;  ///< --set section.key=value
  double window_s = 10.0;              ///< the map holds the keyframes of the last this many seconds
  double keyframe_distance = 1.0;      ///< m between keyframes
  std::string csv;                     ///< per-scan errors, when given
  bool json = false;
};
int runFrontend(const FrontendOptions& options);

/// `legslam report DIR... --out REPORT`: PNG figures and index.html from run / compare directories.
struct ReportOptions {
  std::vector<std::string> dirs;  ///< run directories (summary.json) or compare directories (compare.json)
  std::string out;                ///< report directory (created; files in it are overwritten)
  std::string ground_truth;       ///< TUM file for every run; empty: what each summary.json records
  bool quiet = false;
};
int runReport(const ReportOptions& options);

/// `legslam posegraph`: optimise a g2o 3D pose graph (VERTEX_SE3:QUAT / EDGE_SE3:QUAT).
struct PosegraphOptions {
  std::string input;    ///< g2o file
  std::string output;   ///< optimised g2o file
  int iterations = 100;
  int threads = 1;
  bool quiet = false;
};
int runPosegraph(const PosegraphOptions& options);
}  // namespace legslam::apps

namespace legslam::io {
struct RunConfig;
}
namespace legslam::apps {
/// Loads the config (defaults when path is empty) and applies --mode / --coupling-frame / --loop-closure.
io::RunConfig loadRunConfig(const std::string& config_path, const std::string& mode, const std::string& coupling,
                            const std::vector<std::string>& overrides = {}, bool loop_closure = false);

/// `legslam config show [FILE]`.
struct ConfigShowOptions {
  std::string config;
};
int runConfigShow(const ConfigShowOptions& options);
/// `legslam config import-liosam params.yaml`: LIO-SAM's parameters as a legslam config on stdout.
int runConfigImportLioSam(const std::string& params_path);
}  // namespace legslam::apps
