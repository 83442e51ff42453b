#include "twintex/scene/camera.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace twintex {
namespace {

struct ModelInfo {
  CameraModelId id;
  std::string_view name;
  int num_params;
  std::string_view param_names;
  int num_focal;  // 1: f, 2: fx fy
  bool fisheye;   // equidistant mapping before the distortion polynomial
};

constexpr std::array<ModelInfo, kNumCameraModels> kModels = {{
    {CameraModelId::kSimplePinhole, "SIMPLE_PINHOLE", 3, "f, cx, cy", 1, false},
    {CameraModelId::kPinhole, "PINHOLE", 4, "fx, fy, cx, cy", 2, false},
    {CameraModelId::kSimpleRadial, "SIMPLE_RADIAL", 4, "f, cx, cy, k", 1, false},
    {CameraModelId::kRadial, "RADIAL", 5, "f, cx, cy, k1, k2", 1, false},
    {CameraModelId::kOpenCV, "OPENCV", 8, "fx, fy, cx, cy, k1, k2, p1, p2", 2, false},
    {CameraModelId::kOpenCVFisheye, "OPENCV_FISHEYE", 8, "fx, fy, cx, cy, k1, k2, k3, k4", 2, true},
    {CameraModelId::kFullOpenCV, "FULL_OPENCV", 12,
     "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6", 2, false},
    {CameraModelId::kFOV, "FOV", 5, "fx, fy, cx, cy, omega", 2, false},
    {CameraModelId::kSimpleRadialFisheye, "SIMPLE_RADIAL_FISHEYE", 4, "f, cx, cy, k", 1, true},
    {CameraModelId::kRadialFisheye, "RADIAL_FISHEYE", 5, "f, cx, cy, k1, k2", 1, true},
    {CameraModelId::kThinPrismFisheye, "THIN_PRISM_FISHEYE", 12,
     "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1", 2, true},
}};

const ModelInfo& Info(CameraModelId id) { return kModels[static_cast<int>(id)]; }

// Equidistant fisheye mapping: normalized pinhole coordinates to (theta * direction).
Eigen::Vector2d FisheyeFromNormal(const Eigen::Vector2d& p) {
  const double r = p.norm();
  if (r <= std::numeric_limits<double>::epsilon()) return p;
  return p * (std::atan(r) / r);
}
Eigen::Vector2d NormalFromFisheye(const Eigen::Vector2d& q) {
  const double theta = q.norm();
  if (theta <= std::numeric_limits<double>::epsilon()) return q;
  return q * (std::tan(theta) / theta);
}

// FOV model (Devernay and Faugeras 2001): distorted coordinates, not a displacement.
double FovFactor(double omega, double r2, bool inverse) {
  const double kEps = 1e-4;
  const double omega2 = omega * omega;
  if (omega2 < kEps) return omega2 * r2 / 3.0 - omega2 / 12.0 + 1.0;
  if (r2 < kEps) {
    const double th = std::tan(omega / 2.0);
    return inverse ? omega * (omega2 * r2 + 3.0) / (6.0 * th)
                   : -2.0 * th * (4.0 * r2 * th * th - 3.0) / (3.0 * omega);
  }
  const double r = std::sqrt(r2);
  return inverse ? std::tan(r * omega) / (r * 2.0 * std::tan(omega / 2.0))
                 : std::atan(r * 2.0 * std::tan(omega / 2.0)) / (r * omega);
}

// Displacement added by the distortion polynomial at point p (model-specific coordinates).
Eigen::Vector2d Displacement(CameraModelId id, const double* k, const Eigen::Vector2d& p) {
  const double u = p.x(), v = p.y();
  const double u2 = u * u, v2 = v * v, uv = u * v, r2 = u2 + v2;
  switch (id) {
    case CameraModelId::kSimpleRadial:
    case CameraModelId::kSimpleRadialFisheye:
      return p * (k[0] * r2);
    case CameraModelId::kRadial:
    case CameraModelId::kRadialFisheye:
      return p * (k[0] * r2 + k[1] * r2 * r2);
    case CameraModelId::kOpenCV: {
      const double radial = k[0] * r2 + k[1] * r2 * r2;
      return {u * radial + 2 * k[2] * uv + k[3] * (r2 + 2 * u2),
              v * radial + 2 * k[3] * uv + k[2] * (r2 + 2 * v2)};
    }
    case CameraModelId::kOpenCVFisheye: {
      const double r4 = r2 * r2;
      return p * (k[0] * r2 + k[1] * r4 + k[2] * r4 * r2 + k[3] * r4 * r4);
    }
    case CameraModelId::kFullOpenCV: {
      const double r4 = r2 * r2, r6 = r4 * r2;
      const double radial =
          (1 + k[0] * r2 + k[1] * r4 + k[4] * r6) / (1 + k[5] * r2 + k[6] * r4 + k[7] * r6);
      return {u * radial + 2 * k[2] * uv + k[3] * (r2 + 2 * u2) - u,
              v * radial + 2 * k[3] * uv + k[2] * (r2 + 2 * v2) - v};
    }
    case CameraModelId::kThinPrismFisheye: {
      const double r4 = r2 * r2, r6 = r4 * r2, r8 = r4 * r4;
      const double radial = k[0] * r2 + k[1] * r4 + k[4] * r6 + k[5] * r8;
      return {u * radial + 2 * k[2] * uv + k[3] * (r2 + 2 * u2) + k[6] * r2,
              v * radial + 2 * k[3] * uv + k[2] * (r2 + 2 * v2) + k[7] * r2};
    }
    default:
      return Eigen::Vector2d::Zero();
  }
}

}  // namespace

