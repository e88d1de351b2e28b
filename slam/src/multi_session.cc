// Session maps (record, save, load) and the merge of two sessions (see
// multi_session.h).
#include "simslam/slam/multi_session.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <optional>
#include <set>

#include "features.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr char kMagic[8] = {'S', 'S', 'S', 'E', 'S', 'S', 'N', '1'};
// ICP samples about this many points of the second keyframe's depth: enough
// for a 6-DoF fit and an overlap fraction, cheap per candidate.
constexpr int kIcpSamplesPerAxis = 80;
// Odometry between keyframes of different segments of one session: the
// session never related them, so the edge only keeps the graph connected.
constexpr double kSegmentJoinInformation = 1e-6;

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) / kRadPerDeg;
}

// ---- binary I/O ------------------------------------------------------------

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    bytes_.append(p, sizeof(T));
  }
  void PutBytes(const void* data, size_t n) { bytes_.append(static_cast<const char*>(data), n); }
  const std::string& bytes() const { return bytes_; }
  void Clear() { bytes_.clear(); }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(std::string bytes, std::string path) : bytes_(std::move(bytes)), path_(std::move(path)) {}
  template <typename T>
  T Get() {
    T v;
    GetBytes(&v, sizeof(T));
    return v;
  }
  void GetBytes(void* out, size_t n) {
    if (n > bytes_.size() - pos_) Fail("ends early (a cut file?)");
    std::memcpy(out, bytes_.data() + pos_, n);
    pos_ += n;
  }
  // A count that the rest of the file can hold `bytes_each` per item of.
  size_t Count(size_t bytes_each) {
    const uint64_t n = Get<uint64_t>();
    if (bytes_each > 0 && n > (bytes_.size() - pos_) / bytes_each) Fail("a count exceeds the file's size");
    return static_cast<size_t>(n);
  }
  bool AtEnd() const { return pos_ == bytes_.size(); }
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(path_ + ": not a simslam session map: " + what +
                     "; rerun `simslam slam` into that folder to write it again");
  }

 private:
  std::string bytes_;
  std::string path_;
  size_t pos_ = 0;
};

void PutPose(Writer* w, const SE3d& T) {
  const Eigen::Quaterniond& q = T.quaternion();
  for (double v : {T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w()})
    w->Put(v);
}

// The file's parts: its header (camera, floor, keyframe count), then per
// keyframe a head (id, time, segment, pose) and a body (features, images).
// The recorder spools bodies as the run goes and writes heads at the end.
void PutHeader(Writer* w, const CameraModel& c, double floor_z, size_t keyframes) {
  w->PutBytes(kMagic, sizeof kMagic);
  w->Put<int32_t>(c.width);
  w->Put<int32_t>(c.height);
  for (double v : {c.fx, c.fy, c.cx, c.cy}) w->Put(v);
  w->Put<int32_t>(static_cast<int32_t>(c.distortion));
  w->Put<uint64_t>(c.coeffs.size());
  for (double v : c.coeffs) w->Put(v);
  w->Put(floor_z);
  w->Put<uint64_t>(keyframes);
}

void PutKeyframeHead(Writer* w, int id, int64_t t_ns, int segment, const SE3d& T_session_camera) {
  w->Put<int32_t>(id);
  w->Put<int64_t>(t_ns);
  w->Put<int32_t>(segment);
  PutPose(w, T_session_camera);
}

void PutKeyframeBody(Writer* w, const SessionKeyframe& k) {
  w->Put<uint64_t>(k.normalized.size());
  for (size_t i = 0; i < k.normalized.size(); ++i) {
    w->PutBytes(k.normalized[i].data(), 2 * sizeof(float));
    w->PutBytes(k.p_camera[i].data(), 3 * sizeof(float));
    w->PutBytes(k.descriptors.ptr<uint8_t>(static_cast<int>(i)), 32);
  }
  w->Put<int32_t>(k.depth.width);
  w->Put<int32_t>(k.depth.height);
  w->PutBytes(k.depth.data.data(), k.depth.data.size() * sizeof(float));
  w->PutBytes(k.rgb.data.data(), k.rgb.data.size());
}

