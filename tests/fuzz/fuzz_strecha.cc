// libFuzzer: a Strecha .camera file.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/camera_files_io.h"

TWINTEX_FUZZ_TARGET({
  const auto s = twintex::ReadStrechaCamera(twintex::fuzz::WriteScratch("view.camera", data));
  if (!s.camera.Check().empty() || !s.R.allFinite() || !s.t.allFinite()) __builtin_trap();
})
