#include "legslam/io/trajectory_io.hpp"

#include "legslam/io/atomic_file.hpp"

#include <Eigen/SVD>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <system_error>

#include "legslam/core/error.hpp"

namespace legslam::io {
namespace {

// A quaternion this close to unit norm is a printing artefact and gets normalized; further off is an error.
constexpr double kQuaternionNormTolerance = 1e-3;
// Norm deviation below which a quaternion counts as unit already (a few ulps of 1).
constexpr double kUnitNormEpsilon = 1e-15;
// Largest |R^T R - I| entry accepted for a KITTI rotation (their files print 6-9 digits).
constexpr double kRotationTolerance = 1e-3;

std::string formatDouble(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string readWholeFile(const std::string& path, const char* what) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(std::string(what) + " '" + path + "' does not exist");
  if (std::filesystem::is_directory(path, ec))
    throw Error(std::string(what) + " '" + path + "' is a directory (expected a file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open " + std::string(what) + " '" + path + "' for reading");
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw Error("error while reading " + std::string(what) + " '" + path + "'");
  return content.str();
}

struct DataLine {
  size_t number = 0;  ///< 1-based line number in the file
  std::vector<double> values;
};

// Splits the file into data lines of numbers; skips empty lines and '#' comments.
std::vector<DataLine> parseNumberLines(const std::string& path, const char* what) {
  const std::string content = readWholeFile(path, what);
  std::vector<DataLine> lines;
  size_t line_number = 0;
  size_t begin = 0;
  while (begin < content.size()) {
    size_t end = content.find('\n', begin);
    if (end == std::string::npos) end = content.size();
    ++line_number;
    const std::string_view line(content.data() + begin, end - begin);
    begin = end + 1;

    auto isSeparator = [](char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; };
    size_t pos = 0;
    while (pos < line.size() && isSeparator(line[pos])) ++pos;
    if (pos == line.size() || line[pos] == '#') continue;

    DataLine data{line_number, {}};
    while (pos < line.size()) {
      size_t token_end = pos;
      while (token_end < line.size() && !isSeparator(line[token_end])) ++token_end;
      const char* first = line.data() + pos;
      const char* last = line.data() + token_end;
      if (*first == '+') ++first;  // from_chars does not take a leading '+'
      double value = 0.0;
      const auto result = std::from_chars(first, last, value);
      if (result.ec != std::errc() || result.ptr != last) {
        throw Error(path + ":" + std::to_string(line_number) + ": '" +
                    std::string(line.substr(pos, token_end - pos)) + "' is not a number");
      }
      if (!std::isfinite(value)) {
        throw Error(path + ":" + std::to_string(line_number) + ": non-finite value '" +
                    std::string(line.substr(pos, token_end - pos)) + "' (expected finite numbers)");
      }
      data.values.push_back(value);
      pos = token_end;
      while (pos < line.size() && isSeparator(line[pos])) ++pos;
    }
    lines.push_back(std::move(data));
  }
  return lines;
}

std::string where(const std::string& path, size_t line) { return path + ":" + std::to_string(line) + ": "; }

void expectCount(const std::string& path, const DataLine& line, size_t expected, const char* layout) {
  if (line.values.size() != expected) {
    throw Error(where(path, line.number) + "expected " + std::to_string(expected) + " numbers (" + layout +
                "), got " + std::to_string(line.values.size()));
  }
}

void expectIncreasing(const std::string& path, size_t line, double stamp, const double* previous) {
  if (previous != nullptr && !(stamp > *previous)) {
    throw Error(where(path, line) + "stamp " + formatDouble(stamp) + " is not after the previous stamp " +
                formatDouble(*previous) + " (expected strictly increasing stamps)");
  }
}

void expectFinite(const std::string& path, const Trajectory& trajectory) {
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const StampedPose& p = trajectory[i];
    if (!std::isfinite(p.t) || !p.pose.t.allFinite() || !p.pose.q.coeffs().allFinite()) {
      throw Error("not writing '" + path + "': pose " + std::to_string(i) + " has a non-finite value");
    }
  }
}

}  // namespace