SE3d GetPose(Reader* r) {
  double v[7];
  for (double& x : v) x = r->Get<double>();
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (!(std::abs(q.norm() - 1.0) < 1e-6)) r->Fail("a pose's quaternion is not unit length");
  return SE3d(q, Eigen::Vector3d(v[0], v[1], v[2]));
}

// ---- geometry ----------------------------------------------------------------

// A camera-frame point of a half-resolution depth pixel, or nullopt.
std::optional<Eigen::Vector3d> Backproject(const CameraModel& half, const ImageF32& depth, int x, int y) {
  const float d = depth.at(x, y);
  if (!(d > 0.0f) || !std::isfinite(d)) return std::nullopt;
  const Eigen::Vector3d ray = half.Unproject(Eigen::Vector2d(x, y));
  return ray * (static_cast<double>(d) / ray.z());
}

// The surface normal at a depth pixel from its four neighbours (camera
// frame, facing the camera), or nullopt at holes and depth edges.
std::optional<Eigen::Vector3d> NormalAt(const CameraModel& half, const ImageF32& depth, int x, int y) {
  if (x < 1 || y < 1 || x + 1 >= depth.width || y + 1 >= depth.height) return std::nullopt;
  const auto l = Backproject(half, depth, x - 1, y), r = Backproject(half, depth, x + 1, y);
  const auto u = Backproject(half, depth, x, y - 1), d = Backproject(half, depth, x, y + 1);
  const auto c = Backproject(half, depth, x, y);
  if (!l || !r || !u || !d || !c) return std::nullopt;
  const double z = depth.at(x, y);
  // A depth step of more than 5 % over two pixels is a silhouette, not a surface.
  for (const auto& p : {l, r, u, d})
    if (std::abs(p->z() - z) > 0.05 * z) return std::nullopt;
  Eigen::Vector3d n = (*r - *l).cross(*d - *u);
  if (!(n.norm() > 0.0)) return std::nullopt;
  n.normalize();
  if (n.dot(*c) > 0.0) n = -n;
  return n;
}

struct IcpResult {
  SE3d T_first_second;  // camera frames
  double rms_m = 0.0;
  double overlap = 0.0;
  int inliers = 0;
};

// Point-to-plane ICP with projective association: second's depth points
// moved into first's camera, looked up in first's depth image.
IcpResult DenseIcp(const SessionKeyframe& first, const SessionKeyframe& second, const CameraModel& half,
                   SE3d T_first_second, const MergeOptions& o) {
  std::vector<Eigen::Vector3d> source;
  const int step = std::max(1, second.depth.width / kIcpSamplesPerAxis);
  for (int y = 0; y < second.depth.height; y += step)
    for (int x = 0; x < second.depth.width; x += step)
      if (const auto p = Backproject(half, second.depth, x, y)) source.push_back(*p);
  IcpResult result;
  result.T_first_second = T_first_second;
  if (source.empty()) return result;
  auto associate = [&](const Eigen::Vector3d& p_second, const SE3d& T, double gate, Eigen::Vector3d* q,
                       Eigen::Vector3d* target, Eigen::Vector3d* normal, bool* in_view) {
    *q = T * p_second;
    *in_view = false;
    const std::optional<Eigen::Vector2d> pixel = half.Project(*q);
    if (!pixel) return false;
    const int x = static_cast<int>(std::lround(pixel->x())), y = static_cast<int>(std::lround(pixel->y()));
    if (x < 0 || y < 0 || x >= first.depth.width || y >= first.depth.height) return false;
    const auto t = Backproject(half, first.depth, x, y);
    if (!t) return false;
    *in_view = true;
    const auto n = NormalAt(half, first.depth, x, y);
    if (!n) return false;
    *target = *t;
    *normal = *n;
    return (*q - *t).norm() <= gate;
  };
  for (int iteration = 0; iteration < o.icp_iterations; ++iteration) {
    // The gate shrinks from the start distance to the final one in thirds.
    const int stage = std::min(2, 3 * iteration / std::max(1, o.icp_iterations));
    const double gate =
        std::max(o.icp_final_distance_m, o.icp_start_distance_m / static_cast<double>(1 << stage));
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    int used = 0;
    for (const Eigen::Vector3d& p : source) {
      Eigen::Vector3d q, t, n;
      bool in_view;
      if (!associate(p, T_first_second, gate, &q, &t, &n, &in_view)) continue;
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = n;
      J.tail<3>() = q.cross(n);
      const double r = n.dot(q - t);
      H += J * J.transpose();
      b -= J * r;
      ++used;
    }
    if (used < 6) return result;
    const Eigen::Matrix<double, 6, 1> xi = H.ldlt().solve(b);
    if (!xi.allFinite()) return result;
    const Eigen::Vector3d w = xi.tail<3>();
    const Eigen::Quaterniond dq = w.norm() > 0.0
                                      ? Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()))
                                      : Eigen::Quaterniond::Identity();
    T_first_second = SE3d(dq, xi.head<3>()) * T_first_second;
    if (xi.norm() < 1e-7) break;
  }
  int in_view_count = 0;
  double sum_sq = 0.0;
  for (const Eigen::Vector3d& p : source) {
    Eigen::Vector3d q, t, n;
    bool in_view;
    const bool inlier = associate(p, T_first_second, o.icp_final_distance_m, &q, &t, &n, &in_view);
    in_view_count += in_view;
    if (!inlier) continue;
    const double r = n.dot(q - t);
    sum_sq += r * r;
    ++result.inliers;
  }
  result.T_first_second = T_first_second;
  if (result.inliers > 0) result.rms_m = std::sqrt(sum_sq / result.inliers);
  // Too few of the second's points in the first's view is no overlap at all.
  const double in_view_fraction = static_cast<double>(in_view_count) / static_cast<double>(source.size());
  result.overlap = in_view_fraction < 0.25 ? 0.0 : static_cast<double>(result.inliers) / in_view_count;
  return result;
}

