#include "twintex/inpaint/mmrp.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace twintex {

std::string MmrpOptions::Check() const {
  if (steps < 1) return "inpaint.mmrp_steps must be >= 1";
  if (jump_length < 1) return "inpaint.mmrp_jump_length must be >= 1";
  if (resamplings < 1) return "inpaint.mmrp_resamplings must be >= 1";
  if (mmni_parts < 1 || mmni_parts > 64) return "inpaint.mmni_parts must be in [1, 64]";
  if (!(mmni_mu_max >= 0) || !(mmni_sigma_min > 0) || !(mmni_sigma_max >= mmni_sigma_min))
    return "inpaint.mmni_mu_max must be >= 0 and 0 < inpaint.mmni_sigma_min <= "
           "inpaint.mmni_sigma_max";
  if (!(context >= 0 && context <= 4)) return "inpaint.mmrp_context must be in [0, 4]";
  if (batch < 1 || batch > 256) return "inpaint.mmrp_batch must be in [1, 256]";
  return {};
}

std::string MmrpModelPath(const MmrpOptions& o) {
  if (!o.model.empty()) return o.model;
  if (const char* env = std::getenv("TWINTEX_MMRP_MODEL"); env && *env) return env;
  return TWINTEX_MODEL_DIR "/mmrp_facade64.pt";
}

DiffusionSchedule DiffusionSchedule::Make(const std::string& noise_schedule, int diffusion_steps,
                                          int steps) {
  if (diffusion_steps < 1) throw std::invalid_argument("diffusion steps must be >= 1");
  std::vector<double> betas(diffusion_steps);
  if (noise_schedule == "linear") {
    // Ho et al.'s 1e-4 .. 0.02 over 1000 steps, scaled for other counts (as guided-diffusion).
    const double scale = 1000.0 / diffusion_steps, b0 = scale * 1e-4, b1 = scale * 0.02;
    for (int i = 0; i < diffusion_steps; ++i)
      betas[i] = diffusion_steps == 1 ? b0 : b0 + (b1 - b0) * i / (diffusion_steps - 1);
  } else if (noise_schedule == "cosine") {
    auto alpha_bar = [](double t) { return std::pow(std::cos((t + 0.008) / 1.008 * M_PI / 2), 2); };
    for (int i = 0; i < diffusion_steps; ++i)
      betas[i] = std::min(
          1 - alpha_bar((i + 1.0) / diffusion_steps) / alpha_bar(double(i) / diffusion_steps),
          0.999);
  } else {
    throw std::invalid_argument("unknown noise schedule '" + noise_schedule + "' (linear, cosine)");
  }
  steps = std::clamp(steps, 1, diffusion_steps);
  std::vector<bool> use(diffusion_steps, false);
  if (steps == 1) {
    use[diffusion_steps - 1] = true;
  } else {
    const double stride = double(diffusion_steps - 1) / (steps - 1);
    for (int i = 0; i < steps; ++i) use[static_cast<int>(std::lround(i * stride))] = true;
  }
  DiffusionSchedule s;
  double cumprod = 1, last = 1;
  for (int i = 0; i < diffusion_steps; ++i) {
    cumprod *= 1 - betas[i];
    if (!use[i]) continue;
    s.betas.push_back(1 - cumprod / last);
    s.alphas_cumprod.push_back(cumprod);
    s.timestep_map.push_back(i);
    last = cumprod;
  }
  return s;
}

std::vector<int> RePaintTimes(int steps, int jump_length, int resamplings) {
  std::map<int, int> jumps;
  for (int j = 0; j < steps - jump_length; j += jump_length) jumps[j] = resamplings - 1;
  std::vector<int> times;
  for (int t = steps; t >= 1;) {
    times.push_back(--t);
    if (auto it = jumps.find(t); it != jumps.end() && it->second > 0) {
      --it->second;
      for (int k = 0; k < jump_length; ++k) times.push_back(++t);
    }
  }
  times.push_back(-1);
  return times;
}

