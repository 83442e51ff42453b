// libFuzzer: a GLB model as `twintex eval` reads it, rendered small when it is read.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/model_io.h"
#include "twintex/render/renderer.h"

TWINTEX_FUZZ_TARGET({
  const twintex::TexturedModel model = twintex::ReadGlbFromMemory(data, "fuzz.glb");
  const twintex::Renderer renderer(model);
  twintex::View view;
  view.R = Eigen::Matrix3d::Identity();
  view.t = Eigen::Vector3d(0, 0, 5);
  const twintex::Camera camera = twintex::Camera::Pinhole(16, 12, 20, 20, 8, 6);
  renderer.Render(camera, view, model.origin);
})
