// libFuzzer: the OBJ reader, as a proxy and as a textured model (its MTL and map_Kd are absent:
// the reader must say so).
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/mesh_io.h"
#include "twintex/io/model_io.h"

TWINTEX_FUZZ_TARGET({
  const auto path = twintex::fuzz::WriteScratch("mesh.obj", data);
  twintex::MeshCleanupReport cleanup;
  twintex::ReadMesh(path, &cleanup);
  twintex::ReadTexturedObj(path);
})
