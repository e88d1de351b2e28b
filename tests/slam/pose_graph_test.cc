// Pose-graph optimisation with known answers: a drifted square loop pulled
// back by its loop edge, an exact chain that must come out exact, a wrong
// loop held off by the Huber loss, fixed nodes, and option checks.
#include "simslam/slam/pose_graph.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "test_support.h"

namespace simslam {
namespace {

constexpr double kPi = std::numbers::pi;
// Exact edges: the solver stops on the gradient tolerance with the residual
// at rounding level.
constexpr double kExactPoseToleranceM = 1e-9;
constexpr double kExactAngleToleranceRad = 1e-9;
// How closely the optimiser recovers a per-edge rotation drift that the loop
// makes visible: least squares spreads it nearly, not exactly, evenly.
constexpr double kDriftRecoveryRelTol = 0.2;
// Odometry with sigma 1 cm / 0.01 rad, loops likewise.
constexpr double kOdometryInformation = 1e4;

constexpr int kPerSide = 5;
constexpr int kSquareNodes = 4 * kPerSide;
constexpr double kSideM = 4.0;

Eigen::Quaterniond Yaw(double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
}

// Poses walking a kSideM square, turning 90 degrees at each corner, with a
// gentle height wave so the problem is not planar.
std::vector<SE3d> SquareTruth() {
  const Eigen::Vector3d corners[4] = {{0, 0, 0}, {kSideM, 0, 0}, {kSideM, kSideM, 0}, {0, kSideM, 0}};
  std::vector<SE3d> T_world_node;
  for (int i = 0; i < kSquareNodes; ++i) {
    const int side = i / kPerSide;
    const double u = static_cast<double>(i % kPerSide) / kPerSide;
    Eigen::Vector3d p = (1.0 - u) * corners[side] + u * corners[(side + 1) % 4];
    p.z() = 0.2 * std::sin(2.0 * kPi * i / kSquareNodes);
    T_world_node.emplace_back(Yaw(side * kPi / 2), p);
  }
  return T_world_node;
}

PoseGraphEdge Edge(const std::vector<SE3d>& T_world_node, int from, int to, bool is_loop,
                   const SE3d& T_error = SE3d()) {
  PoseGraphEdge edge;
  edge.from = from;
  edge.to = to;
  edge.T_from_to = T_world_node[from].Inverse() * T_world_node[to] * T_error;
  edge.information *= kOdometryInformation;
  edge.is_loop = is_loop;
  return edge;
}

std::map<int, SE3d> AsMap(const std::vector<SE3d>& poses) {
  std::map<int, SE3d> map;
  for (size_t i = 0; i < poses.size(); ++i) map[static_cast<int>(i)] = poses[i];
  return map;
}

double PositionRmse(const std::map<int, SE3d>& estimate, const std::vector<SE3d>& truth) {
  double sum = 0.0;
  for (const auto& [id, T] : estimate) sum += (T.translation() - truth[id].translation()).squaredNorm();
  return std::sqrt(sum / estimate.size());
}

double MaxPositionError(const std::map<int, SE3d>& estimate, const std::vector<SE3d>& truth) {
  double worst = 0.0;
  for (const auto& [id, T] : estimate)
    worst = std::max(worst, (T.translation() - truth[id].translation()).norm());
  return worst;
}

// Chains the measured odometry from node 0 at its true pose: dead reckoning.
std::map<int, SE3d> DeadReckoning(const std::vector<PoseGraphEdge>& odometry, const SE3d& T_world_first) {
  std::map<int, SE3d> T_world_node{{0, T_world_first}};
  for (const PoseGraphEdge& edge : odometry)
    T_world_node[edge.to] = T_world_node.at(edge.from) * edge.T_from_to;
  return T_world_node;
}

TEST(OptimizePoseGraph, LoopEdgeRemovesMostOfAKnownDrift) {
  const std::vector<SE3d> truth = SquareTruth();
  // Every odometry step over-reports 2 cm forward, 1 cm sideways and 0.01 rad
  // of yaw (plus a little roll): 20 steps accumulate metres of loop error.
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.02, 0.01, 0.0, 0.002, 0.0, 0.01;
  const SE3d drift = SE3d::Exp(xi);
  std::vector<PoseGraphEdge> edges;
  for (int i = 0; i + 1 < kSquareNodes; ++i) edges.push_back(Edge(truth, i, i + 1, false, drift));
  std::map<int, SE3d> T_world_node = DeadReckoning(edges, truth[0]);
  edges.push_back(Edge(truth, kSquareNodes - 1, 0, true));  // exact loop closure

  const double rmse_before = PositionRmse(T_world_node, truth);
  const SE3d loop_before =
      edges.back().T_from_to.Inverse() * T_world_node.at(kSquareNodes - 1).Inverse() * truth[0];
  const PoseGraphSummary summary = OptimizePoseGraph(edges, {0}, PoseGraphOptions{}, &T_world_node);
  ASSERT_TRUE(summary.success) << summary.message;
  const double rmse_after = PositionRmse(T_world_node, truth);
  // Measured: RMSE 0.295 m dead-reckoned, 0.099 m optimised (cost 58.5 ->
  // 9.31 in 10 iterations). The rotation drift is taken out: each odometry
  // edge is left with 0.0088 to 0.0104 rad of error against the 0.0102 rad
  // it was given. The translation drift is constant in the body frame, so
  // once the rotations are right it cancels around the closed square: the
  // loop cannot see it and each edge keeps its measured translation (0.7 mm).
  EXPECT_LT(rmse_after, 0.5 * rmse_before) << rmse_before << " -> " << rmse_after;
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  ASSERT_EQ(summary.edge_errors.size(), edges.size());
  const double drift_m = drift.translation().norm();
  const double drift_rad = RotationAngle(drift.rotation());
  for (int e = 0; e + 1 < kSquareNodes; ++e) {
    EXPECT_NEAR(summary.edge_errors[e].rotation_rad, drift_rad, kDriftRecoveryRelTol * drift_rad)
        << "edge " << e;
    EXPECT_LT(summary.edge_errors[e].translation_m, 0.1 * drift_m) << "edge " << e;
  }
  // The loop had 0.56 m and 0.19 rad of error before; it closes to 0.7 mm
  // and 0.0089 rad.
  EXPECT_GT(loop_before.translation().norm(), 0.5);
  EXPECT_LT(summary.edge_errors.back().translation_m, 0.01);
  EXPECT_LT(summary.edge_errors.back().rotation_rad, drift_rad);
}

TEST(OptimizePoseGraph, ExactChainComesOutExact) {
  const std::vector<SE3d> truth = SquareTruth();
  std::vector<PoseGraphEdge> edges;
  for (int i = 0; i + 1 < kSquareNodes; ++i) edges.push_back(Edge(truth, i, i + 1, false));
  edges.push_back(Edge(truth, kSquareNodes - 1, 0, true));
  edges.push_back(Edge(truth, 2, 12, true));
  // Start everything but the fixed node at the origin, far from the answer.
  std::map<int, SE3d> T_world_node;
  for (int i = 0; i < kSquareNodes; ++i) T_world_node[i] = i == 0 ? truth[0] : SE3d();

  const PoseGraphSummary summary = OptimizePoseGraph(edges, {0}, PoseGraphOptions{}, &T_world_node);
  ASSERT_TRUE(summary.success) << summary.message;
  for (int i = 0; i < kSquareNodes; ++i) {
    EXPECT_LT((T_world_node[i].translation() - truth[i].translation()).norm(), kExactPoseToleranceM) << i;
    EXPECT_LT(AngleBetween(T_world_node[i].quaternion(), truth[i].quaternion()), kExactAngleToleranceRad)
        << i;
  }
  for (const PoseGraphEdgeError& error : summary.edge_errors) {
    EXPECT_LT(error.translation_m, kExactPoseToleranceM);
    EXPECT_LT(error.rotation_rad, kExactAngleToleranceRad);
  }
}

// A wrong loop (1 m and 0.3 rad off) among exact odometry and two good loops.
class WrongLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    truth_ = SquareTruth();
    for (int i = 0; i + 1 < kSquareNodes; ++i) edges_.push_back(Edge(truth_, i, i + 1, false));
    edges_.push_back(Edge(truth_, kSquareNodes - 1, 0, true));
    edges_.push_back(Edge(truth_, 3, 13, true));
    Eigen::Matrix<double, 6, 1> xi;
    xi << 0.8, -0.6, 0.0, 0.0, 0.0, 0.3;
    edges_.push_back(Edge(truth_, 7, 17, true, SE3d::Exp(xi)));
  }

