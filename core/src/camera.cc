// Pinhole camera with OpenCV radtan / fisheye distortion: validation,
// projection, iterative unprojection and per-pixel ray tables (see camera.h).
#include "simslam/core/camera.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// Newton on the distortion polynomials converges quadratically from the
// distorted point; a few iterations reach round-off, the cap only guards
// against a model that IsValid would reject.
constexpr int kMaxNewtonIterations = 30;
constexpr double kNewtonStepTol = 1e-15;
// Below this normalised radius theta_d / r and tan(theta) / theta equal 1 to
// double precision (the first correction is ~r^2).
constexpr double kTinyRadius = 1e-8;
// The radial map's slope is sampled at this many radii when a cheap bound
// cannot prove it positive: missing a dip between samples takes a near-double
// root, where the fold is marginal.
constexpr int kFoldSamples = 64;
// IsValid's round trip at the image border; converged Newton gives ~1e-12.
constexpr double kValidRoundTripTolPx = 1e-6;

// Coefficients a_i of the radial factor 1 + a_1 s + a_2 s^2 + a_3 s^3 + a_4 s^4,
// with s = r^2 (radtan) or theta^2 (equidistant).
using RadialTerms = std::array<double, 4>;

RadialTerms RadialTermsOf(const CameraModel& camera) {
  const std::vector<double>& k = camera.coeffs;
  switch (camera.distortion) {
    case DistortionModel::kRadTan:
      SIMSLAM_CHECK(k.size() == 4 || k.size() == 5);
      return {k[0], k[1], k.size() == 5 ? k[4] : 0.0, 0.0};
    case DistortionModel::kEquidistant:
      SIMSLAM_CHECK(k.size() == 4);
      return {k[0], k[1], k[2], k[3]};
    case DistortionModel::kNone:
      break;
  }
  return {0.0, 0.0, 0.0, 0.0};
}

double RadialFactor(const RadialTerms& a, double s) {
  return 1.0 + s * (a[0] + s * (a[1] + s * (a[2] + s * a[3])));
}

// d(rho * factor(rho^2)) / d(rho), as a function of s = rho^2.
double RadialMapSlope(const RadialTerms& a, double s) {
  return 1.0 + s * (3.0 * a[0] + s * (5.0 * a[1] + s * (7.0 * a[2] + s * 9.0 * a[3])));
}

// True when rho -> rho * factor(rho^2) increases on [0, sqrt(s_max)]. Beyond
// its first fold a fitted polynomial maps far-off points back into the image,
// so such points must not project.
bool RadialMapIncreasingUpTo(const RadialTerms& a, double s_max) {
  // Only the negative terms can pull the slope down, and they grow with s;
  // a[i] is a_(i+1), whose slope coefficient is 2 (i + 1) + 1.
  double lower_bound = 1.0;
  double s_power = 1.0;
  for (size_t i = 0; i < a.size(); ++i) {
    s_power *= s_max;
    if (a[i] < 0.0) lower_bound += (2.0 * static_cast<double>(i) + 3.0) * a[i] * s_power;
  }
  if (lower_bound > 0.0) return true;
  for (int j = 1; j <= kFoldSamples; ++j) {
    if (RadialMapSlope(a, s_max * j / kFoldSamples) <= 0.0) return false;
  }
  return true;
}

// OpenCV plumb-bob; the Jacobian (optional) drives Undistort's Newton steps.
Eigen::Vector2d DistortRadTan(const std::vector<double>& k, const RadialTerms& a, const Eigen::Vector2d& p,
                              Eigen::Matrix2d* jacobian) {
  const double x = p.x();
  const double y = p.y();
  const double p1 = k[2];
  const double p2 = k[3];
  const double r2 = x * x + y * y;
  const double radial = RadialFactor(a, r2);
  const Eigen::Vector2d distorted(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                                  y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (jacobian != nullptr) {
    const double d_radial_d_r2 = a[0] + r2 * (2.0 * a[1] + r2 * 3.0 * a[2]);
    const double off_diagonal = 2.0 * x * y * d_radial_d_r2 + 2.0 * p1 * x + 2.0 * p2 * y;
    *jacobian << radial + 2.0 * x * x * d_radial_d_r2 + 2.0 * p1 * y + 6.0 * p2 * x, off_diagonal,
        off_diagonal, radial + 2.0 * y * y * d_radial_d_r2 + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return distorted;
}

// theta with theta * factor(theta^2) = theta_d, by Newton from theta_d.
double SolveEquidistantTheta(const RadialTerms& a, double theta_d) {
  double theta = theta_d;
  for (int i = 0; i < kMaxNewtonIterations; ++i) {
    const double s = theta * theta;
    const double step = (theta * RadialFactor(a, s) - theta_d) / RadialMapSlope(a, s);
    theta -= step;
    if (std::abs(step) < kNewtonStepTol) break;
  }
  return theta;
}

// Fisheye projection of any direction, theta up to pi; Project adds the
// front-hemisphere guard, IsValid checks wide lenses without it.
std::optional<Eigen::Vector2d> ProjectEquidistant(const CameraModel& camera,
                                                  const Eigen::Vector3d& p_camera) {
  const RadialTerms a = RadialTermsOf(camera);
  const double rho = p_camera.head<2>().norm();
  const double theta = std::atan2(rho, p_camera.z());
  if (!RadialMapIncreasingUpTo(a, theta * theta)) return std::nullopt;
  const Eigen::Vector2d distorted =
      theta < kTinyRadius
          ? Eigen::Vector2d(p_camera.head<2>() / p_camera.z())
          : Eigen::Vector2d(p_camera.head<2>() * (theta * RadialFactor(a, theta * theta) / rho));
  return Eigen::Vector2d(camera.fx * distorted.x() + camera.cx, camera.fy * distorted.y() + camera.cy);
}

std::string Number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", value);
  return buffer;
}

bool Fail(std::string* why, const std::string& reason) {
  if (why != nullptr) *why = reason;
  return false;
}

}  // namespace

