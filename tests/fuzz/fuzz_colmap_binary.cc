// libFuzzer: a COLMAP binary model; the input holds cameras.bin, images.bin and points3D.bin
// separated by fuzz::kPartSeparator.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/colmap_io.h"
#include "twintex/scene/scene.h"

TWINTEX_FUZZ_TARGET({
  const auto parts = twintex::fuzz::SplitParts(data, 3);
  twintex::fuzz::WriteScratch("cameras.bin", parts[0]);
  twintex::fuzz::WriteScratch("images.bin", parts[1]);
  twintex::fuzz::WriteScratch("points3D.bin", parts[2]);
  twintex::Scene scene;
  twintex::ReadColmapBinary(twintex::fuzz::ScratchDir(), &scene);
})