// Verifies one place-recognition candidate: descriptor matches, PnP RANSAC
// on the first's 3D points, the dense check from the PnP pose.
std::optional<InterSessionMatch> Verify(const SessionKeyframe& first, const SessionKeyframe& second,
                                        const CameraModel& camera, const CameraModel& half,
                                        const MergeOptions& o) {
  std::vector<int> first_rows;
  for (size_t i = 0; i < first.p_camera.size(); ++i)
    if (first.p_camera[i].z() > 0.0f) first_rows.push_back(static_cast<int>(i));
  if (static_cast<int>(first_rows.size()) < o.min_pnp_inliers || second.descriptors.rows < o.min_pnp_inliers)
    return std::nullopt;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int j = 0; j < second.descriptors.rows; ++j) {
    int best = 256, second_best = 256, best_row = -1;
    for (int i : first_rows) {
      const int d = slam_internal::HammingDistance(second.descriptors.ptr<uint8_t>(j),
                                                   first.descriptors.ptr<uint8_t>(i));
      if (d < best) {
        second_best = best;
        best = d;
        best_row = i;
      } else if (d < second_best) {
        second_best = d;
      }
    }
    if (best_row < 0 || best > o.max_hamming || best > o.ratio * second_best) continue;
    const Eigen::Vector3f& p = first.p_camera[best_row];
    object.emplace_back(p.x(), p.y(), p.z());
    image.emplace_back(second.normalized[j].x(), second.normalized[j].y());
  }
  if (static_cast<int>(object.size()) < o.min_pnp_inliers) return std::nullopt;
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  cv::theRNG().state = o.seed;
  const bool ok = cv::solvePnPRansac(
      object, image, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false, o.pnp_iterations,
      static_cast<float>(o.pnp_reprojection_px / camera.fx), 0.99, inliers, cv::SOLVEPNP_EPNP);
  if (!ok || static_cast<int>(inliers.size()) < o.min_pnp_inliers) return std::nullopt;
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d R_second_first;
  Eigen::Vector3d t_second_first;
  cv::cv2eigen(R, R_second_first);
  cv::cv2eigen(tvec, t_second_first);
  if (!R_second_first.allFinite() || !t_second_first.allFinite()) return std::nullopt;
  const SE3d T_first_second_pnp = SE3d(R_second_first, t_second_first).Inverse();
  const IcpResult icp = DenseIcp(first, second, half, T_first_second_pnp, o);
  const SE3d correction = T_first_second_pnp.Inverse() * icp.T_first_second;
  if (icp.inliers == 0 || icp.rms_m > o.icp_max_rms_m || icp.overlap < o.icp_min_overlap ||
      correction.translation().norm() > o.icp_max_correction_m ||
      AngleDeg(correction.quaternion(), Eigen::Quaterniond::Identity()) > o.icp_max_correction_deg)
    return std::nullopt;
  InterSessionMatch match;
  match.first_id = first.id;
  match.second_id = second.id;
  match.pnp_inliers = static_cast<int>(inliers.size());
  match.icp_rms_m = icp.rms_m;
  match.icp_overlap = icp.overlap;
  match.T_first_second = first.T_session_camera * icp.T_first_second * second.T_session_camera.Inverse();
  return match;
}

