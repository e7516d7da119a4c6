// legslam command line: parses arguments and dispatches to the subcommands in cmd_*.cpp.
// Boundary errors (legslam::Error) become one line on stderr and exit code 1.
#include <CLI/CLI.hpp>
#include <exception>
#include <memory>
#include <iostream>

#include "commands.hpp"
#include "legslam/sim/lidar_presets.hpp"
#include "legslam/core/allocator.hpp"
#include "legslam/core/error.hpp"

namespace {
constexpr const char* kRecordingHelp =
    "recording: a ROS 1 bag (format 2.0; uncompressed, lz4 or bz2 chunks), or a ROS 2 one: a rosbag2 folder "
    "(metadata.yaml with .mcap or .db3 files), a .mcap or a .db3 file";
}  // namespace

int main(int argc, char** argv) {
  using namespace legslam::apps;
  legslam::keepScanBuffersInTheHeap();
  CLI::App app{"legslam: LiDAR-inertial SLAM with a kinematic lane for legged robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "legslam 0.1.0");
  int exit_code = 0;

  // --- subcommands: each block registers one and sets exit_code from its callback ---
  {
    auto opts = std::make_shared<ConfigShowOptions>();
    CLI::App* cmd = app.add_subcommand("config", "Configuration tools");
    cmd->require_subcommand(1);
    CLI::App* show = cmd->add_subcommand("show", "Print the effective configuration (defaults merged with FILE) as YAML");
    show->add_option("file", opts->config, "YAML config; omitted: the defaults")->check(CLI::ExistingFile);
    show->callback([opts, &exit_code] { exit_code = runConfigShow(*opts); });
    auto lio_path = std::make_shared<std::string>();
    CLI::App* lio = cmd->add_subcommand(
        "import-liosam", "Print a legslam config made from LIO-SAM's params.yaml; unmapped keys are listed on stderr");
    lio->add_option("params", *lio_path, "LIO-SAM params.yaml (ROS1 or ROS2 layout)")->required()->check(CLI::ExistingFile);
    lio->callback([lio_path, &exit_code] { exit_code = runConfigImportLioSam(*lio_path); });
  }
  {  // info
    auto opts = std::make_shared<InfoOptions>();
    CLI::App* cmd = app.add_subcommand(
        "info",
        "Show what a recording (ROS 1 bag or ROS 2 rosbag2/MCAP) holds: path, format, duration, start/end, compression, and per topic its type, message "
        "count and rate; for sensor_msgs/PointCloud2 topics the point fields and which ones legslam uses as "
        "ring and per-point time (or that deskewing is off / rings come from elevation).");
    cmd->add_option("bag", opts->bag, kRecordingHelp)->required();
    cmd->add_flag("--json", opts->json, "print one JSON object instead of text");
    cmd->callback([opts, &exit_code] { exit_code = runInfo(*opts); });
  }
  {  // convert
    auto opts = std::make_shared<ConvertOptions>();
    CLI::App* cmd = app.add_subcommand(
        "convert",
        "Convert a ROS 1 bag into an MCAP file as ROS 2's rosbag2 writes it (CDR messages, ros2msg schemas), for "
        "ROS 2 tools and Foxglove: PointCloud2, Imu, JointState, NavSatFix, Odometry, PoseStamped, "
        "PoseWithCovarianceStamped and TFMessage topics; other topics are skipped and listed.");
    cmd->add_option("bag", opts->bag, "ROS 1 bag")->required()->check(CLI::ExistingFile);
    cmd->add_option("out", opts->out, "output .mcap file")->required();
    cmd->add_flag("--zstd", opts->compress, "zstd-compress the chunks");
    cmd->callback([opts, &exit_code] { exit_code = runConvert(*opts); });
  }
  {
    auto opts = std::make_shared<RunOptions>();
    CLI::App* cmd = app.add_subcommand("run", "Run SLAM over a ROS1 bag and write trajectory, keyframes, map and summary");
    cmd->add_option("bag", opts->bag, kRecordingHelp)->required()->check(CLI::ExistingPath);
    cmd->add_option("--config,-c", opts->config, "YAML config (docs/config.md); defaults when omitted");
    cmd->add_option("--out,-o", opts->out, "output directory")->required();
    cmd->add_option("--mode,-m", opts->mode, "kinematic lane: off (baseline), serial, parallel (the paper's), symmetric (all six axes)");
    cmd->add_option("--coupling-frame", opts->coupling_frame, "coupling z in the body frame (paper) or world frame");
    cmd->add_option("--gt", opts->ground_truth, "ground-truth TUM file for metrics")->check(CLI::ExistingFile);
    cmd->add_option("--only-scans", opts->only_scans,
                    "process only the scans stamped in this TUM file (e.g. legslam_node's trajectory_online.tum, "
                    "to reproduce an online run that dropped scans)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--set", opts->overrides, "override a config key: section.key=value (YAML value)");
    cmd->add_flag("--loop-closure", opts->loop_closure, "close loops (loop_closure.enabled: true)");
    cmd->add_option("--map-leaf", opts->map_leaf, "voxel of map.pcd in m (default: the config's map.map_leaf)")
        ->check(CLI::PositiveNumber);
    cmd->add_flag("--keyframe-clouds", opts->keyframe_clouds,
                  "also write keyframe_clouds/NNNNNN.pcd (LiDAR frame) and keyframe_clouds/poses.tum (T_world_lidar)");
    cmd->add_option("--threads,-j", opts->threads,
                    "threads: 2 or more read the bag on its own thread and search neighbours on that many "
                    "(same result)")
        ->check(CLI::Range(1, 64));
    cmd->add_flag("--quiet,-q", opts->quiet, "no progress or summary output");
    cmd->add_flag("--no-map", opts->no_map, "do not write map.pcd");
    cmd->callback([opts, &exit_code] { exit_code = runRun(*opts); });
  }
  {
    auto opts = std::make_shared<CompareOptions>();
    CLI::App* cmd = app.add_subcommand("compare", "Run off, serial and parallel on one bag and print the paper's table");
    cmd->add_option("bag", opts->bag, kRecordingHelp)->required()->check(CLI::ExistingPath);
    cmd->add_option("--config,-c", opts->config, "YAML config");
    cmd->add_option("--out,-o", opts->out, "output directory (one sub-directory per mode)")->required();
    cmd->add_option("--gt", opts->ground_truth, "ground-truth TUM file")->check(CLI::ExistingFile);
    cmd->add_option("--name", opts->name, "dataset name in the table (default: from the bag path)");
    cmd->add_option("--modes", opts->modes, "modes to run (default: off serial parallel; also symmetric)");
    cmd->add_option("--coupling-frame", opts->coupling_frame, "body or world");
    cmd->add_option("--set", opts->overrides, "override a config key: section.key=value (YAML value)");
    cmd->add_flag("--loop-closure", opts->loop_closure, "close loops in every mode (the paper's table has it off)");
    cmd->add_flag("--revisits", opts->revisits,
                  "register revisits of earlier passes in every mode (revisit.enabled; the paper's table has it off)");
    cmd->add_option("--threads,-j", opts->threads, "threads per run (as for legslam run; same result)")
        ->check(CLI::Range(1, 64));
    cmd->add_flag("--quiet,-q", opts->quiet, "no progress output");
    cmd->add_flag("--no-map", opts->no_map, "do not write map.pcd");
    cmd->callback([opts, &exit_code] { exit_code = runCompare(*opts); });
  }

  {  // report
    auto opts = std::make_shared<ReportOptions>();
    CLI::App* cmd = app.add_subcommand(
        "report",
        "Write PNG figures and an index.html from run or compare directories: top view of the trajectories, "
        "elevation and error against distance travelled (with ground truth), elevation-coloured top view of each "
        "map.pcd, and the summary tables. Runs of the same bag share their figures.");
    cmd->add_option("dirs", opts->dirs, "run directories (legslam run --out) or compare directories")->required();
    cmd->add_option("--out,-o", opts->out, "report directory")->required();
    cmd->add_option("--gt", opts->ground_truth, "ground-truth TUM file (default: the one each run was evaluated on)")
        ->check(CLI::ExistingFile);
    cmd->add_flag("--quiet,-q", opts->quiet, "do not list the files written");
    cmd->callback([opts, &exit_code] { exit_code = runReport(*opts); });
  }
  {  // frontend
    auto opts = std::make_shared<FrontendOptions>();
    CLI::App* cmd = app.add_subcommand(
        "frontend",
        "Check the LiDAR front end alone against ground truth: every scan is deskewed with the true motion and "
        "matched, from its true pose, against a map of the last seconds' keyframes at their true poses (no IMU, no "
        "back end). Prints the RMS errors of yaw, roll/pitch and position: what the scene and the features allow.");
    cmd->add_option("bag", opts->bag, kRecordingHelp)->required()->check(CLI::ExistingPath);
    cmd->add_option("--config,-c", opts->config, "YAML config (docs/config.md)");
    cmd->add_option("--gt", opts->ground_truth, "ground-truth TUM file")->required()->check(CLI::ExistingFile);
    cmd->add_option("--set", opts->overrides, "override a config key: section.key=value (YAML value)");
    cmd->add_option("--window", opts->window_s, "s of keyframes in the map")->capture_default_str()->check(CLI::PositiveNumber);
    cmd->add_option("--keyframe-distance", opts->keyframe_distance, "m between keyframes")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--csv", opts->csv, "write each scan's errors here");
    cmd->add_flag("--json", opts->json, "print one JSON object");
    cmd->callback([opts, &exit_code] { exit_code = runFrontend(*opts); });
  }
  {  // eval
    auto opts = std::make_shared<EvalOptionsCli>();
    CLI::App* cmd = app.add_subcommand(
        "eval",
        "Evaluate an estimated trajectory against ground truth: loop-closure discrepancy dz/dxy after a "
        "translation+yaw start alignment, max |dz| along the run, ATE (SE3 Umeyama, as evo_ape --align) and "
        "drift per 100 m. Without --gt only the start-to-end discrepancy and path length are reported.");
    cmd->add_option("--est", opts->estimate, "estimated trajectory, TUM or KITTI file")->required();
    cmd->add_option("--gt", opts->ground_truth, "ground-truth trajectory, TUM or KITTI file");
    cmd->add_option("--est-times", opts->estimate_times, "stamps of a KITTI --est file, one per line");
    cmd->add_option("--gt-times", opts->ground_truth_times, "stamps of a KITTI --gt file, one per line");
    cmd->add_flag("--json", opts->json, "print the metrics object of summary.json instead of a table");
    cmd->add_option("--max-time-gap", opts->max_time_gap,
                    "skip estimate stamps inside ground-truth gaps longer than this (s)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--rpe-segment", opts->rpe_segment_m, "segment length of the drift metric (m)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->callback([opts, &exit_code] { exit_code = runEval(*opts); });
  }
  {  // sim
    auto opts = std::make_shared<SimOptions>();
    CLI::App* cmd = app.add_subcommand(
        "sim",
        "Simulate a quadruped trotting around a world's loop (16-ring LiDAR, 500 Hz IMU, leg odometry, 12 joints, "
        "foot contacts) with realistic error sources (LiDAR ring elevation bias, LiDAR-IMU misalignment and clock "
        "lag, IMU biases, leg-odometry scale/yaw/contact-chain errors). Writes DIR/data.bag (ROS1; DIR/data.mcap "
        "with --format mcap), DIR/ground_truth.tum (T_world_base, 100 Hz), DIR/config.yaml (nominal calibration for `legslam run`) and "
        "DIR/robot.urdf. The same seed gives the same bytes.");
    cmd->add_option("--world,-w", opts->world, "world: factory, cocopark, park or city")->required();
    cmd->add_option("--out,-o", opts->out, "output directory")->required();
    cmd->add_option("--seed", opts->seed, "seed of the world and of every sensor error")->capture_default_str();
    cmd->add_option("--length-m", opts->length_m, "scale the loop to about this length (m); 0 = full loop")
        ->capture_default_str();
    cmd->add_option("--duration-s", opts->duration_s, "stop after this many seconds (the loop is then not closed)")
        ->capture_default_str();
    cmd->add_option("--laps", opts->laps,
                    "walk the loop this many times, stopping at the start between laps (a long run: memory and "
                    "time per scan over an hour, scripts/bench-soak)")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    cmd->add_option("--slip-rate", opts->slip_rate_per_min, "foot slips per minute (default off)")
        ->capture_default_str();
    cmd->add_option("--slip-height", opts->slip_height_m,
                    "m: at each slip the gait controller's contact chain also climbs by 0.5-1.5 times this (a "
                    "loaded foot sinking into soft ground, taken for fixed; the joints see the true motion)")
        ->capture_default_str();
    cmd->add_option("--occlude", opts->occlusions,
                    "START:DURATION[:SECTOR_DEG]: block the LiDAR's view for DURATION s from START s, leaving only the "
                    "returns within a SECTOR_DEG-wide sector ahead (default 10); repeatable")
        ->take_all();
    {
      std::string help = "sensor:";
      for (const legslam::sim::LidarPreset& p : legslam::sim::lidarPresets()) help += "\n  " + p.name + " - " + p.description;
      cmd->add_option("--lidar", opts->lidar, help)->capture_default_str();
    }
    cmd->add_option("--lidar-columns", opts->lidar_columns,
                    "firings per revolution (per scan for mid360) instead of the sensor's (vlp16: 1800, 0.2 deg)")
        ->check(CLI::Range(64, 100000));
    cmd->add_option("--operator", opts->operator_offset_m,
                    "an operator walks this many metres (0.5-5) to the robot's left at its pace (default none)");
    cmd->add_flag("--no-errors", opts->no_errors, "ideal sensors: every simulated error source off");
    cmd->add_flag("--controller-imu-tilt", opts->controller_imu_tilt,
                  "the gait controller's leg odometry levels its attitude with the simulated IMU, as a real "
                  "controller does: the accelerometer's turn-on bias and the IMU mounting error tilt it, and its "
                  "elevation climbs by that tilt times the distance (default: it knows the true tilt)");
    cmd->add_option("--controller-tilt", opts->controller_tilt_deg,
                    "ROLL,PITCH: the gait controller's leg odometry reports its attitude off by this much (deg; its "
                    "elevation climbs by it), instead of the tilt --controller-imu-tilt derives from the IMU")
        ->expected(2)->delimiter(',')->excludes("--controller-imu-tilt");
    cmd->add_flag("--gnss", opts->gnss, "also write /gnss/fix (sensor_msgs/NavSatFix, 5 Hz, 0.3 m / 0.6 m noise)");
    cmd->add_flag("--lz4", opts->lz4, "compress the chunks: LZ4 in a bag (~12 % smaller, ~15 % slower), zstd in MCAP");
    cmd->add_option("--format", opts->format,
                    "bag: DIR/data.bag (ROS 1); mcap: DIR/data.mcap (ROS 2's MCAP, as rosbag2 writes it)")
        ->check(CLI::IsMember({"bag", "mcap"}));
    cmd->add_flag("--quiet,-q", opts->quiet, "no summary output");
    cmd->footer(simHelpFooter());
    cmd->callback([opts, &exit_code] { exit_code = runSim(*opts); });
  }

  {  // posegraph
    auto opts = std::make_shared<PosegraphOptions>();
    CLI::App* cmd = app.add_subcommand(
        "posegraph",
        "Optimise a 3D pose graph in g2o format (VERTEX_SE3:QUAT, EDGE_SE3:QUAT) with Levenberg-Marquardt on "
        "SE(3) (first vertex fixed, sparse Cholesky) and write the optimised graph. Prints g2o's chi2 "
        "(sum of e^T Omega e, e = [t; q_xyz] of Z^-1 Xi^-1 Xj) before and after, iterations and time.");
    cmd->add_option("input", opts->input, "input g2o file")->required()->check(CLI::ExistingFile);
    cmd->add_option("--out,-o", opts->output, "output g2o file with the optimised vertices")->required();
    cmd->add_option("--iterations,-n", opts->iterations, "maximum solver iterations")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--threads,-j", opts->threads, "solver threads")->capture_default_str()->check(CLI::PositiveNumber);
    cmd->add_flag("--quiet,-q", opts->quiet, "no output");
    cmd->callback([opts, &exit_code] { exit_code = runPosegraph(*opts); });
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const legslam::Error& e) {
    std::cerr << "legslam: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "legslam: internal error: " << e.what() << "\n";
    return 2;
  }
  return exit_code;
}
