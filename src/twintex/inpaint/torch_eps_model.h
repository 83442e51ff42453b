// The entry point of libtwintex_torch.so (torch_eps_model.cc), which mmrp_model.cc dlopens: a
// C function, so that no C++ symbol name and no exception crosses the boundary.
#pragma once

#include <cstddef>

namespace twintex {
class EpsModel;
}

extern "C" {
// The TorchScript model at `path`, a new object that the caller owns; or nullptr with `message`
// set, and *model_file_error 1 when the file is not an MMRP model (0 for other failures).
// `threads`: libtorch's intra-op threads, set on the first call.
using TwintexLoadTorchEpsModel = twintex::EpsModel* (*)(const char* path, int threads,
                                                        int* model_file_error, char* message,
                                                        size_t message_size);
}
inline constexpr const char* kTwintexLoadTorchEpsModelSymbol = "twintex_load_torch_eps_model";