  std::vector<SE3d> truth_;
  std::vector<PoseGraphEdge> edges_;
  static constexpr size_t kWrongEdge = kSquareNodes + 1;
};

// With the Huber loss the wrong loop pulls with a bounded force (one sigma of
// its whitened residual) against the stiff odometry, so no pose moves more
// than this. Measured: 0.065 m, about the same for a loop 0.5 m or 4 m off;
// 0.40 m without the robust loss.
constexpr double kHuberDisplacementToleranceM = 0.1;

TEST_F(WrongLoopTest, WrongLoopHasTheLargestErrorAndHuberKeepsPosesInPlace) {
  std::map<int, SE3d> T_world_node = AsMap(truth_);
  const PoseGraphSummary summary = OptimizePoseGraph(edges_, {0}, PoseGraphOptions{}, &T_world_node);
  ASSERT_TRUE(summary.success) << summary.message;
  ASSERT_EQ(summary.edge_errors.size(), edges_.size());
  for (size_t e = 0; e < edges_.size(); ++e) {
    if (e == kWrongEdge) continue;
    EXPECT_LT(summary.edge_errors[e].translation_m, summary.edge_errors[kWrongEdge].translation_m) << e;
    EXPECT_LT(summary.edge_errors[e].rotation_rad, summary.edge_errors[kWrongEdge].rotation_rad) << e;
  }
  EXPECT_LT(MaxPositionError(T_world_node, truth_), kHuberDisplacementToleranceM);
  // The wrong edge keeps most of its 1 m error (measured 0.80 m, 0.26 rad;
  // the other edges at most 9 mm, 0.019 rad), which is what lets a caller
  // reject it by its edge error.
  EXPECT_GT(summary.edge_errors[kWrongEdge].translation_m, 0.75);
}

