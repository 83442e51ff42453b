#include "twintex/io/camera_files_io.h"

#include <fmt/format.h>
#include <fmt/os.h>

#include <Eigen/Dense>
#include <cmath>

#include "twintex/io/file_util.h"
#include "twintex/io/image_io.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

// Non-empty lines split into numbers; InputError naming the line on anything non-numeric or
// non-finite.
std::vector<std::vector<double>> NumberLines(const fs::path& path) {
  const std::string data = ReadFileBytes(path);
  std::vector<std::vector<double>> lines;
  size_t pos = 0, number = 0;
  while (pos < data.size()) {
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) eol = data.size();
    const auto tok = SplitWhitespace(std::string_view(data).substr(pos, eol - pos));
    pos = eol + 1;
    ++number;
    if (tok.empty()) continue;
    std::vector<double> values;
    for (auto t : tok) {
      double v;
      if (!ParseDouble(t, &v))
        throw InputError(path, fmt::format("line {}: '{}' is not a number", number, t));
      if (!std::isfinite(v))
        throw InputError(path, fmt::format("line {}: value {} is not finite", number, t));
      values.push_back(v);
    }
    lines.push_back(std::move(values));
  }
  return lines;
}

void CheckRotation(const Eigen::Matrix3d& R, const fs::path& path) {
  const double err = (R * R.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (err > 1e-3 || R.determinant() < 0)
    throw InputError(path,
                     fmt::format("rotation is not orthonormal with det +1 (|RR^T-I| = {:.3g}, "
                                 "det = {:.3g})",
                                 err, R.determinant()));
}

}  // namespace

CamFile ReadCamFile(const fs::path& path) {
  const auto lines = NumberLines(path);
  if (lines.size() != 2)
    throw InputError(
        path, fmt::format(".cam needs 2 lines (extrinsics, intrinsics), found {}", lines.size()));
  if (lines[0].size() != 12)
    throw InputError(path, fmt::format("line 1 needs 12 numbers (tx ty tz and 9 rotation values), "
                                       "found {}",
                                       lines[0].size()));
  if (lines[1].size() != 6)
    throw InputError(path, fmt::format("line 2 needs 6 numbers (f d0 d1 paspect ppx ppy), found {}",
                                       lines[1].size()));
  CamFile cam;
  cam.t = Eigen::Vector3d(lines[0][0], lines[0][1], lines[0][2]);
  for (int i = 0; i < 9; ++i) cam.R(i / 3, i % 3) = lines[0][3 + i];
  CheckRotation(cam.R, path);
  cam.focal = lines[1][0];
  cam.d0 = lines[1][1];
  cam.d1 = lines[1][2];
  cam.pixel_aspect = lines[1][3];
  cam.ppx = lines[1][4];
  cam.ppy = lines[1][5];
  if (!(cam.focal > 0))
    throw InputError(path, fmt::format("focal length {} must be positive", cam.focal));
  if (!(cam.pixel_aspect > 0))
    throw InputError(path, fmt::format("pixel aspect {} must be positive", cam.pixel_aspect));
  return cam;
}

Camera CameraFromCamFile(const CamFile& cam, int width, int height, const fs::path& path) {
  const double fx = cam.focal * std::max(width, height);
  const double fy = fx * cam.pixel_aspect;
  const double cx = cam.ppx * width, cy = cam.ppy * height;
  if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(cx) || !std::isfinite(cy))
    throw InputError(path, fmt::format("focal length {} and principal point ({}, {}) give a "
                                       "camera that is not finite for a {}x{} image",
                                       cam.focal, cam.ppx, cam.ppy, width, height));
  if (cam.d0 == 0.0 && cam.d1 == 0.0) return Camera::Pinhole(width, height, fx, fy, cx, cy);
  if (cam.d1 == 0.0)
    throw InputError(path,
                     "single-coefficient (VisualSfM) distortion in .cam is not supported; "
                     "undistort the images first");
  if (cam.pixel_aspect == 1.0)
    return Camera{CameraModelId::kRadial, width, height, {fx, cx, cy, cam.d0, cam.d1}};
  return Camera{CameraModelId::kOpenCV, width, height, {fx, fy, cx, cy, cam.d0, cam.d1, 0, 0}};
}

bool RepresentableAsCam(const Camera& c) {
  if (c.IsPinhole()) return true;
  if (c.model == CameraModelId::kRadial) return c.params[4] != 0.0;
  if (c.model == CameraModelId::kOpenCV)
    return c.params[6] == 0.0 && c.params[7] == 0.0 && c.params[5] != 0.0;
  return false;
}

void WriteCamFile(const fs::path& path, const Camera& camera, const Eigen::Matrix3d& R,
                  const Eigen::Vector3d& t) {
  if (!RepresentableAsCam(camera))
    throw std::invalid_argument(
        fmt::format("camera model {} cannot be written as .cam", CameraModelName(camera.model)));
  double d0 = 0, d1 = 0;
  if (!camera.IsPinhole()) {
    const bool radial = camera.model == CameraModelId::kRadial;
    d0 = camera.params[radial ? 3 : 4];
    d1 = camera.params[radial ? 4 : 5];
  }
  const double max_side = std::max(camera.width, camera.height);
  auto out = fmt::output_file(path.string());
  out.print("{:.17g} {:.17g} {:.17g}", t.x(), t.y(), t.z());
  for (int i = 0; i < 9; ++i) out.print(" {:.17g}", R(i / 3, i % 3));
  out.print("\n{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", camera.FocalX() / max_side, d0,
            d1, camera.FocalY() / camera.FocalX(), camera.PrincipalX() / camera.width,
            camera.PrincipalY() / camera.height);
}

StrechaCamera ReadStrechaCamera(const fs::path& path) {
  const auto lines = NumberLines(path);
  const size_t expected[] = {3, 3, 3, 0, 3, 3, 3, 3, 2};  // line 4 (distortion): any count
  if (lines.size() != 9)
    throw InputError(path, fmt::format(".camera needs 9 lines (K, distortion, R, C, W H), found {}",
                                       lines.size()));
  for (size_t i = 0; i < 9; ++i)
    if (expected[i] && lines[i].size() != expected[i])
      throw InputError(path, fmt::format("line {} needs {} numbers, found {}", i + 1, expected[i],
                                         lines[i].size()));
  Eigen::Matrix3d K, Rcw;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      K(r, c) = lines[r][c];
      Rcw(r, c) = lines[4 + r][c];
    }
  for (double d : lines[3])
    if (d != 0.0)
      throw InputError(path,
                       "non-zero lens distortion in .camera is not supported; the Strecha "
                       "benchmark images are distortion-free");
  if (K(0, 1) != 0.0 || K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0)
    throw InputError(path, "K must be [fx 0 cx; 0 fy cy; 0 0 1] (skew is not supported)");
  CheckRotation(Rcw, path);
  const Eigen::Vector3d C(lines[7][0], lines[7][1], lines[7][2]);
  const double w = lines[8][0], h = lines[8][1];
  if (!(w > 0 && h > 0 && w == std::floor(w) && h == std::floor(h) && w <= kMaxImageSide &&
        h <= kMaxImageSide))
    throw InputError(path, fmt::format("bad image size {} {}", w, h));
  StrechaCamera s;
  s.camera =
      Camera::Pinhole(static_cast<int>(w), static_cast<int>(h), K(0, 0), K(1, 1), K(0, 2), K(1, 2));
  const std::string problem = s.camera.Check();
  if (!problem.empty()) throw InputError(path, problem);
  s.R = Rcw.transpose();
  s.t = -s.R * C;
  return s;
}

}  // namespace twintex
