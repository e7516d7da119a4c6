// legslam command line: parses arguments and dispatches to the subcommands in cmd_*.cpp.
// Boundary errors (legslam::Error) become one line on stderr and exit code 1.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "commands.hpp"
#include "legslam/core/error.hpp"

int main(int argc, char** argv) {
  using namespace legslam::apps;
  CLI::App app{"legslam: LiDAR-inertial SLAM with a kinematic lane for legged robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "legslam 0.1.0");
  int exit_code = 0;

  // --- subcommands: each block registers one and sets exit_code from its callback ---

  {  // eval
    auto opts = std::make_shared<EvalOptionsCli>();
    CLI::App* cmd = app.add_subcommand(
        "eval",
        "Evaluate an estimated trajectory against ground truth: loop-closure discrepancy dz/dxy after a "
        "translation+yaw start alignment, max |dz| along the run, ATE (SE3 Umeyama, as evo_ape --align) and "
        "drift per 100 m. Without --gt only the start-to-end discrepancy and path length are reported.");
    cmd->add_option("--est", opts->estimate, "estimated trajectory, TUM or KITTI file")->required();
    cmd->add_option("--gt", opts->ground_truth, "ground-truth trajectory, TUM or KITTI file");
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
