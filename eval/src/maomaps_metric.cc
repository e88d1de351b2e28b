// MAOMaps-compatible view-based metric on OctoMap (see maomaps_metric.h).
#include "simslam/eval/maomaps_metric.h"

#include <octomap/OcTree.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "simslam/core/error.h"

namespace simslam {
namespace {

octomap::point3d ToOcto(const Eigen::Vector3d& p) {
  return octomap::point3d(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
}
Eigen::Vector3d FromOcto(const octomap::point3d& p) { return Eigen::Vector3d(p.x(), p.y(), p.z()); }

// The cloud inserted as one scan from the world origin, as their code does.
std::unique_ptr<octomap::OcTree> BuildTree(const std::vector<Eigen::Vector3f>& cloud, double resolution) {
  auto tree = std::make_unique<octomap::OcTree>(resolution);
  octomap::Pointcloud scan;
  scan.reserve(cloud.size());
  for (const Eigen::Vector3f& p : cloud) scan.push_back(p.x(), p.y(), p.z());
  tree->insertPointCloud(scan, octomap::point3d(0.0f, 0.0f, 0.0f));
  return tree;
}

std::vector<Eigen::Vector3d> OccupiedLeafCentres(const octomap::OcTree& tree) {
  std::vector<Eigen::Vector3d> centres;
  for (auto it = tree.begin_tree(); it != tree.end_tree(); ++it) {
    if (it.isLeaf() && tree.isNodeOccupied(*it)) centres.emplace_back(it.getX(), it.getY(), it.getZ());
  }
  return centres;
}

// The centre of the first occupied voxel from `origin` along `direction`
// (not normalised) up to max_range; unknown and free voxels are passed, as
// their search-the-key-ray loop passes them.
std::optional<Eigen::Vector3d> FirstOccupied(const octomap::OcTree& tree, const Eigen::Vector3d& origin,
                                             const Eigen::Vector3d& direction, double max_range) {
  octomap::point3d end;
  if (!tree.castRay(ToOcto(origin), ToOcto(direction), end, /*ignoreUnknownCells=*/true, max_range))
    return std::nullopt;
  return FromOcto(end);
}

// One (voxel, t) correspondence.
struct Pair {
  double abs = 0.0, rel = 0.0;
};

}  // namespace

bool MaoMapsOptions::IsValid(std::string* why) const {
  for (const double v : {resolution_m, visibility_tolerance_m, visibility_ray_factor, gt_ray_factor}) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      *why = "MAOMaps mode: resolution, tolerance and ray factors must be > 0";
      return false;
    }
  }
  return true;
}