// Whether two matches imply the same session transform, judged where it
// matters: at both matches' second-session keyframes.
bool Agree(const InterSessionMatch& a, const InterSessionMatch& b,
           const std::map<int, SE3d>& T_second_keyframe, const MergeOptions& o) {
  if (AngleDeg(a.T_first_second.quaternion(), b.T_first_second.quaternion()) > o.consistency_deg)
    return false;
  for (int id : {a.second_id, b.second_id}) {
    const Eigen::Vector3d p = T_second_keyframe.at(id).translation();
    if ((a.T_first_second * p - b.T_first_second * p).norm() > o.consistency_m) return false;
  }
  return true;
}

Eigen::Matrix<double, 6, 6> Information(double sigma_m, double sigma_deg) {
  Eigen::Matrix<double, 6, 6> info = Eigen::Matrix<double, 6, 6>::Zero();
  info.diagonal().head<3>().setConstant(1.0 / (sigma_m * sigma_m));
  const double sigma_rad = sigma_deg * kRadPerDeg;
  info.diagonal().tail<3>().setConstant(1.0 / (sigma_rad * sigma_rad));
  return info;
}

// Odometry edges along a session's keyframes (ids offset into the graph).
void AddOdometry(const SessionMap& session, int offset, const MergeOptions& o,
                 std::vector<PoseGraphEdge>* edges) {
  for (size_t k = 1; k < session.keyframes.size(); ++k) {
    const SessionKeyframe& a = session.keyframes[k - 1];
    const SessionKeyframe& b = session.keyframes[k];
    PoseGraphEdge e;
    e.from = offset + a.id;
    e.to = offset + b.id;
    e.T_from_to = a.T_session_camera.Inverse() * b.T_session_camera;
    e.information =
        a.segment == b.segment
            ? Information(o.odometry_sigma_m, o.odometry_sigma_deg)
            : Eigen::Matrix<double, 6, 6>(Eigen::Matrix<double, 6, 6>::Identity() * kSegmentJoinInformation);
    edges->push_back(e);
  }
}

}  // namespace

CameraModel SessionMap::HalfCamera() const {
  CameraModel half = camera;
  half.width = (camera.width + 1) / 2;
  half.height = (camera.height + 1) / 2;
  // Pixel x of the half image is pixel 2x of the full one (centres at integers).
  half.fx = camera.fx / 2.0;
  half.fy = camera.fy / 2.0;
  half.cx = camera.cx / 2.0;
  half.cy = camera.cy / 2.0;
  return half;
}

// The recorder keeps each keyframe's body in a spool file, not in memory (a
// long run records thousands: about 0.55 MB each at 640x480), and an index.
// The spool is unlinked as soon as it is open, so nothing is left behind
// whatever ends the run.
struct SessionRecorder::Impl {
  struct Spooled {
    int64_t offset = 0;
    size_t size = 0;
  };
  CameraModel camera;
  slam_internal::FeatureExtractor extractor;
  std::string spool_path;
  std::FILE* spool = nullptr;
  int64_t spool_end = 0;
  std::map<int64_t, Spooled> recorded;  // by timestamp

  [[noreturn]] void SpoolFailed(int error) const {
    throw InputError(spool_path + ": session map spool: write failed: " +
                     (error != 0 ? std::strerror(error) : "disk full?"));
  }
};

SessionRecorder::SessionRecorder(const CameraModel& camera, const SlamOptions& options,
                                 const std::string& spool_dir)
    : impl_(new Impl{camera, slam_internal::FeatureExtractor(camera, options.features, options.tracking)}) {
  impl_->spool_path = TempPathFor((std::filesystem::path(spool_dir) / "session_map.spool").string());
  impl_->spool = std::fopen(impl_->spool_path.c_str(), "w+b");
  if (impl_->spool == nullptr)
    throw InputError(impl_->spool_path + ": cannot write: " + std::strerror(errno));
  std::remove(impl_->spool_path.c_str());
}

