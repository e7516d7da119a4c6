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