MaoMapsResult EvaluateMaoMapsMetric(const std::vector<Eigen::Vector3f>& gt_cloud,
                                    const std::vector<Eigen::Vector3f>& map_est,
                                    const std::vector<SE3d>& T_world_camera_est,
                                    const std::vector<SE3d>& T_world_camera_true, const CameraModel& camera,
                                    const MaoMapsOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("view metric: " + why);
  if (!camera.IsValid(&why)) throw InputError("view metric: camera: " + why);
  if (T_world_camera_est.size() != T_world_camera_true.size())
    throw InputError("MAOMaps mode: " + std::to_string(T_world_camera_est.size()) + " estimated poses but " +
                     std::to_string(T_world_camera_true.size()) + " true ones");
  if (gt_cloud.empty() || map_est.empty()) throw InputError("MAOMaps mode: an empty cloud");
  const std::unique_ptr<octomap::OcTree> gt_tree = BuildTree(gt_cloud, options.resolution_m);
  const std::unique_ptr<octomap::OcTree> est_tree = BuildTree(map_est, options.resolution_m);
  const std::vector<Eigen::Vector3d> voxels = OccupiedLeafCentres(*est_tree);
  MaoMapsResult result;
  result.gt_voxels = OccupiedLeafCentres(*gt_tree).size();
  result.est_voxels = voxels.size();

  // Their field of view, in OpenCV camera coordinates: (x, y) / z inside
  // the half-angles, the sign of z never tested (see the header).
  const double tan_x = 0.5 * camera.width / camera.fx;
  const double tan_y = 0.5 * camera.height / camera.fy;
  const size_t frames = T_world_camera_est.size();
  std::vector<SE3d> T_camera_world_est(frames), T_camera_world_true(frames);
  for (size_t t = 0; t < frames; ++t) {
    T_camera_world_est[t] = T_world_camera_est[t].Inverse();
    T_camera_world_true[t] = T_world_camera_true[t].Inverse();
  }

  // Per voxel: the pairs of each pick, filled in parallel, summed in order.
  struct VoxelPairs {
    std::vector<Pair> all;
    std::optional<Pair> first, last, nearest;
    bool visible = false;
  };
  std::vector<VoxelPairs> per_voxel(voxels.size());
  tbb::parallel_for(size_t{0}, voxels.size(), [&](size_t i) {
    const Eigen::Vector3d& coord = voxels[i];
    std::vector<size_t> moments;
    for (size_t t = 0; t < frames; ++t) {
      const Eigen::Vector3d p_camera = T_camera_world_est[t] * coord;
      const double x = p_camera.x() / p_camera.z();
      const double y = p_camera.y() / p_camera.z();
      if (!(std::abs(x) < tan_x && std::abs(y) < tan_y)) continue;
      const Eigen::Vector3d& position = T_world_camera_est[t].translation();
      const Eigen::Vector3d towards = coord - position;
      const std::optional<Eigen::Vector3d> first =
          FirstOccupied(*est_tree, position, towards, options.visibility_ray_factor * towards.norm());
      if (first && (*first - coord).norm() < options.visibility_tolerance_m) moments.push_back(t);
    }
    VoxelPairs& out = per_voxel[i];
    out.visible = !moments.empty();
    size_t nearest_t = moments.empty() ? 0 : moments.front();
    double nearest_distance = 1e9;  // their initial minimum
    for (const size_t t : moments) {
      const double d = (T_world_camera_est[t].translation() - coord).norm();
      if (d < nearest_distance) {
        nearest_distance = d;
        nearest_t = t;
      }
    }
    for (const size_t t : moments) {
      const Eigen::Vector3d p_camera = T_camera_world_est[t] * coord;
      const Eigen::Vector3d& gt_position = T_world_camera_true[t].translation();
      const Eigen::Vector3d gt_direction = T_world_camera_true[t].rotation() * p_camera;
      const std::optional<Eigen::Vector3d> hit =
          FirstOccupied(*gt_tree, gt_position, gt_direction, options.gt_ray_factor * gt_direction.norm());
      if (!hit) continue;
      const Pair pair{(*hit - coord).norm(), (T_camera_world_true[t] * *hit - p_camera).norm()};
      out.all.push_back(pair);
      if (t == moments.front()) out.first = pair;
      if (t == moments.back()) out.last = pair;
      if (t == nearest_t) out.nearest = pair;
    }
  });

  const auto add = [](const Pair& p, MaoMapsValues* v) {
    ++v->pairs;
    v->abs_mean += p.abs;
    v->rel_mean += p.rel;
  };
  for (const VoxelPairs& v : per_voxel) {
    if (!v.visible) {
      ++result.not_visible;
      continue;
    }
    if (v.all.empty()) ++result.no_correspondence;
    for (const Pair& p : v.all) add(p, &result.all);
    if (v.first) add(*v.first, &result.first);
    if (v.last) add(*v.last, &result.last);
    if (v.nearest) add(*v.nearest, &result.nearest);
  }
  for (MaoMapsValues* v : {&result.first, &result.last, &result.nearest, &result.all}) {
    if (v->pairs == 0) continue;
    v->abs_mean /= static_cast<double>(v->pairs);
    v->rel_mean /= static_cast<double>(v->pairs);
  }
  return result;
}

}  // namespace simslam
