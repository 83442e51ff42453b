// libFuzzer: an MVE/texrecon .cam file, turned into a camera for a 3072 x 2048 photo.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/camera_files_io.h"

TWINTEX_FUZZ_TARGET({
  const auto path = twintex::fuzz::WriteScratch("view.cam", data);
  const twintex::CamFile cam = twintex::ReadCamFile(path);
  const twintex::Camera camera = twintex::CameraFromCamFile(cam, 3072, 2048, path);
  if (!camera.Check().empty()) __builtin_trap();  // a camera that passed must be valid
})
