// SE3 pose-graph optimisation with Ceres: odometry and loop edges between
// keyframes, a robust loss, and per-edge residuals so that loops that do not
// fit can be rejected.
#pragma once

#include <Eigen/Core>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "simslam/core/pose.h"

namespace simslam {

struct PoseGraphEdge {
  int from = -1;  // node ids
  int to = -1;
  SE3d T_from_to;  // measured relative pose: T_world_from^-1 * T_world_to
  // Information matrix of the residual [translation (m); rotation (rad, so3
  // log)] in the `from` frame. Identity weights 1 m == 1 rad.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
  bool is_loop = false;
};

struct PoseGraphOptions {
  // Huber loss on the whitened residual norm; loops (and only loops) get it,
  // so a wrong loop is down-weighted while odometry stays quadratic. In
  // whitened units: 1 means residuals beyond one sigma of the loop's
  // information count linearly.
  double loop_loss_scale = 1.0;
  int max_iterations = 100;
  int num_threads = 1;  // 1 keeps the result bit-identical run to run

  bool IsValid(std::string* why) const;
};

struct PoseGraphEdgeError {
  double translation_m = 0.0;  // |t| of T_from_to^-1 * (T_world_from^-1 T_world_to)
  double rotation_rad = 0.0;
};

struct PoseGraphSummary {
  bool success = false;
  std::string message;  // Ceres' brief report
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
  std::vector<PoseGraphEdgeError> edge_errors;  // one per edge, after optimisation
};

// Optimises `T_world_node` in place. Nodes in `fixed` stay where they are
// (at least one; pass the first keyframe of each connected component). Every
// edge must name nodes present in the map (CHECK), with a positive-definite
// information matrix (CHECK). Options that fail IsValid throw InputError.
PoseGraphSummary OptimizePoseGraph(const std::vector<PoseGraphEdge>& edges, const std::set<int>& fixed,
                                   const PoseGraphOptions& options, std::map<int, SE3d>* T_world_node);

}  // namespace simslam
