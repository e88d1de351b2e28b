// SE3 pose-graph optimisation on Ceres (see pose_graph.h): one quaternion
// and one translation block per node, a whitened relative-pose residual per
// edge, Huber loss on loops.
#include "simslam/slam/pose_graph.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <memory>

#include "simslam/core/error.h"

namespace simslam {
namespace {

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

// Parameter blocks of one node; the map holding them keeps their addresses
// fixed while Ceres points at them.
struct NodeBlocks {
  double q[4];  // Eigen order x, y, z, w, as EigenQuaternionManifold expects
  double t[3];
};

// r = sqrt(I) [R_from^T (t_to - t_from) - t_meas; 2 vec(q_meas^-1 q_from^-1 q_to)]:
// the error of the estimated relative pose against the measured one, in the
// `from` frame; 2 vec(dq) is the rotation error in radians to first order.
class RelativePoseCost {
 public:
  RelativePoseCost(const SE3d& T_from_to, const Eigen::Matrix<double, 6, 6>& sqrt_information)
      : q_from_to_(T_from_to.quaternion()),
        t_from_to_(T_from_to.translation()),
        sqrt_information_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* q_from_ptr, const T* t_from_ptr, const T* q_to_ptr, const T* t_to_ptr,
                  T* residual_ptr) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_world_from(q_from_ptr);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_world_from(t_from_ptr);
    const Eigen::Map<const Eigen::Quaternion<T>> q_world_to(q_to_ptr);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_world_to(t_to_ptr);
    // The manifold keeps the quaternions unit, so the conjugate is the inverse.
    const Eigen::Quaternion<T> q_from_world = q_world_from.conjugate();
    const Eigen::Matrix<T, 3, 1> t_from_to = q_from_world * (t_world_to - t_world_from);
    const Eigen::Quaternion<T> q_error =
        q_from_to_.template cast<T>().conjugate() * (q_from_world * q_world_to);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> residual(residual_ptr);
    residual.template head<3>() = t_from_to - t_from_to_.template cast<T>();
    residual.template tail<3>() = T(2.0) * q_error.vec();
    residual.applyOnTheLeft(sqrt_information_.template cast<T>());
    return true;
  }

  static ceres::CostFunction* Create(const PoseGraphEdge& edge) {
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(edge.information);
    // A singular or indefinite information matrix is a caller bug: it would
    // leave directions unconstrained or reward error.
    SIMSLAM_CHECK(llt.info() == Eigen::Success && edge.information.allFinite());
    // information = L L^T, so |L^T r|^2 = r^T information r.
    const Eigen::Matrix<double, 6, 6> sqrt_information = llt.matrixU();
    return new ceres::AutoDiffCostFunction<RelativePoseCost, 6, 4, 3, 4, 3>(
        new RelativePoseCost(edge.T_from_to, sqrt_information));
  }

 private:
  Eigen::Quaterniond q_from_to_;
  Eigen::Vector3d t_from_to_;
  Eigen::Matrix<double, 6, 6> sqrt_information_;
};

}  // namespace

bool PoseGraphOptions::IsValid(std::string* why) const {
  if (!(loop_loss_scale > 0.0) || !std::isfinite(loop_loss_scale)) {
    return Fail(why, "loop_loss_scale: must be > 0 and finite");
  }
  if (max_iterations < 1) return Fail(why, "max_iterations: must be >= 1");
  if (num_threads < 1) return Fail(why, "num_threads: must be >= 1");
  return true;
}

PoseGraphSummary OptimizePoseGraph(const std::vector<PoseGraphEdge>& edges, const std::set<int>& fixed,
                                   const PoseGraphOptions& options, std::map<int, SE3d>* T_world_node) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("pose_graph." + why);
  SIMSLAM_CHECK(T_world_node != nullptr);
  SIMSLAM_CHECK(!fixed.empty());
  for (int id : fixed) SIMSLAM_CHECK(T_world_node->count(id) == 1);
  PoseGraphSummary summary;
  if (edges.empty()) {
    summary.success = true;
    summary.message = "no edges: nothing to optimise";
    return summary;
  }

  // Only nodes that some edge touches become parameter blocks: the others
  // have nothing to move them.
  std::map<int, NodeBlocks> blocks;
  const auto blocks_of = [&](int id) -> NodeBlocks& {
    const auto pose = T_world_node->find(id);
    SIMSLAM_CHECK(pose != T_world_node->end());
    auto [it, inserted] = blocks.try_emplace(id);
    if (inserted) {
      Eigen::Map<Eigen::Quaterniond>(it->second.q) = pose->second.quaternion();
      Eigen::Map<Eigen::Vector3d>(it->second.t) = pose->second.translation();
    }
    return it->second;
  };

  ceres::Problem problem;
  for (const PoseGraphEdge& edge : edges) {
    SIMSLAM_CHECK(edge.from != edge.to);
    NodeBlocks& from = blocks_of(edge.from);
    NodeBlocks& to = blocks_of(edge.to);
    ceres::LossFunction* loss = edge.is_loop ? new ceres::HuberLoss(options.loop_loss_scale) : nullptr;
    problem.AddResidualBlock(RelativePoseCost::Create(edge), loss, from.q, from.t, to.q, to.t);
  }
  for (auto& [id, node] : blocks) {
    problem.SetManifold(node.q, new ceres::EigenQuaternionManifold);
    if (fixed.count(id) == 1) {
      problem.SetParameterBlockConstant(node.q);
      problem.SetParameterBlockConstant(node.t);
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(solver_options.sparse_linear_algebra_library_type)
          ? ceres::SPARSE_NORMAL_CHOLESKY
          : ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = options.num_threads;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &problem, &ceres_summary);

  for (const auto& [id, node] : blocks) {
    (*T_world_node)[id] =
        SE3d(Eigen::Map<const Eigen::Quaterniond>(node.q), Eigen::Map<const Eigen::Vector3d>(node.t));
  }
  summary.success = ceres_summary.IsSolutionUsable();
  summary.message = ceres_summary.BriefReport();
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.iterations = ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
  summary.edge_errors.reserve(edges.size());
  for (const PoseGraphEdge& edge : edges) {
    const SE3d& T_world_from = T_world_node->at(edge.from);
    const SE3d& T_world_to = T_world_node->at(edge.to);
    const SE3d error = edge.T_from_to.Inverse() * (T_world_from.Inverse() * T_world_to);
    summary.edge_errors.push_back({error.translation().norm(), RotationAngle(error.rotation())});
  }
  return summary;
}

}  // namespace simslam