SessionRecorder::~SessionRecorder() {
  if (impl_->spool != nullptr) std::fclose(impl_->spool);
}

void SessionRecorder::AddKeyframeFrame(int64_t t_ns, const ImageRgb8& rgb, const ImageF32& depth_z_m) {
  const slam_internal::Features f = impl_->extractor.Extract(rgb, depth_z_m);
  SessionKeyframe k;
  k.descriptors = f.descriptors;
  for (int i = 0; i < f.size(); ++i) {
    const Eigen::Vector2d& n = f.normalized[i];
    k.normalized.push_back(n.cast<float>());
    const float d = f.depth[i];
    k.p_camera.push_back(
        d > 0.0f ? Eigen::Vector3f(static_cast<float>(n.x()) * d, static_cast<float>(n.y()) * d, d)
                 : Eigen::Vector3f::Zero());
  }
  const int w = (rgb.width + 1) / 2, h = (rgb.height + 1) / 2;
  k.depth = ImageF32(w, h, 1);
  k.rgb = ImageRgb8(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      k.depth.at(x, y) = depth_z_m.at(2 * x, 2 * y);
      for (int c = 0; c < 3; ++c) k.rgb.at(x, y, c) = rgb.at(2 * x, 2 * y, c);
    }
  }
  Writer body;
  PutKeyframeBody(&body, k);
  // Appended at the end (a C stream must seek between a read and a write).
  errno = 0;
  if (fseeko(impl_->spool, impl_->spool_end, SEEK_SET) != 0 ||
      std::fwrite(body.bytes().data(), 1, body.bytes().size(), impl_->spool) != body.bytes().size())
    impl_->SpoolFailed(errno);
  impl_->recorded[t_ns] = {impl_->spool_end, body.bytes().size()};
  impl_->spool_end += static_cast<int64_t>(body.bytes().size());
}

void SessionRecorder::Write(const std::string& path, const std::vector<SlamKeyframe>& keyframes,
                            double floor_z) {
  std::vector<std::pair<const SlamKeyframe*, Impl::Spooled>> kept;
  for (const SlamKeyframe& k : keyframes) {
    const auto it = impl_->recorded.find(k.t_ns);
    if (it != impl_->recorded.end()) kept.emplace_back(&k, it->second);
  }
  std::sort(kept.begin(), kept.end(), [](const auto& a, const auto& b) { return a.first->id < b.first->id; });
  AtomicFileWriter out(path);
  Writer w;
  PutHeader(&w, impl_->camera, floor_z, kept.size());
  out.Write(w.bytes());
  std::string body;
  for (const auto& [k, spooled] : kept) {
    w.Clear();
    PutKeyframeHead(&w, k->id, k->t_ns, k->segment, k->T_world_camera);
    out.Write(w.bytes());
    body.resize(spooled.size);
    errno = 0;
    if (fseeko(impl_->spool, spooled.offset, SEEK_SET) != 0 ||
        std::fread(body.data(), 1, body.size(), impl_->spool) != body.size())
      throw InputError(impl_->spool_path + ": session map spool: read failed: " +
                       (errno != 0 ? std::strerror(errno) : "cut short"));
    out.Write(body);
  }
  out.Commit();
}

void WriteSessionMap(const std::string& path, const SessionMap& map) {
  AtomicFileWriter out(path);
  Writer w;
  PutHeader(&w, map.camera, map.floor_z, map.keyframes.size());
  out.Write(w.bytes());
  for (const SessionKeyframe& k : map.keyframes) {
    w.Clear();
    PutKeyframeHead(&w, k.id, k.t_ns, k.segment, k.T_session_camera);
    PutKeyframeBody(&w, k);
    out.Write(w.bytes());
  }
  out.Commit();
}

