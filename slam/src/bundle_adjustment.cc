// Ceres bundle adjustment (see bundle_adjustment.h).
#include "bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>

namespace simslam::slam_internal {
namespace {

// Residuals of one observation of a world point by a camera; the parameter
// blocks are q_world_camera (Eigen x y z w), t_world_camera and p_world.
template <bool kWithDepth>
struct ObservationCost {
  ObservationCost(const BaObservation& o, const BaSettings& s)
      : x(o.normalized.x()),
        y(o.normalized.y()),
        depth(o.depth),
        inverse_depth_sigma(1.0 / o.depth_sigma),
        fx(s.fx / o.sigma),
        fy(s.fy / o.sigma) {}

  template <typename T>
  bool operator()(const T* q_wc, const T* t_wc, const T* p_w, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_wc);
    const Eigen::Matrix<T, 3, 1> d(p_w[0] - t_wc[0], p_w[1] - t_wc[1], p_w[2] - t_wc[2]);
    const Eigen::Matrix<T, 3, 1> p_c = q.conjugate() * d;
    // Points behind the camera give a large, finite residual rather than NaN.
    const T z = p_c.z() > T(1e-6) ? p_c.z() : T(1e-6);
    const T inv_z = T(1.0) / z;
    r[0] = T(fx) * (p_c.x() * inv_z - T(x));
    r[1] = T(fy) * (p_c.y() * inv_z - T(y));
    if constexpr (kWithDepth) r[2] = T(inverse_depth_sigma) * (p_c.z() - T(depth));
    return true;
  }

  double x, y, depth, inverse_depth_sigma, fx, fy;
};

double Chi2(const BaSettings& s, const BaProblem& p, const BaObservation& o) {
  const SE3d& T = p.T_world_camera[o.pose];
  const Eigen::Vector3d p_c = T.Inverse() * p.p_world[o.point];
  const double z = std::max(p_c.z(), 1e-6);
  const double rx = s.fx * (p_c.x() / z - o.normalized.x()), ry = s.fy * (p_c.y() / z - o.normalized.y());
  const double chi2 = (rx * rx + ry * ry) / (o.sigma * o.sigma);
  if (o.depth <= 0.0) return chi2;
  const double rd = (p_c.z() - o.depth) / o.depth_sigma;
  return chi2 + rd * rd;
}

}  // namespace

std::vector<double> ObservationChi2(const BaSettings& settings, const BaProblem& problem) {
  std::vector<double> chi2(problem.observations.size());
  for (size_t i = 0; i < chi2.size(); ++i) chi2[i] = Chi2(settings, problem, problem.observations[i]);
  return chi2;
}

std::vector<double> SolveBundleAdjustment(const BaSettings& settings, BaProblem* problem) {
  const size_t num_poses = problem->T_world_camera.size();
  std::vector<Eigen::Vector4d> q(num_poses);
  std::vector<Eigen::Vector3d> t(num_poses);
  for (size_t i = 0; i < num_poses; ++i) {
    q[i] = problem->T_world_camera[i].quaternion().coeffs();
    t[i] = problem->T_world_camera[i].translation();
  }
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  ceres::HuberLoss loss(settings.huber_px);
  ceres::EigenQuaternionManifold quaternion_manifold;
  for (const BaObservation& o : problem->observations) {
    ceres::CostFunction* cost = o.depth > 0.0
                                    ? static_cast<ceres::CostFunction*>(
                                          new ceres::AutoDiffCostFunction<ObservationCost<true>, 3, 4, 3, 3>(
                                              new ObservationCost<true>(o, settings)))
                                    : new ceres::AutoDiffCostFunction<ObservationCost<false>, 2, 4, 3, 3>(
                                          new ObservationCost<false>(o, settings));
    ceres_problem.AddResidualBlock(cost, &loss, q[o.pose].data(), t[o.pose].data(),
                                   problem->p_world[o.point].data());
  }
  for (size_t i = 0; i < num_poses; ++i) {
    if (!ceres_problem.HasParameterBlock(q[i].data())) continue;
    ceres_problem.SetManifold(q[i].data(), &quaternion_manifold);
    if (problem->pose_fixed[i]) {
      ceres_problem.SetParameterBlockConstant(q[i].data());
      ceres_problem.SetParameterBlockConstant(t[i].data());
    }
  }
  for (size_t i = 0; i < problem->p_world.size(); ++i) {
    if (problem->point_fixed[i] && ceres_problem.HasParameterBlock(problem->p_world[i].data())) {
      ceres_problem.SetParameterBlockConstant(problem->p_world[i].data());
    }
  }
  ceres::Solver::Options options;
  // Motion-only problems (every point fixed) are tiny and dense. With free
  // points the Schur complement over the point blocks is the standard
  // choice, also for a window of one pose: dense QR over its thousands of
  // point columns cost ~100 ms a keyframe in the closed loop.
  const bool motion_only = std::find(problem->point_fixed.begin(), problem->point_fixed.end(), false) ==
                           problem->point_fixed.end();
  options.linear_solver_type = motion_only ? ceres::DENSE_QR : ceres::SPARSE_SCHUR;
  options.max_num_iterations = settings.max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &ceres_problem, &summary);
  for (size_t i = 0; i < num_poses; ++i) {
    problem->T_world_camera[i] = SE3d(Eigen::Quaterniond(q[i].w(), q[i].x(), q[i].y(), q[i].z()), t[i]);
  }
  return ObservationChi2(settings, *problem);
}

}  // namespace simslam::slam_internal