cv::Mat MmniPartLabels(const cv::Mat& hole, const std::vector<double>& directions, int parts) {
  CV_Assert(hole.type() == CV_8UC1 && parts >= 1);
  // Across the stripes: the normal of the second principal direction.
  const double theta = directions.size() >= 2 ? directions[1] : M_PI / 2;
  const double nx = -std::sin(theta), ny = std::cos(theta);
  cv::Mat labels(hole.size(), CV_32S, cv::Scalar(-1));
  double lo = INFINITY, hi = -INFINITY;
  for (int y = 0; y < hole.rows; ++y)
    for (int x = 0; x < hole.cols; ++x)
      if (hole.at<uchar>(y, x)) {
        const double s = nx * x + ny * y;
        lo = std::min(lo, s), hi = std::max(hi, s);
      }
  if (!(hi >= lo)) return labels;
  const double width = (hi - lo + 1) / parts;
  for (int y = 0; y < hole.rows; ++y)
    for (int x = 0; x < hole.cols; ++x)
      if (hole.at<uchar>(y, x))
        labels.at<int>(y, x) =
            std::min(parts - 1, static_cast<int>((nx * x + ny * y - lo) / width));
  return labels;
}

std::vector<std::vector<float>> RePaintBatch(const EpsModel& model,
                                             const std::vector<RePaintInput>& batch,
                                             const MmrpOptions& o, RePaintStats* stats) {
  const MmrpModelInfo& info = model.info();
  const int S = info.image_size;
  const size_t plane = size_t(S) * S, n = 3 * plane, N = batch.size();
  for (const RePaintInput& in : batch)
    CV_Assert(in.known_x.size() == n && in.known.size() == plane);
  if (N == 0) return {};
  const DiffusionSchedule sched =
      DiffusionSchedule::Make(info.noise_schedule, info.diffusion_steps, o.steps);
  const int T = static_cast<int>(sched.betas.size());
  // Posterior q(x_{k-1} | x_k, x_0) of the respaced chain (Ho et al. 2020, eq. 6-7).
  std::vector<double> coef1(T), coef2(T), post_var(T), log_beta(T), log_fixed(T), log_clipped(T);
  for (int k = 0; k < T; ++k) {
    const double acp = sched.alphas_cumprod[k], prev = k ? sched.alphas_cumprod[k - 1] : 1.0;
    const double beta = sched.betas[k];
    post_var[k] = beta * (1 - prev) / (1 - acp);
    log_beta[k] = std::log(beta);
    coef1[k] = beta * std::sqrt(prev) / (1 - acp);
    coef2[k] = (1 - prev) * std::sqrt(1 - beta) / (1 - acp);
  }
  for (int k = 0; k < T; ++k) {
    // The first posterior variance is 0: guided-diffusion clips it to the second (log domain).
    const double first = T > 1 ? post_var[1] : sched.betas[0];
    log_clipped[k] = std::log(std::max(k ? post_var[k] : first, 1e-20));
    log_fixed[k] = o.fixed_small_variance ? log_clipped[k]
                                          : std::log(std::max(k ? sched.betas[k] : first, 1e-20));
  }
  // Each image draws its noise from its own generator, in the same order as alone.
  std::vector<std::mt19937_64> rngs;
  for (const RePaintInput& in : batch) rngs.emplace_back(in.seed);
  // A distribution per image too: it keeps the second value of each pair it draws.
  std::vector<std::normal_distribution<float>> normals(N, std::normal_distribution<float>(0, 1));
  auto normal = [&](size_t image) { return normals[image](rngs[image]); };
  std::vector<float> x(N * n);
  for (size_t b = 0; b < N; ++b) {
    const RePaintInput& in = batch[b];
    std::mt19937_64& rng = rngs[b];  // MMNI's mu and sigma
    float* xb = x.data() + b * n;
    if (o.mmni && !in.parts.empty()) {
      // MMNI (§5.3): each part starts from its own N(mu, sigma), in 8-bit levels -> [-1, 1].
      CV_Assert(in.parts.type() == CV_32S && in.parts.rows == S && in.parts.cols == S);
      double max_label = 0;
      cv::minMaxLoc(in.parts, nullptr, &max_label);
      std::uniform_real_distribution<double> mu(0, o.mmni_mu_max),
          sigma(o.mmni_sigma_min, o.mmni_sigma_max);
      std::vector<std::pair<float, float>> part(static_cast<size_t>(max_label) + 1);
      for (auto& p : part) p.first = float(mu(rng) / 127.5), p.second = float(sigma(rng) / 127.5);
      for (size_t i = 0; i < plane; ++i) {
        const int label = in.parts.ptr<int>()[i];
        for (int c = 0; c < 3; ++c) {
          const float z = normal(b);
          xb[c * plane + i] = label >= 0 ? part[label].first + part[label].second * z : z;
        }
      }
    } else {
      for (size_t i = 0; i < n; ++i) xb[i] = normal(b);
    }
  }
  std::vector<float> eps, var;
  int evaluations = 0;
  const std::vector<int> times = RePaintTimes(T, o.jump_length, o.resamplings);
  for (size_t step = 0; step + 1 < times.size(); ++step) {
    const int from = times[step], to = times[step + 1];
    if (to > from) {
      // RePaint's jump back: one forward diffusion step, x_{k+1} ~ q(x_{k+1} | x_k).
      const float a = float(std::sqrt(1 - sched.betas[to])), b = float(std::sqrt(sched.betas[to]));
      for (size_t im = 0; im < N; ++im)
        for (size_t i = 0; i < n; ++i) x[im * n + i] = a * x[im * n + i] + b * normal(im);
      continue;
    }
    const int k = from;
    const double acp = sched.alphas_cumprod[k];
    // The known region at this noise level, re-injected before every denoising step.
    const float ka = float(std::sqrt(acp)), kb = float(std::sqrt(1 - acp));
    for (size_t im = 0; im < N; ++im)
      for (int c = 0; c < 3; ++c)
        for (size_t i = 0; i < plane; ++i)
          if (batch[im].known[i])
            x[im * n + c * plane + i] = ka * batch[im].known_x[c * plane + i] + kb * normal(im);
    model.Predict(x, sched.timestep_map[k], &eps, &var);
    evaluations += int(N);
    const double r1 = std::sqrt(1 / acp), r2 = std::sqrt(1 / acp - 1);
    for (size_t im = 0; im < N; ++im)
      for (size_t i = im * n; i < (im + 1) * n; ++i) {
        const double x0 = std::clamp(r1 * x[i] - r2 * eps[i], -1.0, 1.0);
        const double mean = coef1[k] * x0 + coef2[k] * x[i];
        double log_var = log_fixed[k];
        if (info.learn_sigma) {
          const double frac = (double(var[i]) + 1) / 2;
          log_var = frac * log_beta[k] + (1 - frac) * log_clipped[k];
        }
        x[i] = float(k > 0 ? mean + std::exp(0.5 * log_var) * normal(im) : mean);
      }
  }
  std::vector<std::vector<float>> samples(N);
  for (size_t im = 0; im < N; ++im) {
    samples[im].assign(x.begin() + im * n, x.begin() + (im + 1) * n);
    for (int c = 0; c < 3; ++c)
      for (size_t i = 0; i < plane; ++i)
        if (batch[im].known[i]) samples[im][c * plane + i] = batch[im].known_x[c * plane + i];
  }
  if (stats) stats->model_evaluations += evaluations;
  return samples;
}

