#pragma once
// The subcommands of `legslam`. main.cpp parses the command line (CLI11) into these option structs and
// calls the matching function; each function lives in its own cmd_*.cpp and returns the exit code.
#include <string>
#include <vector>

namespace legslam::apps {

// Each subcommand adds its options struct and run function here, e.g.
//   struct InfoOptions { std::string bag; };
//   int runInfo(const InfoOptions&);

}  // namespace legslam::apps