const char* DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kRadTan:
      return "radtan";
    case DistortionModel::kEquidistant:
      return "equidistant";
  }
  return "unknown";
}

std::optional<DistortionModel> ParseDistortionModel(const std::string& name) {
  for (DistortionModel model :
       {DistortionModel::kNone, DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    if (name == DistortionModelName(model)) return model;
  }
  return std::nullopt;
}

bool CameraModel::IsValid(std::string* why) const {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width <= 0 || height <= 0) return Fail(why, "image size must be positive, got " + size);
  if (width > kMaxCameraSide || height > kMaxCameraSide || int64_t{width} * height > kMaxCameraPixels) {
    return Fail(why, "image size " + size + " is outside the supported range: width and height in [1, " +
                         std::to_string(kMaxCameraSide) + "], at most " + std::to_string(kMaxCameraPixels) +
                         " pixels (4096x4096)");
  }
  if (!(std::isfinite(fx) && fx > 0.0)) {
    return Fail(why, "fx must be a positive finite number, got " + Number(fx));
  }
  if (!(std::isfinite(fy) && fy > 0.0)) {
    return Fail(why, "fy must be a positive finite number, got " + Number(fy));
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    return Fail(why, "principal point must be finite, got (" + Number(cx) + ", " + Number(cy) + ")");
  }
  const std::string model = DistortionModelName(distortion);
  if (!std::all_of(coeffs.begin(), coeffs.end(), [](double k) { return std::isfinite(k); })) {
    return Fail(why, model + " distortion coefficients must be finite");
  }
  const std::string count = std::to_string(coeffs.size());
  switch (distortion) {
    case DistortionModel::kNone:
      // Calibration files often carry explicit zeros for an ideal camera.
      if (!std::all_of(coeffs.begin(), coeffs.end(), [](double k) { return k == 0.0; })) {
        return Fail(why, "distortion 'none' takes no non-zero coefficients");
      }
      return true;
    case DistortionModel::kRadTan:
      if (coeffs.size() != 4 && coeffs.size() != 5) {
        return Fail(why, "radtan distortion takes 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " + count);
      }
      break;
    case DistortionModel::kEquidistant:
      if (coeffs.size() != 4) {
        return Fail(why, "equidistant distortion takes 4 coefficients (k1..k4), got " + count);
      }
      break;
  }
  // Every pixel must unproject to a ray that projects back onto it. Radial
  // distortion is largest at the border, so if the map has not folded by
  // the border points it has not folded inside either.
  const double right = width - 0.5;
  const double bottom = height - 0.5;
  const double mid_x = 0.5 * (width - 1);
  const double mid_y = 0.5 * (height - 1);
  const std::array<Eigen::Vector2d, 8> border = {
      Eigen::Vector2d(-0.5, -0.5),    Eigen::Vector2d(right, -0.5), Eigen::Vector2d(-0.5, bottom),
      Eigen::Vector2d(right, bottom), Eigen::Vector2d(mid_x, -0.5), Eigen::Vector2d(mid_x, bottom),
      Eigen::Vector2d(-0.5, mid_y),   Eigen::Vector2d(right, mid_y)};
  for (const Eigen::Vector2d& pixel : border) {
    const Eigen::Vector3d ray = Unproject(pixel);
    const std::optional<Eigen::Vector2d> back =
        distortion == DistortionModel::kEquidistant ? ProjectEquidistant(*this, ray) : Project(ray);
    if (!back || !((*back - pixel).norm() < kValidRoundTripTolPx)) {
      return Fail(why, model + " distortion folds over or cannot be inverted at pixel (" + Number(pixel.x()) +
                           ", " + Number(pixel.y()) + ")");
    }
  }
  return true;
}