SessionMap ReadSessionMap(const std::string& path) {
  Reader r(ReadFileBytes(path), path);
  char magic[sizeof kMagic];
  r.GetBytes(magic, sizeof magic);
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0) r.Fail("wrong magic or version");
  SessionMap map;
  CameraModel& c = map.camera;
  c.width = r.Get<int32_t>();
  c.height = r.Get<int32_t>();
  c.fx = r.Get<double>();
  c.fy = r.Get<double>();
  c.cx = r.Get<double>();
  c.cy = r.Get<double>();
  const int32_t distortion = r.Get<int32_t>();
  if (distortion < 0 || distortion > static_cast<int32_t>(DistortionModel::kEquidistant))
    r.Fail("unknown distortion model");
  c.distortion = static_cast<DistortionModel>(distortion);
  c.coeffs.resize(r.Count(sizeof(double)));
  for (double& v : c.coeffs) v = r.Get<double>();
  std::string why;
  if (!c.IsValid(&why)) r.Fail("camera: " + why);
  map.floor_z = r.Get<double>();
  const CameraModel half = map.HalfCamera();
  map.keyframes.resize(r.Count(1));
  for (SessionKeyframe& k : map.keyframes) {
    k.id = r.Get<int32_t>();
    k.t_ns = r.Get<int64_t>();
    k.segment = r.Get<int32_t>();
    k.T_session_camera = GetPose(&r);
    const size_t n = r.Count(5 * sizeof(float) + 32);
    k.normalized.resize(n);
    k.p_camera.resize(n);
    k.descriptors = cv::Mat(static_cast<int>(n), 32, CV_8U);
    for (size_t i = 0; i < n; ++i) {
      r.GetBytes(k.normalized[i].data(), 2 * sizeof(float));
      r.GetBytes(k.p_camera[i].data(), 3 * sizeof(float));
      r.GetBytes(k.descriptors.ptr<uint8_t>(static_cast<int>(i)), 32);
    }
    const int w = r.Get<int32_t>(), h = r.Get<int32_t>();
    if (w != half.width || h != half.height) r.Fail("a keyframe image is not half the camera's size");
    k.depth = ImageF32(w, h, 1);
    k.rgb = ImageRgb8(w, h, 3);
    r.GetBytes(k.depth.data.data(), k.depth.data.size() * sizeof(float));
    r.GetBytes(k.rgb.data.data(), k.rgb.data.size());
  }
  for (size_t i = 1; i < map.keyframes.size(); ++i)
    if (map.keyframes[i].id <= map.keyframes[i - 1].id) r.Fail("keyframe ids do not increase");
  if (!r.AtEnd()) r.Fail("bytes after the last keyframe");
  return map;
}

bool MergeOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& what) {
    *why = "merge: " + what;
    return false;
  };
  if (!place.IsValid(why) || !graph.IsValid(why)) return false;
  if (candidates_per_query < 1) return fail("candidates_per_query must be >= 1");
  if (!(min_place_score >= 0.0)) return fail("min_place_score must be >= 0");
  if (max_hamming < 1 || max_hamming > 256) return fail("max_hamming must be in [1, 256]");
  if (!(ratio > 0.0 && ratio <= 1.0)) return fail("ratio must be in (0, 1]");
  if (!(pnp_reprojection_px > 0.0) || pnp_iterations < 1 || min_pnp_inliers < 6)
    return fail("PnP: threshold > 0, iterations >= 1 and min_pnp_inliers >= 6");
  if (icp_iterations < 1 || !(icp_final_distance_m > 0.0) ||
      !(icp_start_distance_m >= icp_final_distance_m) || !(icp_max_rms_m > 0.0) ||
      !(icp_min_overlap >= 0.0 && icp_min_overlap <= 1.0) || !(icp_max_correction_m > 0.0) ||
      !(icp_max_correction_deg > 0.0))
    return fail("ICP: iterations >= 1, distances, RMS and corrections > 0, overlap in [0, 1]");
  if (min_consistent_matches < 1 || !(consistency_m > 0.0) || !(consistency_deg > 0.0))
    return fail("consistency: min_consistent_matches >= 1, tolerances > 0");
  if (!(odometry_sigma_m > 0.0) || !(odometry_sigma_deg > 0.0) || !(inter_sigma_m > 0.0) ||
      !(inter_sigma_deg > 0.0))
    return fail("pose graph sigmas must be > 0");
  return true;
}