std::vector<float> RePaint(const EpsModel& model, const std::vector<float>& known_x,
                           const std::vector<uint8_t>& known, const cv::Mat& parts,
                           const MmrpOptions& o, RePaintStats* stats) {
  return RePaintBatch(model, {RePaintInput{known_x, known, parts, o.seed}}, o, stats).front();
}

namespace {

// A one-channel CV_32F weight repeated over three channels, to scale a CV_32FC3 image.
cv::Mat Weight3(const cv::Mat& weight) {
  cv::Mat w3;
  cv::merge(std::vector<cv::Mat>(3, weight), w3);
  return w3;
}

// A square window of side `side` centred on `box`, shifted into the image where it fits.
cv::Rect SquareWindow(const cv::Rect& box, int side, const cv::Size& size) {
  int x = box.x + box.width / 2 - side / 2, y = box.y + box.height / 2 - side / 2;
  x = side >= size.width ? (size.width - side) / 2 : std::clamp(x, 0, size.width - side);
  y = side >= size.height ? (size.height - side) / 2 : std::clamp(y, 0, size.height - side);
  return {x, y, side, side};
}

// `m` over `window`, which may reach outside it: mirrored there.
cv::Mat Crop(const cv::Mat& m, const cv::Rect& window) {
  const cv::Rect inside = window & cv::Rect(0, 0, m.cols, m.rows);
  cv::Mat out;
  cv::copyMakeBorder(m(inside), out, inside.y - window.y, window.br().y - inside.br().y,
                     inside.x - window.x, window.br().x - inside.br().x, cv::BORDER_REFLECT);
  return out;
}

// Fills the texels of `values` (CV_32FC3) where `weight` (CV_32F, 1 known, 0 unknown) is below 1
// from the others, smoothly: pull-push over a pyramid (Gortler et al. 1996, the Lumigraph), each
// level's weighted mean where it has weight, the next coarser level's bilinear enlargement where
// it has less.
cv::Mat PullPushFill(const cv::Mat& values, const cv::Mat& weight) {
  std::vector<cv::Mat> premultiplied{values.mul(Weight3(weight))}, weights{weight.clone()};
  while (std::max(weights.back().cols, weights.back().rows) > 1) {
    const cv::Size half((weights.back().cols + 1) / 2, (weights.back().rows + 1) / 2);
    cv::Mat v, w;
    cv::resize(premultiplied.back(), v, half, 0, 0, cv::INTER_AREA);
    cv::resize(weights.back(), w, half, 0, 0, cv::INTER_AREA);
    premultiplied.push_back(v);
    weights.push_back(w);
  }
  cv::Mat result;
  for (int level = int(weights.size()) - 1; level >= 0; --level) {
    const cv::Mat& w = weights[level];
    cv::Mat mean = premultiplied[level] / Weight3(cv::max(w, 1e-6));
    if (result.empty()) {
      result = mean;
      continue;
    }
    cv::Mat coarser;
    cv::resize(result, coarser, w.size(), 0, 0, cv::INTER_LINEAR);
    // A level-0 texel is known (weight 1) or not; coarser texels hold the fraction known.
    const cv::Mat a = Weight3(cv::min(w, 1.0));
    result = mean.mul(a) + coarser.mul(cv::Scalar::all(1) - a);
  }
  return result;
}

}  // namespace