TEST_F(WrongLoopTest, WithoutHuberTheWrongLoopBendsTheGraph) {
  // The same edge treated as odometry (quadratic): the check above would
  // fail, so it really measures the loss.
  edges_[kWrongEdge].is_loop = false;
  std::map<int, SE3d> T_world_node = AsMap(truth_);
  const PoseGraphSummary summary = OptimizePoseGraph(edges_, {0}, PoseGraphOptions{}, &T_world_node);
  ASSERT_TRUE(summary.success) << summary.message;
  // Measured: 0.40 m, while the wrong edge itself is left with 6 cm and
  // would look acceptable.
  EXPECT_GT(MaxPositionError(T_world_node, truth_), 2.0 * kHuberDisplacementToleranceM);
}

TEST(OptimizePoseGraph, FixedNodesDoNotMove) {
  const std::vector<SE3d> truth = SquareTruth();
  std::vector<PoseGraphEdge> edges;
  for (int i = 0; i + 1 < kSquareNodes; ++i) edges.push_back(Edge(truth, i, i + 1, false));
  std::map<int, SE3d> T_world_node = AsMap(truth);
  // Node 10 is fixed 0.5 m and 0.2 rad away from where its edges want it.
  T_world_node[10] =
      SE3d(Yaw(0.2) * truth[10].quaternion(), truth[10].translation() + Eigen::Vector3d(0.5, 0, 0));
  // A node no edge touches stays as it is too.
  T_world_node[99] = SE3d(Yaw(1.0), Eigen::Vector3d(1, 2, 3));
  const std::map<int, SE3d> before = T_world_node;

  const PoseGraphSummary summary = OptimizePoseGraph(edges, {0, 10}, PoseGraphOptions{}, &T_world_node);
  ASSERT_TRUE(summary.success) << summary.message;
  for (int id : {0, 10, 99}) {
    EXPECT_EQ(T_world_node[id].translation(), before.at(id).translation()) << id;
    EXPECT_EQ(T_world_node[id].quaternion().coeffs(), before.at(id).quaternion().coeffs()) << id;
  }
  // The free nodes between the two did move to share the conflict.
  EXPECT_GT((T_world_node[5].translation() - before.at(5).translation()).norm(), 0.01);
}

