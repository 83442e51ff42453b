// MMRP (paper §5.3): RePaint diffusion inpainting (Lugmayr et al. 2022) started from the
// multi-mask noise initialisation (MMNI). The denoiser is a TorchScript module eps(x_t, t) with
// guided-diffusion's interface (python/train_mmrp.py, python/convert_guided_diffusion.py);
// the sampler, its schedules and MMNI are plain C++, the model alone needs libtorch.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace twintex {

struct MmrpOptions {
  std::string model;     // TorchScript file; empty: $TWINTEX_MMRP_MODEL, else the shipped model
  int steps = 250;       // respaced steps of the model's diffusion (parameters.md: 250 of 1000)
  int jump_length = 10;  // RePaint: steps per jump back
  int resamplings = 10;  // RePaint: times each jump is sampled (1: no resampling)
  bool mmni = true;      // false: plain RePaint, one N(0, 1) over the whole hole
  int mmni_parts = 4;    // stripes along LoL2's second principal direction
  // MMNI's ranges in 8-bit intensity levels (docs/inpainting.md): mu in [0, mu_max],
  // sigma in [sigma_min, sigma_max].
  double mmni_mu_max = 10, mmni_sigma_min = 1, mmni_sigma_max = 50;
  double context = 0.5;  // known context around a hole's bounding box, of its longest side
  int batch = 8;         // windows that do not overlap, sampled together (one model call a step)
  // The sampling variance of a model that does not learn it: the posterior's ("small", ours)
  // or beta_t ("large", guided-diffusion's default); docs/inpainting.md.
  bool fixed_small_variance = true;
  uint64_t seed = 1;
  std::string Check() const;
};

// Whether this build can run a model: built with libtorch, and its module (libtwintex_torch.so,
// loaded on demand) is where the loader looks. If not, why not, for messages.
bool MmrpAvailable();
std::string MmrpUnavailableReason();
// The model used for `options.model` (resolving the default), for messages and reports.
std::string MmrpModelPath(const MmrpOptions& options);

// A denoiser eps(x_t, t) at a fixed square size: x planar RGB in [-1, 1], 3 x size x size.
struct MmrpModelInfo {
  int image_size = 0;
  bool learn_sigma = false;  // the output's channels 3-5 are the variance interpolation v
  std::string noise_schedule = "linear";
  int diffusion_steps = 1000;
};
class EpsModel {
 public:
  virtual ~EpsModel() = default;
  virtual const MmrpModelInfo& info() const = 0;
  // `x` holds a batch of images, 3 x S x S values each, all at `timestep`; `eps` gets as many
  // values, `v` as many when learn_sigma (else left empty).
  virtual void Predict(const std::vector<float>& x, double timestep, std::vector<float>* eps,
                       std::vector<float>* v) const = 0;
};
// The TorchScript model at `path`, loaded once per path (thread-safe). Throws InputError
// naming the file when it is missing or not an MMRP model, std::runtime_error without libtorch.
std::shared_ptr<const EpsModel> LoadMmrpModel(const std::string& path);

// The model's diffusion respaced to `steps` (guided-diffusion's space_timesteps: evenly spaced
// timesteps, betas recomputed from the kept cumulative alphas).
struct DiffusionSchedule {
  std::vector<double> betas, alphas_cumprod;
  std::vector<int> timestep_map;  // respaced index -> the model's timestep
  static DiffusionSchedule Make(const std::string& noise_schedule, int diffusion_steps, int steps);
};

// RePaint's time sequence: from steps-1 down to -1 (the clean image), going back up
// `jump_length` steps (resamplings - 1) times at every jump_length-th step.
std::vector<int> RePaintTimes(int steps, int jump_length, int resamplings);

// MMNI's parts of `hole` (CV_8UC1): stripes whose borders run along the second principal
// direction (radians, `directions` strongest first; the image's vertical when fewer than two),
// equal in width across the hole. CV_32S: part index in the hole, -1 elsewhere.
cv::Mat MmniPartLabels(const cv::Mat& hole, const std::vector<double>& directions, int parts);

// One image of a RePaint batch: `known_x` planar RGB in [-1, 1] (3 x S x S), `known` S x S
// (non-zero: kept), `parts` MMNI labels at S x S (CV_32S; empty or !options.mmni: plain
// RePaint), and the seed of its noise.
struct RePaintInput {
  std::vector<float> known_x;
  std::vector<uint8_t> known;
  cv::Mat parts;
  uint64_t seed = 1;
};
struct RePaintStats {
  int model_evaluations = 0;  // images evaluated, summed over the batches
};
// RePaint over a batch of S x S images sampled together (one model call per step for all):
// each sample (planar, [-1, 1]) has its known pixels equal to its known_x, and depends only on
// its own input and seed, not on the rest of the batch.
std::vector<std::vector<float>> RePaintBatch(const EpsModel& model,
                                             const std::vector<RePaintInput>& batch,
                                             const MmrpOptions& options,
                                             RePaintStats* stats = nullptr);
// One image, seeded with options.seed.
std::vector<float> RePaint(const EpsModel& model, const std::vector<float>& known_x,
                           const std::vector<uint8_t>& known, const cv::Mat& parts,
                           const MmrpOptions& options, RePaintStats* stats = nullptr);

// The merge of a fill sampled at the model's size into its full-resolution window (paper §5.3:
// "upsample bilinearly"): `sampled` (S x S, CV_32FC3, 0-255) enlarged bilinearly to the size of
// `window_image` (CV_8UC3), plus the known texels' residual (window minus enlarged fill) low-passed
// to the reduction's scale and carried smoothly into the unknown texels (pull-push), so the fill
// meets the known texture without a step. Returns the window, CV_32FC3; only the texels where
// `window_known` (CV_8UC1) is 0 are meant to be used.
cv::Mat MergeEnlargedFill(const cv::Mat& window_image, const cv::Mat& window_known,
                          const cv::Mat& sampled);

struct MmrpReport {
  int windows = 0;  // windows sampled, in batches (a window holds one hole, or several close ones)
  int model_evaluations = 0;
  double max_downscale = 1;  // window side / model size, largest over windows
};
// Fills `hole` (CV_8UC1) of `image` (CV_8UC3) from `known` (CV_8UC1) with MMRP: each hole in a
// square window with context, brought to the model's size (area averaging; the paper's resize
// for large holes), sampled and merged (MergeEnlargedFill). Pixels outside `hole` are returned
// unchanged.
cv::Mat InpaintMmrp(const cv::Mat& image, const cv::Mat& known, const cv::Mat& hole,
                    const std::vector<double>& directions, const MmrpOptions& options,
                    MmrpReport* report = nullptr);

}  // namespace twintex
