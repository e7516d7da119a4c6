#pragma once
// Point-cloud files: PCD (read: ascii, binary, binary_compressed; write: binary), KITTI .bin, PLY vertices.
// PCD fields follow the PointCloud2 rules of pointcloud2.hpp (x y z [intensity] [ring] [time|t|timestamp]),
// because a PCD header is converted into PointFieldDesc and decoded by decodePointCloud2. A PCD file has no
// header stamp: relative per-point times are taken relative to 0, absolute ones (e.g. `timestamp`) give the
// scan its absolute stamp. All functions throw legslam::Error naming the file (and field) on bad input.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "legslam/core/measurements.hpp"

namespace legslam::io {

/// Reads a PCD file (DATA ascii, binary or binary_compressed). NaN/inf points are dropped;
/// `dropped_points` (optional) receives their number.
Scan readPcd(const std::string& path, size_t* dropped_points = nullptr);

/// Reads a KITTI Velodyne scan: float32 x y z intensity per point. No time, no ring; stamp 0.
/// A file size that is not a multiple of 16 bytes is an error.
Scan readKittiBin(const std::string& path);

/// Reads the x y z (float or double) of the `vertex` element of a PLY file (ascii, binary_little_endian or
/// binary_big_endian); other properties and elements are skipped.
std::vector<Eigen::Vector3f> readPly(const std::string& path);

/// Writes a binary PCD with fields x y z intensity (float32), readable by pcl_viewer and CloudCompare.
/// Writes `path`.tmp and renames it, so a failed write never leaves a partial file at `path`.
void writePcdBinary(const std::string& path, const std::vector<Eigen::Vector4f>& xyzi);

/// Decompresses LZF data (the codec of PCD binary_compressed). Throws legslam::Error (naming `source`) when
/// the data is malformed or does not decompress to exactly `expected_size` bytes.
std::vector<uint8_t> lzfDecompress(const uint8_t* data, size_t size, size_t expected_size,
                                   const std::string& source);

}  // namespace legslam::io