Trajectory readTum(const std::string& path) {
  Trajectory trajectory;
  for (const DataLine& line : parseNumberLines(path, "trajectory file")) {
    expectCount(path, line, 8, "t tx ty tz qx qy qz qw");
    const std::vector<double>& v = line.values;
    expectIncreasing(path, line.number, v[0], trajectory.empty() ? nullptr : &trajectory.back().t);
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // Eigen takes w first
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
      throw Error(where(path, line.number) + "quaternion (qx qy qz qw) has norm " + formatDouble(norm) +
                  " (expected a unit quaternion)");
    }
    StampedPose pose{v[0], Pose3(q, Eigen::Vector3d(v[1], v[2], v[3]))};
    // A quaternion that is unit to double precision is kept bit for bit, so that write-read round trips
    // are exact (normalizing again would move it by an ulp).
    if (std::abs(norm - 1.0) <= kUnitNormEpsilon) pose.pose.q = q;
    trajectory.push_back(pose);
  }
  return trajectory;
}

void writeTum(const std::string& path, const Trajectory& trajectory) {
  expectFinite(path, trajectory);
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "# t tx ty tz qx qy qz qw\n";
    for (const StampedPose& p : trajectory) {
      const double values[8] = {p.t,          p.pose.t.x(), p.pose.t.y(), p.pose.t.z(),
                                p.pose.q.x(), p.pose.q.y(), p.pose.q.z(), p.pose.q.w()};
      for (int k = 0; k < 8; ++k) out << (k == 0 ? "" : " ") << formatDouble(values[k]);
      out << '\n';
    }
  });
}

Trajectory readKitti(const std::string& path, const std::vector<double>& stamps) {
  const std::vector<DataLine> lines = parseNumberLines(path, "trajectory file");
  if (!stamps.empty() && stamps.size() != lines.size()) {
    throw Error("'" + path + "' has " + std::to_string(lines.size()) + " poses but " +
                std::to_string(stamps.size()) + " stamps were given (expected one stamp per pose)");
  }
  Trajectory trajectory;
  trajectory.reserve(lines.size());
  for (size_t i = 0; i < lines.size(); ++i) {
    const DataLine& line = lines[i];
    expectCount(path, line, 12, "row-major 3x4 matrix [R|t]");
    const std::vector<double>& v = line.values;
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    const Eigen::Vector3d t(v[3], v[7], v[11]);
    const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    const double det = R.determinant();
    if (orthogonality > kRotationTolerance || det <= 0.0) {
      throw Error(where(path, line.number) + "the 3x3 part is not a rotation (max |R^T R - I| = " +
                  formatDouble(orthogonality) + ", det = " + formatDouble(det) + ")");
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
    const double stamp = stamps.empty() ? static_cast<double>(i) : stamps[i];
    expectIncreasing(path, line.number, stamp, trajectory.empty() ? nullptr : &trajectory.back().t);
    trajectory.push_back({stamp, Pose3(rotation, t)});
  }
  return trajectory;
}

void writeKitti(const std::string& path, const Trajectory& trajectory) {
  expectFinite(path, trajectory);
  writeFileAtomically(path, [&](std::ostream& out) {
    for (const StampedPose& p : trajectory) {
      const Eigen::Matrix<double, 3, 4> m = p.pose.matrix().topRows<3>();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) out << (r == 0 && c == 0 ? "" : " ") << formatDouble(m(r, c));
      out << '\n';
    }
  });
}

std::vector<double> readTimes(const std::string& path) {
  std::vector<double> stamps;
  for (const DataLine& line : parseNumberLines(path, "times file")) {
    expectCount(path, line, 1, "one stamp per line");
    expectIncreasing(path, line.number, line.values[0], stamps.empty() ? nullptr : &stamps.back());
    stamps.push_back(line.values[0]);
  }
  return stamps;
}

void writeTimes(const std::string& path, const std::vector<double>& stamps) {
  for (double s : stamps)
    if (!std::isfinite(s)) throw Error("not writing '" + path + "': a stamp is not finite");
  writeFileAtomically(path, [&](std::ostream& out) {
    for (double s : stamps) out << formatDouble(s) << '\n';
  });
}

Trajectory readTrajectory(const std::string& path, const std::vector<double>& kitti_stamps) {
  const std::vector<DataLine> lines = parseNumberLines(path, "trajectory file");
  if (lines.empty()) return {};
  const DataLine& first = lines.front();
  if (first.values.size() == 8) {
    if (!kitti_stamps.empty())
      throw Error("'" + path +
                  "' is a TUM file with its own stamps (a times file applies to KITTI files only)");
    return readTum(path);
  }
  if (first.values.size() == 12) return readKitti(path, kitti_stamps);
  throw Error(where(path, first.number) + "expected 8 numbers (TUM: t tx ty tz qx qy qz qw) or 12 (KITTI: " +
              "3x4 matrix [R|t]), got " + std::to_string(first.values.size()));
}

}  // namespace legslam::io
