// SLAM options: validation and the YAML loader (see slam_options.h).
#include "simslam/slam/slam_options.h"

namespace simslam {
namespace {

template <typename T>
void Read(const ConfigNode& node, const char* key, T* field) {
  if (node.Has(key)) *field = node[key].As<T>();
}

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

// Reads one section and checks it; a failed IsValid points at the section.
template <typename Options, typename ReadFn>
void ReadSection(const ConfigNode& root, const char* key, Options* options, ReadFn read) {
  if (!root.Has(key)) return;
  const ConfigNode node = root[key];
  node.ExpectMap();
  read(node, options);
  std::string why;
  if (!options->IsValid(&why)) node.Fail(why);
}

}  // namespace

bool FeatureOptions::IsValid(std::string* why) const {
  // Bounded above: ORB reserves twice num_features keypoints per pyramid level.
  if (num_features < 50 || num_features > 100000) return Fail(why, "num_features must be in [50, 100000]");
  if (num_levels < 1 || num_levels > 12) return Fail(why, "num_levels must be in [1, 12]");
  if (!(scale_factor > 1.0 && scale_factor <= 2.0)) return Fail(why, "scale_factor must be in (1, 2]");
  if (fast_threshold < 1 || fast_threshold > 100) return Fail(why, "fast_threshold must be in [1, 100]");
  if (min_fast_threshold < 1 || min_fast_threshold > fast_threshold) {
    return Fail(why, "min_fast_threshold must be in [1, fast_threshold]");
  }
  if (grid_cell_px < 8) return Fail(why, "grid_cell_px must be >= 8");
  return true;
}

bool TrackingOptions::IsValid(std::string* why) const {
  if (!(reprojection_error_px > 0.0)) return Fail(why, "reprojection_error_px must be > 0");
  if (min_inliers < 6) return Fail(why, "min_inliers must be >= 6 (PnP needs a few more than 3)");
  if (ransac_iterations < 1) return Fail(why, "ransac_iterations must be >= 1");
  if (!(search_radius_px > 0.0)) return Fail(why, "search_radius_px must be > 0");
  if (max_hamming < 1 || max_hamming > 256) return Fail(why, "max_hamming must be in [1, 256]");
  if (!(match_ratio > 0.0 && match_ratio <= 1.0)) return Fail(why, "match_ratio must be in (0, 1]");
  if (local_keyframes < 1) return Fail(why, "local_keyframes must be >= 1");
  if (!(min_depth > 0.0 && min_depth < max_depth)) return Fail(why, "need 0 < min_depth < max_depth");
  if (!(depth_sigma_m > 0.0)) return Fail(why, "depth_sigma_m must be > 0");
  if (!(depth_sigma_growth >= 0.0)) return Fail(why, "depth_sigma_growth must be >= 0");
  if (relocalization_attempts < 0) return Fail(why, "relocalization_attempts must be >= 0");
  if (relocalization_frames < 1 || relocalization_frames > 100)
    return Fail(why, "relocalization_frames must be in [1, 100]");
  if (!(max_speed_mps > 0.0)) return Fail(why, "max_speed_mps must be > 0");
  if (!(max_angular_speed_dps > 0.0)) return Fail(why, "max_angular_speed_dps must be > 0");
  if (!(max_bridge_s >= 0.0)) return Fail(why, "max_bridge_s must be >= 0");
  return true;
}

bool KeyframeOptions::IsValid(std::string* why) const {
  if (!(min_tracked_ratio > 0.0 && min_tracked_ratio < 1.0))
    return Fail(why, "min_tracked_ratio must be in (0, 1)");
  if (min_tracked < 1) return Fail(why, "min_tracked must be >= 1");
  if (!(max_translation_m > 0.0)) return Fail(why, "max_translation_m must be > 0");
  if (!(max_rotation_deg > 0.0)) return Fail(why, "max_rotation_deg must be > 0");
  if (max_frames < 1) return Fail(why, "max_frames must be >= 1");
  return true;
}

bool LocalBaOptions::IsValid(std::string* why) const {
  if (window_keyframes < 2) return Fail(why, "window_keyframes must be >= 2");
  if (max_iterations < 1) return Fail(why, "max_iterations must be >= 1");
  if (!(huber_px > 0.0)) return Fail(why, "huber_px must be > 0");
  return true;
}

bool LoopOptions::IsValid(std::string* why) const {
  if (!place.IsValid(why) || !pose_graph.IsValid(why)) return false;
  if (min_inliers < 12) return Fail(why, "min_inliers must be >= 12");
  if (!(max_residual_m > 0.0)) return Fail(why, "max_residual_m must be > 0");
  if (!(max_residual_deg > 0.0)) return Fail(why, "max_residual_deg must be > 0");
  if (!(max_drift_m >= 0.0 && max_drift_ratio >= 0.0 && max_drift_deg >= 0.0 && max_drift_deg_per_m >= 0.0)) {
    return Fail(why, "max_drift_m, max_drift_ratio, max_drift_deg and max_drift_deg_per_m must be >= 0");
  }
  return true;
}

bool SlamOptions::IsValid(std::string* why) const {
  return features.IsValid(why) && tracking.IsValid(why) && keyframes.IsValid(why) && local_ba.IsValid(why) &&
         loop.IsValid(why) && map.IsValid(why);
}

nlohmann::json SlamOptionsJson(const SlamOptions& o) {
  const FeatureOptions& f = o.features;
  const TrackingOptions& t = o.tracking;
  const KeyframeOptions& k = o.keyframes;
  const LocalBaOptions& b = o.local_ba;
  const LoopOptions& l = o.loop;
  const DenseMapOptions& m = o.map;
  nlohmann::json j;
  j["features"] = {{"num_features", f.num_features},
                   {"num_levels", f.num_levels},
                   {"scale_factor", f.scale_factor},
                   {"fast_threshold", f.fast_threshold},
                   {"min_fast_threshold", f.min_fast_threshold},
                   {"grid_cell_px", f.grid_cell_px}};
  j["tracking"] = {{"reprojection_error_px", t.reprojection_error_px},
                   {"min_inliers", t.min_inliers},
                   {"ransac_iterations", t.ransac_iterations},
                   {"search_radius_px", t.search_radius_px},
                   {"max_hamming", t.max_hamming},
                   {"match_ratio", t.match_ratio},
                   {"local_keyframes", t.local_keyframes},
                   {"min_depth", t.min_depth},
                   {"max_depth", t.max_depth},
                   {"depth_sigma_m", t.depth_sigma_m},
                   {"depth_sigma_growth", t.depth_sigma_growth},
                   {"relocalization_attempts", t.relocalization_attempts},
                   {"relocalization_frames", t.relocalization_frames},
                   {"max_speed_mps", t.max_speed_mps},
                   {"max_angular_speed_dps", t.max_angular_speed_dps},
                   {"max_bridge_s", t.max_bridge_s},
                   {"dense_fallback", t.dense_fallback}};
  j["keyframes"] = {{"min_tracked_ratio", k.min_tracked_ratio},
                    {"min_tracked", k.min_tracked},
                    {"max_translation_m", k.max_translation_m},
                    {"max_rotation_deg", k.max_rotation_deg},
                    {"max_frames", k.max_frames}};
  j["local_ba"] = {{"enabled", b.enabled},
                   {"window_keyframes", b.window_keyframes},
                   {"max_iterations", b.max_iterations},
                   {"huber_px", b.huber_px},
                   {"threaded", b.threaded}};
  j["loop"] = {
      {"enabled", l.enabled},
      {"min_inliers", l.min_inliers},
      {"max_residual_m", l.max_residual_m},
      {"max_residual_deg", l.max_residual_deg},
      {"max_drift_m", l.max_drift_m},
      {"max_drift_ratio", l.max_drift_ratio},
      {"max_drift_deg", l.max_drift_deg},
      {"max_drift_deg_per_m", l.max_drift_deg_per_m},
      {"place_recognition",
       {{"num_tables", l.place.num_tables},
        {"bits_per_word", l.place.bits_per_word},
        {"seed", l.place.seed},
        {"exclude_recent", l.place.exclude_recent},
        {"min_relative_score", l.place.min_relative_score},
        {"min_score", l.place.min_score},
        {"consistency_queries", l.place.consistency_queries},
        {"consistency_window", l.place.consistency_window}}},
      {"pose_graph",
       {{"loop_loss_scale", l.pose_graph.loop_loss_scale}, {"max_iterations", l.pose_graph.max_iterations}}}};
  j["map"] = {{"voxel_size", m.voxel_size},
              {"min_depth", m.min_depth},
              {"max_depth", m.max_depth},
              {"pixel_stride", m.pixel_stride},
              {"max_edge_step", m.max_edge_step},
              {"grid_resolution", m.grid_resolution},
              {"obstacle_min_height", m.obstacle_min_height},
              {"obstacle_max_height", m.obstacle_max_height},
              {"grid_margin", m.grid_margin},
              {"max_build_points", m.max_build_points}};
  j["deterministic"] = o.deterministic;
  j["depth_scale_correction"] = o.depth_scale_correction;
  return j;
}

SlamOptions ParseSlamOptions(const ConfigNode& root) {
  root.ExpectMap();
  root.ExpectKeys({"features", "tracking", "keyframes", "local_ba", "loop", "map", "deterministic",
                   "depth_scale_correction"});
  SlamOptions o;
  Read(root, "deterministic", &o.deterministic);
  Read(root, "depth_scale_correction", &o.depth_scale_correction);
  ReadSection(root, "features", &o.features, [](const ConfigNode& n, FeatureOptions* f) {
    n.ExpectKeys({"num_features", "num_levels", "scale_factor", "fast_threshold", "min_fast_threshold",
                  "grid_cell_px"});
    Read(n, "num_features", &f->num_features);
    Read(n, "num_levels", &f->num_levels);
    Read(n, "scale_factor", &f->scale_factor);
    Read(n, "fast_threshold", &f->fast_threshold);
    Read(n, "min_fast_threshold", &f->min_fast_threshold);
    Read(n, "grid_cell_px", &f->grid_cell_px);
  });
  ReadSection(root, "tracking", &o.tracking, [](const ConfigNode& n, TrackingOptions* t) {
    n.ExpectKeys({"reprojection_error_px", "min_inliers", "ransac_iterations", "search_radius_px",
                  "max_hamming", "match_ratio", "local_keyframes", "min_depth", "max_depth", "depth_sigma_m",
                  "depth_sigma_growth", "relocalization_attempts", "relocalization_frames", "max_speed_mps",
                  "max_angular_speed_dps", "max_bridge_s", "dense_fallback"});
    Read(n, "reprojection_error_px", &t->reprojection_error_px);
    Read(n, "min_inliers", &t->min_inliers);
    Read(n, "ransac_iterations", &t->ransac_iterations);
    Read(n, "search_radius_px", &t->search_radius_px);
    Read(n, "max_hamming", &t->max_hamming);
    Read(n, "match_ratio", &t->match_ratio);
    Read(n, "local_keyframes", &t->local_keyframes);
    Read(n, "min_depth", &t->min_depth);
    Read(n, "max_depth", &t->max_depth);
    Read(n, "depth_sigma_m", &t->depth_sigma_m);
    Read(n, "depth_sigma_growth", &t->depth_sigma_growth);
    Read(n, "relocalization_attempts", &t->relocalization_attempts);
    Read(n, "relocalization_frames", &t->relocalization_frames);
    Read(n, "max_speed_mps", &t->max_speed_mps);
    Read(n, "max_angular_speed_dps", &t->max_angular_speed_dps);
    Read(n, "max_bridge_s", &t->max_bridge_s);
    Read(n, "dense_fallback", &t->dense_fallback);
  });
  ReadSection(root, "keyframes", &o.keyframes, [](const ConfigNode& n, KeyframeOptions* k) {
    n.ExpectKeys({"min_tracked_ratio", "min_tracked", "max_translation_m", "max_rotation_deg", "max_frames"});
    Read(n, "min_tracked_ratio", &k->min_tracked_ratio);
    Read(n, "min_tracked", &k->min_tracked);
    Read(n, "max_translation_m", &k->max_translation_m);
    Read(n, "max_rotation_deg", &k->max_rotation_deg);
    Read(n, "max_frames", &k->max_frames);
  });
  ReadSection(root, "local_ba", &o.local_ba, [](const ConfigNode& n, LocalBaOptions* b) {
    n.ExpectKeys({"enabled", "window_keyframes", "max_iterations", "huber_px", "threaded"});
    Read(n, "enabled", &b->enabled);
    Read(n, "window_keyframes", &b->window_keyframes);
    Read(n, "max_iterations", &b->max_iterations);
    Read(n, "huber_px", &b->huber_px);
    Read(n, "threaded", &b->threaded);
  });
  ReadSection(root, "loop", &o.loop, [](const ConfigNode& n, LoopOptions* l) {
    n.ExpectKeys({"enabled", "min_inliers", "max_residual_m", "max_residual_deg", "max_drift_m",
                  "max_drift_ratio", "max_drift_deg", "max_drift_deg_per_m", "place_recognition",
                  "pose_graph"});
    Read(n, "enabled", &l->enabled);
    Read(n, "min_inliers", &l->min_inliers);
    Read(n, "max_residual_m", &l->max_residual_m);
    Read(n, "max_residual_deg", &l->max_residual_deg);
    Read(n, "max_drift_m", &l->max_drift_m);
    Read(n, "max_drift_ratio", &l->max_drift_ratio);
    Read(n, "max_drift_deg", &l->max_drift_deg);
    Read(n, "max_drift_deg_per_m", &l->max_drift_deg_per_m);
    if (n.Has("place_recognition")) {
      const ConfigNode p = n["place_recognition"];
      p.ExpectMap();
      p.ExpectKeys({"num_tables", "bits_per_word", "seed", "exclude_recent", "min_relative_score",
                    "min_score", "consistency_queries", "consistency_window"});
      PlaceRecognitionOptions& r = l->place;
      Read(p, "num_tables", &r.num_tables);
      Read(p, "bits_per_word", &r.bits_per_word);
      Read(p, "seed", &r.seed);
      Read(p, "exclude_recent", &r.exclude_recent);
      Read(p, "min_relative_score", &r.min_relative_score);
      Read(p, "min_score", &r.min_score);
      Read(p, "consistency_queries", &r.consistency_queries);
      Read(p, "consistency_window", &r.consistency_window);
    }
    if (n.Has("pose_graph")) {
      const ConfigNode p = n["pose_graph"];
      p.ExpectMap();
      p.ExpectKeys({"loop_loss_scale", "max_iterations"});
      Read(p, "loop_loss_scale", &l->pose_graph.loop_loss_scale);
      Read(p, "max_iterations", &l->pose_graph.max_iterations);
    }
  });
  ReadSection(root, "map", &o.map, [](const ConfigNode& n, DenseMapOptions* m) {
    n.ExpectKeys({"voxel_size", "min_depth", "max_depth", "pixel_stride", "max_edge_step", "grid_resolution",
                  "obstacle_min_height", "obstacle_max_height", "grid_margin", "max_build_points"});
    Read(n, "voxel_size", &m->voxel_size);
    Read(n, "min_depth", &m->min_depth);
    Read(n, "max_depth", &m->max_depth);
    Read(n, "pixel_stride", &m->pixel_stride);
    Read(n, "max_edge_step", &m->max_edge_step);
    Read(n, "grid_resolution", &m->grid_resolution);
    Read(n, "obstacle_min_height", &m->obstacle_min_height);
    Read(n, "obstacle_max_height", &m->obstacle_max_height);
    Read(n, "grid_margin", &m->grid_margin);
    Read(n, "max_build_points", &m->max_build_points);
  });
  return o;
}

}  // namespace simslam
