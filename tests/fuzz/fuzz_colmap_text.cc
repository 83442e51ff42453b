// libFuzzer: a COLMAP text model; the input holds cameras.txt, images.txt and points3D.txt
// separated by fuzz::kPartSeparator.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/colmap_io.h"
#include "twintex/scene/scene.h"

TWINTEX_FUZZ_TARGET({
  const auto parts = twintex::fuzz::SplitParts(data, 3);
  twintex::fuzz::WriteScratch("cameras.txt", parts[0]);
  twintex::fuzz::WriteScratch("images.txt", parts[1]);
  twintex::fuzz::WriteScratch("points3D.txt", parts[2]);
  twintex::Scene scene;
  twintex::ReadColmapText(twintex::fuzz::ScratchDir(), &scene);
})