TEST(OptimizePoseGraph, NoEdgesLeavesPosesAlone) {
  std::map<int, SE3d> T_world_node{{0, SE3d()}, {1, SE3d(Yaw(0.5), Eigen::Vector3d(1, 0, 0))}};
  const std::map<int, SE3d> before = T_world_node;
  const PoseGraphSummary summary = OptimizePoseGraph({}, {0}, PoseGraphOptions{}, &T_world_node);
  EXPECT_TRUE(summary.success);
  EXPECT_TRUE(summary.edge_errors.empty());
  EXPECT_EQ(T_world_node.at(1).translation(), before.at(1).translation());
}

TEST(OptimizePoseGraphDeathTest, UnknownNodeOrNoFixedNodeIsABug) {
  const std::vector<SE3d> truth = SquareTruth();
  std::map<int, SE3d> T_world_node = AsMap(truth);
  const std::vector<PoseGraphEdge> unknown = {Edge(truth, 0, 1, false), [&] {
                                                PoseGraphEdge edge = Edge(truth, 1, 2, false);
                                                edge.to = 1000;
                                                return edge;
                                              }()};
  EXPECT_DEATH(OptimizePoseGraph(unknown, {0}, PoseGraphOptions{}, &T_world_node), "internal check failed");
  const std::vector<PoseGraphEdge> good = {Edge(truth, 0, 1, false)};
  EXPECT_DEATH(OptimizePoseGraph(good, {}, PoseGraphOptions{}, &T_world_node), "internal check failed");
  EXPECT_DEATH(OptimizePoseGraph(good, {1000}, PoseGraphOptions{}, &T_world_node), "internal check failed");
}

TEST(OptimizePoseGraph, InvalidOptionsAreInputErrors) {
  std::map<int, SE3d> T_world_node{{0, SE3d()}, {1, SE3d()}};
  PoseGraphEdge edge;
  edge.from = 0;
  edge.to = 1;
  PoseGraphOptions options;
  options.max_iterations = 0;
  EXPECT_EQ(test::InputErrorMessage([&] { OptimizePoseGraph({edge}, {0}, options, &T_world_node); }),
            "pose_graph.max_iterations: must be >= 1");
}

TEST(PoseGraphOptions, IsValidRejectsBadOptions) {
  std::string why;
  EXPECT_TRUE(PoseGraphOptions{}.IsValid(&why)) << why;
  const auto rejects = [](auto mutate, const std::string& field) {
    PoseGraphOptions options;
    mutate(options);
    std::string reason;
    EXPECT_FALSE(options.IsValid(&reason)) << field;
    EXPECT_NE(reason.find(field), std::string::npos) << reason;
  };
  rejects([](PoseGraphOptions& o) { o.max_iterations = 0; }, "max_iterations");
  rejects([](PoseGraphOptions& o) { o.max_iterations = -3; }, "max_iterations");
  rejects([](PoseGraphOptions& o) { o.num_threads = 0; }, "num_threads");
  rejects([](PoseGraphOptions& o) { o.loop_loss_scale = 0.0; }, "loop_loss_scale");
  rejects([](PoseGraphOptions& o) { o.loop_loss_scale = std::nan(""); }, "loop_loss_scale");
}

}  // namespace
}  // namespace simslam