CameraModel CameraModel::FromHfov(int width, int height, double hfov_rad) {
  // An out-of-range field of view yields a non-positive or infinite focal
  // length, which IsValid reports.
  CameraModel camera;
  camera.width = width;
  camera.height = height;
  camera.fx = 0.5 * width / std::tan(0.5 * hfov_rad);
  camera.fy = camera.fx;
  camera.cx = 0.5 * (width - 1);
  camera.cy = 0.5 * (height - 1);
  return camera;
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& xy) const {
  switch (distortion) {
    case DistortionModel::kNone:
      return xy;
    case DistortionModel::kRadTan:
      return DistortRadTan(coeffs, RadialTermsOf(*this), xy, nullptr);
    case DistortionModel::kEquidistant: {
      const double r = xy.norm();
      if (r < kTinyRadius) return xy;
      const double theta = std::atan(r);
      return xy * (theta * RadialFactor(RadialTermsOf(*this), theta * theta) / r);
    }
  }
  return xy;
}

Eigen::Vector2d CameraModel::Undistort(const Eigen::Vector2d& xy_distorted) const {
  switch (distortion) {
    case DistortionModel::kNone:
      return xy_distorted;
    case DistortionModel::kRadTan: {
      const RadialTerms a = RadialTermsOf(*this);
      Eigen::Vector2d xy = xy_distorted;
      Eigen::Matrix2d jacobian;
      for (int i = 0; i < kMaxNewtonIterations; ++i) {
        const Eigen::Vector2d residual = DistortRadTan(coeffs, a, xy, &jacobian) - xy_distorted;
        const Eigen::Vector2d step = jacobian.inverse() * residual;
        xy -= step;
        if (step.norm() < kNewtonStepTol) break;
      }
      return xy;
    }
    case DistortionModel::kEquidistant: {
      const double theta_d = xy_distorted.norm();
      if (theta_d < kTinyRadius) return xy_distorted;
      const double theta = SolveEquidistantTheta(RadialTermsOf(*this), theta_d);
      return xy_distorted * (std::tan(theta) / theta_d);
    }
  }
  return xy_distorted;
}

std::optional<Eigen::Vector2d> CameraModel::Project(const Eigen::Vector3d& p_camera) const {
  // z <= 0 is theta >= pi/2 for the fisheye as well.
  if (!(p_camera.z() > 0.0)) return std::nullopt;
  if (distortion == DistortionModel::kEquidistant) return ProjectEquidistant(*this, p_camera);
  const Eigen::Vector2d xy = p_camera.head<2>() / p_camera.z();
  if (distortion == DistortionModel::kRadTan &&
      !RadialMapIncreasingUpTo(RadialTermsOf(*this), xy.squaredNorm())) {
    return std::nullopt;
  }
  const Eigen::Vector2d distorted = Distort(xy);
  return Eigen::Vector2d(fx * distorted.x() + cx, fy * distorted.y() + cy);
}

Eigen::Vector3d CameraModel::Unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - cx) / fx, (pixel.y() - cy) / fy);
  if (distortion != DistortionModel::kEquidistant) {
    const Eigen::Vector2d xy = Undistort(distorted);
    return Eigen::Vector3d(xy.x(), xy.y(), 1.0);
  }
  // Through theta rather than Undistort's tan(theta), which diverges at 90 deg.
  const double theta_d = distorted.norm();
  if (theta_d < kTinyRadius) return Eigen::Vector3d(distorted.x(), distorted.y(), 1.0).normalized();
  const double theta = SolveEquidistantTheta(RadialTermsOf(*this), theta_d);
  const Eigen::Vector2d xy = distorted * (std::sin(theta) / theta_d);
  return Eigen::Vector3d(xy.x(), xy.y(), std::cos(theta));
}

RayTable RayTable::Build(const CameraModel& camera) {
  SIMSLAM_CHECK(camera.IsValid(nullptr));
  RayTable table;
  table.width = camera.width;
  table.height = camera.height;
  const size_t count = static_cast<size_t>(camera.width) * static_cast<size_t>(camera.height);
  table.directions.resize(count);
  table.z_over_range.resize(count);
  // Each pixel is computed alone, so the result does not depend on threads.
  tbb::parallel_for(tbb::blocked_range<int>(0, camera.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const size_t i = static_cast<size_t>(y) * camera.width + x;
        table.directions[i] = camera.Unproject(Eigen::Vector2d(x, y)).normalized().cast<float>();
        table.z_over_range[i] = table.directions[i].z();
      }
    }
  });
  return table;
}

}  // namespace simslam