MergeResult MergeSessions(const SessionMap& first, const SessionMap& second, const MergeOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  MergeResult result;
  if (first.keyframes.empty() || second.keyframes.empty()) {
    result.reason = "a session has no keyframes";
    return result;
  }
  const CameraModel half = first.HalfCamera();
  // The first session's keyframes by index (the database wants increasing ids).
  PlaceDatabase database(o.place);
  for (size_t i = 0; i < first.keyframes.size(); ++i)
    if (first.keyframes[i].descriptors.rows > 0)
      database.Add(static_cast<int>(i), first.keyframes[i].descriptors);
  std::map<int, SE3d> T_second_keyframe;
  for (const SessionKeyframe& k : second.keyframes) T_second_keyframe[k.id] = k.T_session_camera;

  std::vector<InterSessionMatch> verified;
  for (const SessionKeyframe& query : second.keyframes) {
    if (query.descriptors.rows == 0) continue;
    ++result.queries;
    for (const PlaceCandidate& c : database.Query(query.descriptors, -1, o.candidates_per_query)) {
      if (c.score < o.min_place_score) continue;
      ++result.candidates;
      std::optional<InterSessionMatch> match =
          Verify(first.keyframes[c.keyframe_id], query, first.camera, half, o);
      if (!match) continue;
      match->place_score = c.score;
      verified.push_back(*match);
    }
  }
  result.verified = static_cast<int>(verified.size());

  // The largest group of agreeing matches, and the largest rival to it.
  std::vector<int> best_group;
  for (size_t a = 0; a < verified.size(); ++a) {
    std::vector<int> group;
    for (size_t b = 0; b < verified.size(); ++b)
      if (Agree(verified[a], verified[b], T_second_keyframe, o)) group.push_back(static_cast<int>(b));
    if (group.size() > best_group.size()) best_group = group;
  }
  const std::set<int> in_best(best_group.begin(), best_group.end());
  size_t rival = 0;
  for (size_t a = 0; a < verified.size(); ++a) {
    if (in_best.count(static_cast<int>(a))) continue;
    size_t group = 0;
    for (size_t b = 0; b < verified.size(); ++b)
      group += !in_best.count(static_cast<int>(b)) && Agree(verified[a], verified[b], T_second_keyframe, o);
    rival = std::max(rival, group);
  }
  std::set<int> second_ids;
  for (int i : best_group) second_ids.insert(verified[i].second_id);
  if (static_cast<int>(best_group.size()) < o.min_consistent_matches || second_ids.size() < 2) {
    result.reason = std::to_string(verified.size()) +
                    " verified place match(es), the largest consistent group " +
                    std::to_string(best_group.size()) + " (needs " +
                    std::to_string(o.min_consistent_matches) + " over 2 or more keyframes)";
    return result;
  }
  if (2 * rival >= best_group.size()) {
    result.reason = "ambiguous: a rival group of " + std::to_string(rival) + " matches against " +
                    std::to_string(best_group.size()) + " (a repeated place?)";
    return result;
  }
  for (int i : best_group) result.consistent.push_back(verified[i]);

  // One graph: the first session's keyframes at their own poses (its first
  // keyframe fixed), the second's moved by the best-supported match.
  const InterSessionMatch& seed = *std::max_element(
      result.consistent.begin(), result.consistent.end(),
      [](const InterSessionMatch& a, const InterSessionMatch& b) { return a.icp_overlap < b.icp_overlap; });
  int offset = 0;
  for (const SessionKeyframe& k : first.keyframes) offset = std::max(offset, k.id + 1);
  std::map<int, SE3d> T_first_node;
  for (const SessionKeyframe& k : first.keyframes) T_first_node[k.id] = k.T_session_camera;
  for (const SessionKeyframe& k : second.keyframes)
    T_first_node[offset + k.id] = seed.T_first_second * k.T_session_camera;
  std::vector<PoseGraphEdge> edges;
  AddOdometry(first, 0, o, &edges);
  AddOdometry(second, offset, o, &edges);
  std::map<int, SE3d> T_first_keyframe_local;
  for (const SessionKeyframe& k : first.keyframes) T_first_keyframe_local[k.id] = k.T_session_camera;
  for (const InterSessionMatch& m : result.consistent) {
    PoseGraphEdge e;
    e.from = m.first_id;
    e.to = offset + m.second_id;
    // The match's camera-to-camera pose: T_first_kf^-1 * T_first_second * T_second_kf.
    e.T_from_to = T_first_keyframe_local.at(m.first_id).Inverse() * m.T_first_second *
                  T_second_keyframe.at(m.second_id);
    e.information = Information(o.inter_sigma_m, o.inter_sigma_deg);
    e.is_loop = true;
    edges.push_back(e);
  }
  const PoseGraphSummary summary =
      OptimizePoseGraph(edges, {first.keyframes.front().id}, o.graph, &T_first_node);
  if (!summary.success) {
    result.consistent.clear();
    result.reason = "the merged pose graph did not converge: " + summary.message;
    return result;
  }
  for (const SessionKeyframe& k : first.keyframes)
    result.T_first_keyframe_first[k.id] = T_first_node.at(k.id);
  // The session transform: the rotation that moves the second's keyframes
  // best (mean of their rotation corrections), then the mean translation.
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  const Eigen::Quaterniond q_ref = seed.T_first_second.quaternion();
  for (const SessionKeyframe& k : second.keyframes) {
    const SE3d& T = T_first_node.at(offset + k.id);
    result.T_first_keyframe_second[k.id] = T;
    Eigen::Quaterniond q = T.quaternion() * k.T_session_camera.quaternion().inverse();
    if (q.dot(q_ref) < 0.0) q.coeffs() = -q.coeffs();
    q_sum += q.coeffs();
  }
  const Eigen::Quaterniond q_mean(Eigen::Vector4d(q_sum.normalized()));
  Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
  for (const SessionKeyframe& k : second.keyframes)
    t_sum += T_first_node.at(offset + k.id).translation() - q_mean * k.T_session_camera.translation();
  result.T_first_second = SE3d(q_mean, t_sum / static_cast<double>(second.keyframes.size()));
  result.merged = true;
  return result;
}

