#pragma once
// g2o 3D pose-graph files: `VERTEX_SE3:QUAT id x y z qx qy qz qw` and
// `EDGE_SE3:QUAT i j x y z qx qy qz qw` followed by the 21 upper-triangular entries (row by row) of
// the 6x6 information matrix in g2o's [t; q_xyz] order. Edges carry both that matrix and its
// [rot; trans] Lie equivalent (see legslam/core/backend/pose_graph.hpp).
#include <string>

#include "legslam/core/backend/pose_graph.hpp"

namespace legslam::io {

/// Reads a g2o file. Empty lines, '#' comments and FIX lines are skipped; any other tag, a wrong count
/// of numbers, a non-finite value, a zero quaternion, a duplicate vertex or an edge naming an unknown
/// vertex throws legslam::Error naming the file and the line.
PoseGraph readG2o(const std::string& path);

/// Writes vertices (by id) and edges (with g2o_information) through path.tmp and a rename.
void writeG2o(const std::string& path, const PoseGraph& graph);

}  // namespace legslam::io
