#include "legslam/io/g2o.hpp"

#include "legslam/io/atomic_file.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "legslam/core/error.hpp"

namespace legslam::io {
namespace {

std::string where(const std::string& path, int line) { return path + ":" + std::to_string(line) + ": "; }

/// A vertex id must be a whole number that fits an int (casting any other double to int is undefined).
bool isIntegerId(double v) { return v >= -2147483648.0 && v <= 2147483647.0 && v == std::floor(v); }

std::vector<double> parseNumbers(std::istringstream& in, const std::string& path, int line) {
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    double v = 0.0;
    const char* begin = token.data();
    const char* end = token.data() + token.size();
    const auto result = std::from_chars(begin, end, v);
    if (result.ec != std::errc() || result.ptr != end)
      throw Error(where(path, line) + "'" + token + "' is not a number");
    if (!std::isfinite(v)) throw Error(where(path, line) + "non-finite value '" + token + "'");
    values.push_back(v);
  }
  return values;
}

Pose3 poseFromValues(const std::vector<double>& v, size_t first, const std::string& path, int line) {
  const Eigen::Quaterniond q(v[first + 6], v[first + 3], v[first + 4], v[first + 5]);
  if (q.norm() < 1e-9) throw Error(where(path, line) + "quaternion (qx qy qz qw) is zero");
  return Pose3(q.normalized(), Eigen::Vector3d(v[first], v[first + 1], v[first + 2]));
}

}  // namespace

PoseGraph readG2o(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error("g2o file '" + path + "' does not exist");
  std::ifstream in(path);
  if (!in) throw Error("cannot open g2o file '" + path + "' for reading");
  PoseGraph graph;
  std::vector<int> edge_lines;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    std::istringstream ls(text);
    std::string tag;
    if (!(ls >> tag) || tag[0] == '#' || tag == "FIX") continue;
    if (tag == "VERTEX_SE3:QUAT") {
      const auto v = parseNumbers(ls, path, line);
      if (v.size() != 8)
        throw Error(where(path, line) + "VERTEX_SE3:QUAT expects 8 numbers (id x y z qx qy qz qw), got " +
                    std::to_string(v.size()));
      if (!isIntegerId(v[0])) throw Error(where(path, line) + "vertex id must be an integer");
      const int id = static_cast<int>(v[0]);
      if (!graph.poses.emplace(id, poseFromValues(v, 1, path, line)).second)
        throw Error(where(path, line) + "duplicate vertex id " + std::to_string(id));
    } else if (tag == "EDGE_SE3:QUAT") {
      const auto v = parseNumbers(ls, path, line);
      if (v.size() != 30)
        throw Error(where(path, line) +
                    "EDGE_SE3:QUAT expects 30 numbers (i j x y z qx qy qz qw and 21 information entries), got " +
                    std::to_string(v.size()));
      PoseGraphEdge e;
      if (!isIntegerId(v[0]) || !isIntegerId(v[1])) throw Error(where(path, line) + "vertex ids must be integers");
      e.i = static_cast<int>(v[0]);
      e.j = static_cast<int>(v[1]);
      e.measurement = poseFromValues(v, 2, path, line);
      size_t k = 9;
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) e.g2o_information(r, c) = e.g2o_information(c, r) = v[k++];
      e.information = lieInformationFromG2o(e.g2o_information);
      graph.edges.push_back(e);
      edge_lines.push_back(line);
    } else {
      throw Error(where(path, line) + "unsupported tag '" + tag + "' (expected VERTEX_SE3:QUAT or EDGE_SE3:QUAT)");
    }
  }
  if (in.bad()) throw Error("error while reading g2o file '" + path + "'");
  for (size_t n = 0; n < graph.edges.size(); ++n) {
    const auto& e = graph.edges[n];
    for (int id : {e.i, e.j})
      if (!graph.poses.count(id))
        throw Error(where(path, edge_lines[n]) + "edge names vertex " + std::to_string(id) +
                    " that the file does not define");
  }
  return graph;
}

void writeG2o(const std::string& path, const PoseGraph& graph) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out.precision(17);
    auto writePose = [&out](const Pose3& T) {
      const Eigen::Quaterniond q = T.q.normalized();
      out << T.t.x() << ' ' << T.t.y() << ' ' << T.t.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' '
          << q.w();
    };
    for (const auto& [id, T] : graph.poses) {
      out << "VERTEX_SE3:QUAT " << id << ' ';
      writePose(T);
      out << '\n';
    }
    for (const auto& e : graph.edges) {
      out << "EDGE_SE3:QUAT " << e.i << ' ' << e.j << ' ';
      writePose(e.measurement);
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) out << ' ' << e.g2o_information(r, c);
      out << '\n';
    }
  });
}

}  // namespace legslam::io
