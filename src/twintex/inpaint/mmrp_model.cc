// Loading the MMRP denoiser: the TorchScript module runs in libtwintex_torch.so
// (torch_eps_model.cc), opened with dlopen on the first model asked for, so that libtorch is
// loaded only by runs that use `inpaint.backend: mmrp` (linked into every executable it cost
// each command 0.5 s and 170 MB at start). Built without libtorch, loading a model fails with a
// message saying so; the sampler and MMNI (mmrp.cc) do not depend on it.
#include <dlfcn.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "twintex/core/error.h"
#include "twintex/inpaint/mmrp.h"
#include "twintex/inpaint/torch_eps_model.h"

namespace twintex {

namespace fs = std::filesystem;

namespace {

#ifdef TWINTEX_HAVE_TORCH
// Where the module is: $TWINTEX_TORCH_MODULE, else lib/ beside the executable's bin/ (the build
// tree's layout, and an installed one's), else where this build wrote it.
fs::path TorchModulePath() {
  if (const char* env = std::getenv("TWINTEX_TORCH_MODULE"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path beside = exe.parent_path().parent_path() / "lib" / TWINTEX_TORCH_MODULE_NAME;
    if (fs::is_regular_file(beside, ec)) return beside;
  }
  return TWINTEX_TORCH_MODULE_BUILT;
}

// The module's entry point, opened once; throws std::runtime_error saying why it cannot be.
TwintexLoadTorchEpsModel OpenTorchModule() {
  static std::once_flag once;
  static TwintexLoadTorchEpsModel load = nullptr;
  static std::string error;
  std::call_once(once, [] {
    const fs::path path = TorchModulePath();
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      error = "inpaint backend mmrp: cannot load the libtorch module " + path.string() + ": " +
              (why ? why : "unknown error") + " (set TWINTEX_TORCH_MODULE to its path)";
      return;
    }
    load =
        reinterpret_cast<TwintexLoadTorchEpsModel>(dlsym(handle, kTwintexLoadTorchEpsModelSymbol));
    if (!load) error = "inpaint backend mmrp: " + path.string() + " is not twintex's module";
  });
  if (!load) throw std::runtime_error(error);
  return load;
}
#endif

}  // namespace

constexpr const char* kNoLibtorch =
    "needs libtorch, and this build has none (install libtorch-dev with "
    "scripts/install-deps.sh and rebuild)";

#ifdef TWINTEX_HAVE_TORCH
bool MmrpAvailable() {
  std::error_code ec;
  return fs::is_regular_file(TorchModulePath(), ec);
}
std::string MmrpUnavailableReason() {
  const fs::path module = TorchModulePath();
  std::error_code ec;
  if (fs::is_regular_file(module, ec)) return "";
  return "needs this build's libtorch module, and " + module.string() +
         " is missing (set TWINTEX_TORCH_MODULE to its path)";
}
#else
bool MmrpAvailable() { return false; }
std::string MmrpUnavailableReason() { return kNoLibtorch; }
#endif

std::shared_ptr<const EpsModel> LoadMmrpModel(const std::string& path) {
#ifdef TWINTEX_HAVE_TORCH
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const EpsModel>> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  const std::string key = fs::absolute(path).lexically_normal().string();
  if (auto it = loaded.find(key); it != loaded.end()) return it->second;
  // A missing file is said before libtorch is loaded.
  if (!fs::is_regular_file(path))
    throw InputError(path, "MMRP model not found (inpaint.mmrp_model, TWINTEX_MMRP_MODEL)");
  const TwintexLoadTorchEpsModel load = OpenTorchModule();
  int model_file_error = 0;
  char message[1024] = "";
  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::shared_ptr<const EpsModel> model(
      load(path.c_str(), threads, &model_file_error, message, sizeof(message)));
  if (!model) {
    if (model_file_error) throw InputError(path, message);
    throw std::runtime_error(path + ": " + message);
  }
  loaded[key] = model;
  return model;
#else
  throw std::runtime_error(std::string("inpaint backend mmrp ") + kNoLibtorch);
#endif
}

}  // namespace twintex
