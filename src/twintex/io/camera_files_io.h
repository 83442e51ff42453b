// Per-image calibration files: MVE/texrecon `.cam` and Strecha/EPFL `.camera`.
#pragma once

#include <Eigen/Core>
#include <filesystem>

#include "twintex/scene/camera.h"

namespace twintex {

// MVE/texrecon .cam: line 1 "tx ty tz r00 r01 r02 r10 ... r22" (world-to-camera),
// line 2 "f d0 d1 paspect ppx ppy" (f in units of max(W,H), pp in units of W and H).
struct CamFile {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  double focal = 0, d0 = 0, d1 = 0, pixel_aspect = 1, ppx = 0.5, ppy = 0.5;
};
CamFile ReadCamFile(const std::filesystem::path& path);
// The camera of a `width` x `height` image with this .cam. d0, d1 follow texrecon: d1 != 0 is
// Bundler's k2k4 radial model (our RADIAL, or OPENCV when the aspect is not 1); d1 == 0 with
// d0 != 0 is VisualSfM's inverse model, which we reject with a clear message.
Camera CameraFromCamFile(const CamFile& cam, int width, int height,
                         const std::filesystem::path& path);
// Writes a .cam of a camera without distortion; std::invalid_argument for a distorted one.
void WriteCamFile(const std::filesystem::path& path, const Camera& camera, const Eigen::Matrix3d& R,
                  const Eigen::Vector3d& t);
// Whether a camera can be written as .cam exactly (pinhole, or RADIAL/OPENCV without tangential
// terms whose k2 != 0; see CameraFromCamFile).
bool RepresentableAsCam(const Camera& camera);

// Strecha .camera: K (3 lines), distortion (1 line), R camera-to-world (3 lines), centre C,
// "W H".
struct StrechaCamera {
  Camera camera;
  Eigen::Matrix3d R;  // world-to-camera (R_file^T)
  Eigen::Vector3d t;  // -R C
};
StrechaCamera ReadStrechaCamera(const std::filesystem::path& path);

}  // namespace twintex