std::string_view CameraModelName(CameraModelId id) { return Info(id).name; }
std::string_view CameraModelParamNames(CameraModelId id) { return Info(id).param_names; }
int CameraModelNumParams(CameraModelId id) { return Info(id).num_params; }

std::optional<CameraModelId> CameraModelFromName(std::string_view name) {
  for (const auto& m : kModels)
    if (m.name == name) return m.id;
  return std::nullopt;
}
std::optional<CameraModelId> CameraModelFromInt(int id) {
  if (id < 0 || id >= kNumCameraModels) return std::nullopt;
  return static_cast<CameraModelId>(id);
}

Camera Camera::Pinhole(int width, int height, double fx, double fy, double cx, double cy) {
  return Camera{CameraModelId::kPinhole, width, height, {fx, fy, cx, cy}};
}

double Camera::FocalX() const { return params[0]; }
double Camera::FocalY() const { return Info(model).num_focal == 1 ? params[0] : params[1]; }
double Camera::PrincipalX() const { return params[Info(model).num_focal]; }
double Camera::PrincipalY() const { return params[Info(model).num_focal + 1]; }

bool Camera::IsPinhole() const {
  if (Info(model).fisheye) return false;
  const int first = Info(model).num_focal + 2;
  for (size_t i = first; i < params.size(); ++i)
    if (params[i] != 0.0) return false;
  return true;  // FOV with omega == 0 is the identity as well
}

Eigen::Matrix3d Camera::CalibrationMatrix() const {
  Eigen::Matrix3d K;
  K << FocalX(), 0, PrincipalX(), 0, FocalY(), PrincipalY(), 0, 0, 1;
  return K;
}

Camera Camera::UndistortedPinhole() const {
  return Pinhole(width, height, FocalX(), FocalY(), PrincipalX(), PrincipalY());
}

Eigen::Vector2d Camera::ImgFromCam(const Eigen::Vector2d& normalized) const {
  const ModelInfo& info = Info(model);
  const double* k = params.data() + info.num_focal + 2;
  Eigen::Vector2d d;
  if (model == CameraModelId::kFOV) {
    d = normalized * FovFactor(k[0], normalized.squaredNorm(), /*inverse=*/false);
  } else {
    const Eigen::Vector2d p = info.fisheye ? FisheyeFromNormal(normalized) : normalized;
    d = p + Displacement(model, k, p);
  }
  return {FocalX() * d.x() + PrincipalX(), FocalY() * d.y() + PrincipalY()};
}

bool Camera::CamFromImg(const Eigen::Vector2d& pixel, Eigen::Vector2d* normalized) const {
  const ModelInfo& info = Info(model);
  const double* k = params.data() + info.num_focal + 2;
  const Eigen::Vector2d d((pixel.x() - PrincipalX()) / FocalX(),
                          (pixel.y() - PrincipalY()) / FocalY());
  if (model == CameraModelId::kFOV) {
    *normalized = d * FovFactor(k[0], d.squaredNorm(), /*inverse=*/true);
    return true;
  }
  // Newton iterations on p + Displacement(p) = d, numeric Jacobian.
  Eigen::Vector2d p = d;
  bool converged = IsPinhole() && !info.fisheye;
  for (int it = 0; it < 100 && !converged; ++it) {
    const Eigen::Vector2d f = p + Displacement(model, k, p) - d;
    const double h = 1e-7 * std::max(1.0, p.norm());
    Eigen::Matrix2d J;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d q = p;
      q[c] += h;
      const Eigen::Vector2d fq = q + Displacement(model, k, q) - d;
      J.col(c) = (fq - f) / h;
    }
    const Eigen::Vector2d step = J.fullPivLu().solve(f);
    if (!step.allFinite()) return false;
    p -= step;
    converged = step.squaredNorm() < 1e-28 * std::max(1.0, p.squaredNorm()) || f.norm() < 1e-15;
  }
  if (!p.allFinite()) return false;
  // Fisheye pixels beyond 90 degrees from the axis have no pinhole (x/z, y/z) coordinates.
  if (info.fisheye && p.norm() >= M_PI / 2) return false;
  *normalized = info.fisheye ? NormalFromFisheye(p) : p;
  return converged;
}

std::string Camera::Check() const {
  const ModelInfo& info = Info(model);
  if (static_cast<int>(params.size()) != info.num_params)
    return fmt::format("camera model {} needs {} parameters ({}), got {}", info.name,
                       info.num_params, info.param_names, params.size());
  for (double p : params)
    if (!std::isfinite(p)) return fmt::format("camera parameter is {} (not finite)", p);
  if (width <= 0 || height <= 0) return fmt::format("invalid image size {}x{}", width, height);
  if (!(FocalX() > 0) || !(FocalY() > 0))
    return fmt::format("focal length must be positive, got {} {}", FocalX(), FocalY());
  return {};
}

std::optional<Eigen::Vector2d> View::Project(const Camera& camera, const Eigen::Vector3d& X) const {
  const Eigen::Vector3d x = CamFromWorld(X);
  if (!(x.z() > std::numeric_limits<double>::epsilon())) return std::nullopt;
  return camera.ImgFromCam(x.head<2>() / x.z());
}

}  // namespace twintex
