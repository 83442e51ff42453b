// The MMRP denoiser as a TorchScript module (libtorch). Built without libtorch, loading a model
// fails with a message saying so; the sampler and MMNI (mmrp.cc) do not depend on it.
#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "twintex/core/error.h"
#include "twintex/inpaint/mmrp.h"

#ifdef TWINTEX_HAVE_TORCH
#include <ATen/Parallel.h>
#include <torch/script.h>
#endif

namespace twintex {

#ifdef TWINTEX_HAVE_TORCH

bool MmrpAvailable() { return true; }

namespace {

class TorchEpsModel : public EpsModel {
 public:
  explicit TorchEpsModel(const std::string& path) {
    if (!std::filesystem::is_regular_file(path))
      throw InputError(path, "MMRP model not found (inpaint.mmrp_model, TWINTEX_MMRP_MODEL)");
    torch::jit::ExtraFilesMap extra{{"mmrp.json", ""}};
    try {
      module_ = torch::jit::load(path, torch::kCPU, extra);
    } catch (const c10::Error& e) {
      throw InputError(path, "not a TorchScript model: " + std::string(e.what_without_backtrace()));
    }
    module_.eval();
    // Weights folded into the graph and conv/batch-norm fusions: 90 -> 70 ms per evaluation of
    // the shipped model on one core (python, same libtorch).
    module_ = torch::jit::optimize_for_inference(module_);
    const std::string& text = extra["mmrp.json"];
    if (text.empty())
      throw InputError(path,
                       "no mmrp.json inside: export it with python/train_mmrp.py or "
                       "python/convert_guided_diffusion.py");
    try {
      const auto meta = nlohmann::json::parse(text);
      info_.image_size = meta.at("image_size").get<int>();
      info_.learn_sigma = meta.at("learn_sigma").get<bool>();
      info_.noise_schedule = meta.value("noise_schedule", "linear");
      info_.diffusion_steps = meta.value("diffusion_steps", 1000);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path, std::string("mmrp.json: ") + e.what());
    }
    if (info_.image_size < 8 || info_.image_size > 4096)
      throw InputError(path, "mmrp.json: image_size out of range");
    if (info_.noise_schedule != "linear" && info_.noise_schedule != "cosine")
      throw InputError(path, "mmrp.json: unknown noise_schedule '" + info_.noise_schedule + "'");
  }

  const MmrpModelInfo& info() const override { return info_; }

  void Predict(const std::vector<float>& x, double timestep, std::vector<float>* eps,
               std::vector<float>* v) const override {
    const int64_t S = info_.image_size;
    const size_t n = 3 * size_t(S) * S;
    if (x.empty() || x.size() % n) throw std::invalid_argument("MMRP batch of the wrong size");
    const int64_t N = int64_t(x.size() / n);
    // One evaluation at a time: each already uses every core (intra-op threads).
    std::lock_guard<std::mutex> lock(mutex_);
    torch::NoGradGuard no_grad;
    const torch::Tensor input =
        torch::from_blob(const_cast<float*>(x.data()), {N, 3, S, S}, torch::kFloat32);
    const torch::Tensor t = torch::full({N}, timestep, torch::kFloat32);
    torch::Tensor out = module_.forward({input, t}).toTensor().contiguous();
    const int64_t channels = info_.learn_sigma ? 6 : 3;
    if (out.dim() != 4 || out.size(0) != N || out.size(1) != channels || out.size(2) != S ||
        out.size(3) != S)
      throw std::runtime_error("MMRP model output has shape " + std::to_string(out.size(1)) + "x" +
                               std::to_string(out.size(2)) + ", expected " +
                               std::to_string(channels) + " channels at " + std::to_string(S));
    // Per image: eps in channels 0-2, the variance interpolation in 3-5.
    const float* p = out.data_ptr<float>();
    eps->resize(x.size());
    if (info_.learn_sigma)
      v->resize(x.size());
    else
      v->clear();
    for (int64_t b = 0; b < N; ++b) {
      const float* image = p + b * channels * int64_t(n / 3);
      std::copy(image, image + n, eps->begin() + b * n);
      if (info_.learn_sigma) std::copy(image + n, image + 2 * n, v->begin() + b * n);
    }
  }

 private:
  mutable torch::jit::Module module_;
  mutable std::mutex mutex_;
  MmrpModelInfo info_;
};

}  // namespace

std::shared_ptr<const EpsModel> LoadMmrpModel(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const EpsModel>> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  const std::string key = std::filesystem::absolute(path).lexically_normal().string();
  if (auto it = loaded.find(key); it != loaded.end()) return it->second;
  static std::once_flag threads;
  std::call_once(threads, [] {
    at::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  });
  auto model = std::make_shared<const TorchEpsModel>(path);
  loaded[key] = model;
  return model;
}

#else

bool MmrpAvailable() { return false; }

std::shared_ptr<const EpsModel> LoadMmrpModel(const std::string& path) {
  throw std::runtime_error(
      "inpaint backend mmrp: this build has no libtorch (install libtorch-dev, "
      "scripts/install-deps.sh, and configure with -DTWINTEX_WITH_TORCH=ON)");
}

#endif

}  // namespace twintex
