#include "legslam/core/estimator/keyframe_retirement.hpp"

#include <tsl/robin_map.h>

#include <algorithm>

#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

std::vector<int> keyframesToRetire(const std::vector<RetirementCandidate>& keyframes,
                                   const RetirementConfig& c, double cell) {
  std::vector<int> out;
  if (c.settle_time <= 0.0 || keyframes.empty()) return out;
  const double newest = keyframes.back().t;
  // The settled keyframes per cell, in time order (keyframes are in time order). Those retired already count
  // for the passes, so that a pass keeps its shape.
  tsl::robin_map<uint64_t, std::vector<int>, VoxelKeyHash> cells;
  const float inv_cell = static_cast<float>(1.0 / std::max(1e-3, cell));
  for (int i = 0; i < static_cast<int>(keyframes.size()); ++i) {
    if (newest - keyframes[i].t <= c.settle_time) break;
    cells[voxelKey(keyframes[i].position.cast<float>(), inv_cell)].push_back(i);
  }
  const size_t half = static_cast<size_t>(std::max(1, c.pass_keyframes / 2));
  const auto retire = [&](const std::vector<int>& ids, size_t begin, size_t end) {
    for (size_t m = begin; m < end; ++m) {
      const RetirementCandidate& kf = keyframes[ids[m]];
      if (kf.has_clouds && !kf.in_use) out.push_back(ids[m]);
    }
  };
  // Of a kept pass [begin, end) of a cell, the first and the last `half` keep their clouds.
  const auto thin = [&](const std::vector<int>& ids, size_t begin, size_t end) {
    if (end - begin > 2 * half) retire(ids, begin + half, end - half);
  };
  for (const auto& cell_ids : cells) {
    const std::vector<int>& ids = cell_ids.second;
    // The first pass and the latest are kept; a pass ends where the cell's next keyframe is pass_gap later.
    size_t first_end = ids.size(), last_begin = 0;
    for (size_t m = 1; m < ids.size(); ++m) {
      if (keyframes[ids[m]].t - keyframes[ids[m - 1]].t <= c.pass_gap) continue;
      first_end = std::min(first_end, m);
      last_begin = m;
    }
    if (first_end == ids.size()) {
      thin(ids, 0, ids.size());
      continue;
    }
    thin(ids, 0, first_end);
    retire(ids, first_end, last_begin);
    thin(ids, last_begin, ids.size());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace legslam
