#pragma once
// Trajectory files: TUM (`t tx ty tz qx qy qz qw`) and KITTI (row-major 3x4 [R|t], 12 numbers a line).
// Readers throw legslam::Error naming the file, the line and what was expected; writers go through
// `path.tmp` and a rename, so a half-written trajectory never appears under the final name.
#include <string>
#include <vector>

#include "legslam/core/measurements.hpp"

namespace legslam::io {

/// Reads a TUM trajectory. Empty lines and lines starting with '#' are skipped; numbers may be separated
/// by spaces, tabs or commas. A quaternion whose norm is within 1e-3 of 1 is normalized, otherwise it is
/// an error; so are non-finite values and stamps that do not increase.
Trajectory readTum(const std::string& path);

/// Writes a TUM trajectory with a '#' header line; every number in the shortest form that reads back
/// to the same double.
void writeTum(const std::string& path, const Trajectory& trajectory);

/// Reads a KITTI pose file (12 numbers a line: the 3x4 matrix [R|t] row by row). Stamps come from
/// `stamps` (one per pose, e.g. from readTimes) or, when empty, are the line index 0, 1, 2, ...
/// R must be a rotation within 1e-3 (KITTI files print few digits); it is projected onto SO(3).
Trajectory readKitti(const std::string& path, const std::vector<double>& stamps = {});

/// Writes a KITTI pose file (stamps are dropped; write them with writeTimes if needed).
void writeKitti(const std::string& path, const Trajectory& trajectory);

/// Reads a KITTI times file: one stamp per line, strictly increasing.
std::vector<double> readTimes(const std::string& path);

/// Writes one stamp per line, as KITTI times files have them.
void writeTimes(const std::string& path, const std::vector<double>& stamps);

/// Reads a TUM or KITTI file, chosen by the count of numbers on the first data line (8 or 12). kitti_stamps
/// are handed to readKitti; giving them for a TUM file (which has its own) is an error.
Trajectory readTrajectory(const std::string& path, const std::vector<double>& kitti_stamps = {});

}  // namespace legslam::io
