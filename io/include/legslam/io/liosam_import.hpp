#pragma once
// `legslam config import-liosam params.yaml`: LIO-SAM's parameter file (ROS1 `lio_sam:` namespace, ROS2
// `/**: ros__parameters:`, or flat) mapped onto legslam's configuration. Every LIO-SAM key is either mapped
// or listed with the reason it is not.
#include <string>
#include <vector>

#include "legslam/io/config_loader.hpp"

namespace legslam::io {

struct LioSamImport {
  RunConfig config;                  ///< legslam's defaults with the mapped values
  std::vector<std::string> mapped;   ///< "lioKey -> section.key"
  std::vector<std::string> unmapped; ///< "lioKey: reason"
};

/// Throws legslam::Error naming the file and key for an unreadable file, a value of the wrong type, or an
/// extrinsicRot that is not a rotation matrix.
LioSamImport importLioSamParams(const std::string& path);

}  // namespace legslam::io
