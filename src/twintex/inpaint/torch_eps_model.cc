// The MMRP denoiser as a TorchScript module: built into its own shared module
// (libtwintex_torch.so), which mmrp_model.cc loads with dlopen the first time a model is asked
// for. Linking libtorch into every executable cost each command 0.5 s and 170 MB at start
// (the dynamic linker and libtorch's operator registration, measured with perf and
// /usr/bin/time on `twintex --help`), for a backend that only `inpaint.backend: mmrp` uses.
// The module links nothing of libtwintex: it sees only mmrp.h's interface and reports errors
// as text, which the loader turns into InputError naming the model.
#include "twintex/inpaint/torch_eps_model.h"

#include <ATen/Parallel.h>
#include <torch/script.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "twintex/inpaint/mmrp.h"

namespace twintex {
namespace {

// A problem with the model file, reported as InputError(path, what()) by the loader.
class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class TorchEpsModel : public EpsModel {
 public:
  explicit TorchEpsModel(const std::string& path) {
    torch::jit::ExtraFilesMap extra{{"mmrp.json", ""}};
    try {
      module_ = torch::jit::load(path, torch::kCPU, extra);
    } catch (const c10::Error& e) {
      throw ModelFileError("not a TorchScript model: " + std::string(e.what_without_backtrace()));
    }
    module_.eval();
    // Weights folded into the graph and conv/batch-norm fusions: 90 -> 70 ms per evaluation of
    // the shipped model on one core (python, same libtorch).
    module_ = torch::jit::optimize_for_inference(module_);
    const std::string& text = extra["mmrp.json"];
    if (text.empty())
      throw ModelFileError(
          "no mmrp.json inside: export it with python/train_mmrp.py or "
          "python/convert_guided_diffusion.py");
    try {
      const auto meta = nlohmann::json::parse(text);
      info_.image_size = meta.at("image_size").get<int>();
      info_.learn_sigma = meta.at("learn_sigma").get<bool>();
      info_.noise_schedule = meta.value("noise_schedule", "linear");
      info_.diffusion_steps = meta.value("diffusion_steps", 1000);
    } catch (const nlohmann::json::exception& e) {
      throw ModelFileError(std::string("mmrp.json: ") + e.what());
    }
    if (info_.image_size < 8 || info_.image_size > 4096)
      throw ModelFileError("mmrp.json: image_size out of range");
    if (info_.noise_schedule != "linear" && info_.noise_schedule != "cosine")
      throw ModelFileError("mmrp.json: unknown noise_schedule '" + info_.noise_schedule + "'");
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

void CopyMessage(const std::string& message, char* out, size_t size) {
  if (size == 0) return;
  const size_t n = std::min(message.size(), size - 1);
  std::memcpy(out, message.data(), n);
  out[n] = '\0';
}

}  // namespace
}  // namespace twintex

extern "C" __attribute__((visibility("default"))) twintex::EpsModel* twintex_load_torch_eps_model(
    const char* path, int threads, int* model_file_error, char* message, size_t message_size) {
  static std::once_flag once;
  std::call_once(once, [threads] { at::set_num_threads(std::max(1, threads)); });
  *model_file_error = 0;
  try {
    return new twintex::TorchEpsModel(path);
  } catch (const twintex::ModelFileError& e) {
    *model_file_error = 1;
    twintex::CopyMessage(e.what(), message, message_size);
  } catch (const std::exception& e) {
    twintex::CopyMessage(e.what(), message, message_size);
  }
  return nullptr;
}
