// libFuzzer: the PLY reader (ASCII and binary), with the proxy cleanup texture runs.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/mesh_io.h"

TWINTEX_FUZZ_TARGET({
  twintex::MeshCleanupReport cleanup;
  twintex::ReadMesh(twintex::fuzz::WriteScratch("mesh.ply", data), &cleanup);
})