std::vector<StampedPose> MoveTrajectory(const std::vector<StampedPose>& trajectory, const SessionMap& session,
                                        const std::map<int, SE3d>& T_merged_keyframe) {
  std::vector<std::pair<int64_t, SE3d>> corrections;  // by keyframe time: T_merged_session
  for (const SessionKeyframe& k : session.keyframes) {
    const auto it = T_merged_keyframe.find(k.id);
    if (it != T_merged_keyframe.end())
      corrections.emplace_back(k.t_ns, it->second * k.T_session_camera.Inverse());
  }
  std::sort(corrections.begin(), corrections.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<StampedPose> moved;
  if (corrections.empty()) return moved;
  moved.reserve(trajectory.size());
  for (const StampedPose& pose : trajectory) {
    auto it = std::lower_bound(corrections.begin(), corrections.end(), pose.t_ns,
                               [](const auto& c, int64_t t) { return c.first < t; });
    if (it == corrections.end() ||
        (it != corrections.begin() && pose.t_ns - (it - 1)->first < it->first - pose.t_ns))
      --it;
    moved.push_back({pose.t_ns, it->second * pose.T_world_camera});
  }
  return moved;
}

MergedMap BuildMergedMap(const SessionMap& first, const SessionMap& second, const MergeResult& merge,
                         const DenseMapOptions& map_options) {
  DenseMapOptions options = map_options;
  // The keyframe images are already every second pixel.
  options.pixel_stride = std::max(1, map_options.pixel_stride / 2);
  DenseMap dense(options);
  std::map<int, SE3d> T_first_node;
  int offset = 0;
  for (const SessionKeyframe& k : first.keyframes) offset = std::max(offset, k.id + 1);
  const CameraModel half_first = first.HalfCamera(), half_second = second.HalfCamera();
  for (const SessionKeyframe& k : first.keyframes) {
    const auto it = merge.T_first_keyframe_first.find(k.id);
    dense.AddKeyframe(k.id, k.depth, k.rgb, half_first);
    T_first_node[k.id] = it != merge.T_first_keyframe_first.end() ? it->second : k.T_session_camera;
  }
  for (const SessionKeyframe& k : second.keyframes) {
    const auto it = merge.T_first_keyframe_second.find(k.id);
    if (it == merge.T_first_keyframe_second.end()) continue;
    dense.AddKeyframe(offset + k.id, k.depth, k.rgb, half_second);
    T_first_node[offset + k.id] = it->second;
  }
  MergedMap out;
  out.cloud = dense.BuildCloud(T_first_node);
  out.grid = dense.BuildGrid(T_first_node, first.floor_z);
  return out;
}

}  // namespace simslam
