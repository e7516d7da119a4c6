// End to end: `legslam posegraph` on a public g2o graph; its printed chi2 values and its output file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "legslam/core/backend/pose_graph.hpp"
#include "legslam/io/g2o.hpp"

namespace {

std::string run(const std::string& command, int* status) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  std::array<char, 512> buf;
  while (fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  *status = pclose(pipe);
  return out;
}

double valueAfter(const std::string& text, const std::string& key) {
  const auto pos = text.find(key);
  if (pos == std::string::npos) return -1.0;
  return std::stod(text.substr(pos + key.size()));
}

TEST(CmdPosegraph, OptimisesParkingGarage) {
  const std::string in = std::string(LEGSLAM_DATA_DIR) + "/posegraph/parking-garage.g2o";
  const std::string out =
      (std::filesystem::temp_directory_path() / ("legslam_cli_pg_" + std::to_string(getpid()) + ".g2o")).string();
  int status = -1;
  const std::string text = run(std::string(LEGSLAM_BINARY) + " posegraph " + in + " --out " + out + " 2>&1", &status);
  EXPECT_EQ(status, 0) << text;
  EXPECT_NEAR(valueAfter(text, "initial chi2:"), 16720.02, 0.1) << text;
  const double final_chi2 = valueAfter(text, "final chi2:");
  EXPECT_GT(final_chi2, 1.23);
  EXPECT_LE(final_chi2, 1.25) << text;
  EXPECT_NE(text.find("iterations:"), std::string::npos);
  // The written graph has the printed chi2.
  const legslam::PoseGraph g = legslam::io::readG2o(out);
  EXPECT_NEAR(legslam::g2oChi2(g), final_chi2, 1e-5);
  std::filesystem::remove(out);
}

TEST(CmdPosegraph, MalformedInputIsOneLineError) {
  const std::string bad =
      (std::filesystem::temp_directory_path() / ("legslam_cli_bad_" + std::to_string(getpid()) + ".g2o")).string();
  {
    FILE* f = fopen(bad.c_str(), "w");
    fputs("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nEDGE_SE3:QUAT 0 1 0 0\n", f);
    fclose(f);
  }
  int status = -1;
  const std::string text = run(std::string(LEGSLAM_BINARY) + " posegraph " + bad + " --out /tmp/unused.g2o 2>&1", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(text.find(bad + ":2:"), std::string::npos) << text;
  std::filesystem::remove(bad);
}

}  // namespace