cv::Mat MergeEnlargedFill(const cv::Mat& window_image, const cv::Mat& window_known,
                          const cv::Mat& sampled) {
  cv::Mat filled;
  cv::resize(sampled, filled, window_image.size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat original, known;
  window_image.convertTo(original, CV_32FC3);
  cv::Mat(window_known != 0).convertTo(known, CV_32F, 1.0 / 255);
  // The residual's detail is the texture's own and must not be smeared into the hole (an
  // edge-following propagation of it drew streaks from the corners); its low-frequency part,
  // what the reduction and the sampler changed, is what makes a step at the border.
  const double sigma = double(window_image.cols) / sampled.cols;
  cv::Mat residual = (original - filled).mul(Weight3(known)), blurred_known;
  cv::GaussianBlur(residual, residual, cv::Size(), sigma);
  cv::GaussianBlur(known, blurred_known, cv::Size(), sigma);
  residual /= Weight3(cv::max(blurred_known, 1e-6));
  return filled + PullPushFill(residual, known);
}

cv::Mat InpaintMmrp(const cv::Mat& image, const cv::Mat& known_in, const cv::Mat& hole_in,
                    const std::vector<double>& directions, const MmrpOptions& o,
                    MmrpReport* report) {
  CV_Assert(image.type() == CV_8UC3 && known_in.size() == image.size() &&
            hole_in.size() == image.size());
  const std::shared_ptr<const EpsModel> model = LoadMmrpModel(MmrpModelPath(o));
  const int S = model->info().image_size;
  const size_t plane = size_t(S) * S;
  cv::Mat out = image.clone();
  cv::Mat known = known_in != 0;
  cv::Mat remaining = (hole_in != 0) & (known == 0);
  MmrpReport r;
  while (cv::countNonZero(remaining) > 0) {
    // The holes left, largest first, each with its context in a square window; windows that do
    // not overlap are sampled together, and every hole texel in a window is filled by it. A
    // window that overlaps one taken waits for the next round, to see that fill as known.
    cv::Mat labels, boxes, centroids;
    const int count = cv::connectedComponentsWithStats(remaining, labels, boxes, centroids, 8);
    std::vector<int> order(count - 1);
    std::iota(order.begin(), order.end(), 1);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return boxes.at<int>(a, cv::CC_STAT_AREA) > boxes.at<int>(b, cv::CC_STAT_AREA);
    });
    std::vector<cv::Rect> windows;
    for (const int label : order) {
      if (int(windows.size()) == o.batch) break;
      const cv::Rect box(
          boxes.at<int>(label, cv::CC_STAT_LEFT), boxes.at<int>(label, cv::CC_STAT_TOP),
          boxes.at<int>(label, cv::CC_STAT_WIDTH), boxes.at<int>(label, cv::CC_STAT_HEIGHT));
      const int side = std::max(
          S, static_cast<int>(std::ceil(std::max(box.width, box.height) * (1 + 2 * o.context))));
      const cv::Rect window = SquareWindow(box, side, image.size());
      if (std::none_of(windows.begin(), windows.end(),
                       [&](const cv::Rect& w) { return (w & window).area() > 0; }))
        windows.push_back(window);
    }
    std::vector<RePaintInput> batch(windows.size());
    std::vector<cv::Mat> window_images(windows.size()), window_knowns(windows.size());
    for (size_t w = 0; w < windows.size(); ++w) {
      window_images[w] = Crop(out, windows[w]), window_knowns[w] = Crop(known, windows[w]);
      cv::Mat small, small_known, known_float;
      cv::resize(window_images[w], small, cv::Size(S, S), 0, 0, cv::INTER_AREA);
      window_knowns[w].convertTo(known_float, CV_32F, 1.0 / 255);
      cv::resize(known_float, small_known, cv::Size(S, S), 0, 0, cv::INTER_AREA);
      // Known at the model's size only where wholly known at full size.
      RePaintInput& in = batch[w];
      in.known_x.resize(3 * plane);
      in.known.resize(plane);
      in.seed = o.seed + uint64_t(r.windows + w);
      cv::Mat small_hole(S, S, CV_8UC1);
      for (int y = 0; y < S; ++y)
        for (int x = 0; x < S; ++x) {
          const size_t i = size_t(y) * S + x;
          const cv::Vec3b bgr = small.at<cv::Vec3b>(y, x);
          for (int c = 0; c < 3; ++c) in.known_x[c * plane + i] = bgr[2 - c] / 127.5f - 1;  // RGB
          in.known[i] = small_known.at<float>(y, x) >= 0.999f;
          small_hole.at<uchar>(y, x) = in.known[i] ? 0 : 255;
        }
      if (o.mmni) in.parts = MmniPartLabels(small_hole, directions, o.mmni_parts);
    }
    RePaintStats stats;
    const auto start = std::chrono::steady_clock::now();
    const std::vector<std::vector<float>> samples = RePaintBatch(*model, batch, o, &stats);
    spdlog::debug("mmrp: {} window(s) at {} px (largest {} px), {} evaluations in {:.2f} s",
                  windows.size(), S, windows.front().width, stats.model_evaluations,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    for (size_t w = 0; w < windows.size(); ++w) {
      const cv::Rect& window = windows[w];
      cv::Mat sampled(S, S, CV_32FC3);
      for (int y = 0; y < S; ++y)
        for (int xx = 0; xx < S; ++xx) {
          const size_t i = size_t(y) * S + xx;
          cv::Vec3f& p = sampled.at<cv::Vec3f>(y, xx);
          for (int c = 0; c < 3; ++c)
            p[2 - c] = std::clamp((samples[w][c * plane + i] + 1) * 127.5f, 0.f, 255.f);
        }
      const cv::Mat filled = window.width == S
                                 ? sampled
                                 : MergeEnlargedFill(window_images[w], window_knowns[w], sampled);
      const cv::Rect inside = window & cv::Rect(0, 0, image.cols, image.rows);
      const cv::Rect local = inside - window.tl();
      cv::Mat filled8;
      filled(local).convertTo(filled8, CV_8UC3);
      const cv::Mat target = remaining(inside).clone();
      filled8.copyTo(out(inside), target);
      known(inside).setTo(255, target);  // later windows see this fill as known
      remaining(inside).setTo(0);
      r.max_downscale = std::max(r.max_downscale, double(window.width) / S);
    }
    r.windows += int(windows.size());
    r.model_evaluations += stats.model_evaluations;
  }
  if (report) *report = r;
  return out;
}

}  // namespace twintex
