#pragma once
// Structural check of a ROS1 bag (format 2.0) before rosbag_storage opens it. rosbag trusts the lengths and
// offsets it reads, so a truncated or corrupted file can make it read out of bounds; walking the record
// structure first turns such files into a clear legslam::Error. Private to legslam_io.
#include <cstdint>
#include <set>
#include <string>

namespace legslam::io::detail {

struct BagFileCheck {
  uint64_t file_size = 0;
  int version = 0;  ///< 200 for format 2.0, 102 for the legacy format (not walked)
  size_t chunks = 0;
  std::set<std::string> compressions;  ///< chunk compression names seen: "none", "lz4", "bz2"
};

/// Throws legslam::Error naming `path` for a missing/unreadable file, a file that is not a bag, a truncated
/// bag, an unindexed bag, or an inconsistent record structure (with the byte offset of the problem).
BagFileCheck checkBagFile(const std::string& path);

}  // namespace legslam::io::detail
