#include "twintex/inpaint/mmrp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_util.h"
#include "twintex/inpaint/inpaint.h"

namespace twintex {
namespace {

// The exact denoiser of a distribution with one image: eps = (x_t - sqrt(acp) I) / sqrt(1 - acp).
// RePaint with it must return I in the hole, whatever the noise: a test of the schedule, the
// respacing, the posterior and the re-injection together.
class OneImageModel : public EpsModel {
 public:
  OneImageModel(std::vector<float> image, int size, bool learn_sigma, double scale = 1)
      : image_(std::move(image)), scale_(scale) {
    info_.image_size = size;
    info_.learn_sigma = learn_sigma;
    full_ = DiffusionSchedule::Make("linear", 1000, 1000);
  }
  const MmrpModelInfo& info() const override { return info_; }
  void Predict(const std::vector<float>& x, double t, std::vector<float>* eps,
               std::vector<float>* v) const override {
    const double acp = full_.alphas_cumprod[static_cast<int>(t)];
    eps->resize(x.size());
    for (size_t i = 0; i < x.size(); ++i)
      (*eps)[i] =
          float(scale_ * (x[i] - std::sqrt(acp) * image_[i % image_.size()]) / std::sqrt(1 - acp));
    if (info_.learn_sigma)
      v->assign(x.size(), 0.f);
    else
      v->clear();
  }

 private:
  std::vector<float> image_;
  double scale_;
  MmrpModelInfo info_;
  DiffusionSchedule full_;
};

std::vector<float> Gradient(int S) {
  std::vector<float> img(3 * S * S);
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < S; ++y)
      for (int x = 0; x < S; ++x)
        img[(c * S + y) * S + x] = -0.8f + 1.6f * float((x + 2 * y + 17 * c) % S) / S;
  return img;
}

TEST(MmrpTest, RespacedScheduleKeepsTheCumulativeAlphas) {
  const DiffusionSchedule full = DiffusionSchedule::Make("linear", 1000, 1000);
  ASSERT_EQ(full.betas.size(), 1000u);
  EXPECT_NEAR(full.betas.front(), 1e-4, 1e-12);
  EXPECT_NEAR(full.betas.back(), 0.02, 1e-12);
  for (const std::string schedule : {"linear", "cosine"}) {
    const DiffusionSchedule a = DiffusionSchedule::Make(schedule, 1000, 1000);
    const DiffusionSchedule s = DiffusionSchedule::Make(schedule, 1000, 250);
    ASSERT_EQ(s.betas.size(), 250u);
    EXPECT_EQ(s.timestep_map.front(), 0);
    EXPECT_EQ(s.timestep_map.back(), 999);
    double cumprod = 1;
    for (size_t k = 0; k < s.betas.size(); ++k) {
      cumprod *= 1 - s.betas[k];
      EXPECT_NEAR(cumprod, a.alphas_cumprod[s.timestep_map[k]], 1e-9);
      EXPECT_NEAR(s.alphas_cumprod[k], cumprod, 1e-9);
    }
  }
  EXPECT_THROW(DiffusionSchedule::Make("quadratic", 1000, 10), std::invalid_argument);
}

TEST(MmrpTest, RePaintTimesGoBackAndForthAsTheSchedule) {
  for (auto [T, J, R] : {std::tuple{250, 10, 10}, std::tuple{20, 5, 3}, std::tuple{30, 10, 1}}) {
    const std::vector<int> t = RePaintTimes(T, J, R);
    EXPECT_EQ(t.front(), T - 1);
    EXPECT_EQ(t.back(), -1);
    int down = 0, up = 0;
    for (size_t i = 1; i < t.size(); ++i) {
      ASSERT_EQ(std::abs(t[i] - t[i - 1]), 1);
      (t[i] < t[i - 1] ? down : up)++;
    }
    // Jumps at 0, J, ... below T - J, each (R - 1) times J steps up and down again.
    const int jumps = (T - J + J - 1) / J;
    EXPECT_EQ(up, jumps * (R - 1) * J);
    EXPECT_EQ(down, T + up);
  }
  // The authors' schedule: 2410 denoising steps (model evaluations).
  const std::vector<int> t = RePaintTimes(250, 10, 10);
  int down = 0;
  for (size_t i = 1; i < t.size(); ++i) down += t[i] < t[i - 1];
  EXPECT_EQ(down, 2410);
}

TEST(MmrpTest, MmniPartsAreStripesAlongTheSecondDirection) {
  cv::Mat hole(40, 60, CV_8UC1, cv::Scalar(0));
  hole(cv::Rect(10, 5, 40, 30)).setTo(255);
  // Horizontal lines first, vertical second: the stripes are columns.
  const cv::Mat labels = MmniPartLabels(hole, {0.0, M_PI / 2}, 4);
  std::vector<int> width(4, 0);
  for (int x = 10; x < 50; ++x) {
    const int l = labels.at<int>(5, x);
    ASSERT_GE(l, 0);
    for (int y = 5; y < 35; ++y) ASSERT_EQ(labels.at<int>(y, x), l);
    ++width[l];
  }
  for (int w : width) EXPECT_EQ(w, 10);
  EXPECT_EQ(labels.at<int>(0, 0), -1);
  // A tilted second direction: every part present, the borders along it.
  const cv::Mat tilted = MmniPartLabels(hole, {0.0, M_PI / 3}, 3);
  double lo = 0, hi = 0;
  cv::minMaxLoc(tilted, &lo, &hi, nullptr, nullptr, hole);
  EXPECT_EQ(lo, 0);
  EXPECT_EQ(hi, 2);
}

TEST(MmrpTest, ExactDenoiserRestoresTheImageInTheHole) {
  const int S = 16;
  const std::vector<float> truth = Gradient(S);
  std::vector<uint8_t> known(S * S, 1);
  cv::Mat hole(S, S, CV_8UC1, cv::Scalar(0));
  for (int y = 4; y < 12; ++y)
    for (int x = 3; x < 13; ++x) known[y * S + x] = 0, hole.at<uchar>(y, x) = 255;
  std::vector<float> known_x = truth;
  for (size_t i = 0; i < known.size(); ++i)
    if (!known[i])
      for (int c = 0; c < 3; ++c) known_x[c * S * S + i] = 0;  // the hole's content is unknown
  for (bool learn_sigma : {false, true})
    for (bool mmni : {false, true}) {
      const OneImageModel model(truth, S, learn_sigma);
      MmrpOptions o;
      o.steps = 50, o.jump_length = 5, o.resamplings = 3, o.mmni = mmni;
      o.fixed_small_variance = mmni;  // both variances of a fixed-variance model
      RePaintStats stats;
      const std::vector<float> x =
          RePaint(model, known_x, known, MmniPartLabels(hole, {}, 3), o, &stats);
      EXPECT_EQ(stats.model_evaluations, 50 + 9 * 2 * 5);
      double worst = 0;
      for (size_t i = 0; i < x.size(); ++i)
        worst = std::max(worst, double(std::abs(x[i] - truth[i])));
      EXPECT_LT(worst, 1e-4) << "learn_sigma " << learn_sigma << " mmni " << mmni;
    }
}

TEST(MmrpTest, SamplerIsDeterministicForASeed) {
  const int S = 16;
  std::vector<uint8_t> known(S * S, 1);
  cv::Mat hole(S, S, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < S; ++x) known[y * S + x] = 0, hole.at<uchar>(y, x) = 255;
  // A denoiser that is off (eps too small): the result depends on the noise drawn.
  const OneImageModel model(Gradient(S), S, false, 0.7);
  MmrpOptions o;
  o.steps = 20, o.jump_length = 5, o.resamplings = 2;
  const cv::Mat parts = MmniPartLabels(hole, {}, 4);
  const std::vector<float> a = RePaint(model, Gradient(S), known, parts, o);
  const std::vector<float> b = RePaint(model, Gradient(S), known, parts, o);
  EXPECT_EQ(a, b);
  o.seed = 2;
  const std::vector<float> c = RePaint(model, Gradient(S), known, parts, o);
  EXPECT_NE(a, c);
  // The known region is the input's, exactly.
  for (int y = 8; y < S; ++y)
    for (int x = 0; x < S; ++x) EXPECT_EQ(c[y * S + x], Gradient(S)[y * S + x]);
}

// Windows sampled together give what each gives alone with its seed.
TEST(MmrpTest, BatchedSamplesEqualEachAlone) {
  const int S = 16;
  const OneImageModel model(Gradient(S), S, false, 0.7);  // off: the noise drawn shows
  std::vector<RePaintInput> batch(2);
  for (int b = 0; b < 2; ++b) {
    batch[b].known_x = Gradient(S);
    batch[b].known.assign(S * S, 1);
    cv::Mat hole(S, S, CV_8UC1, cv::Scalar(0));
    for (int y = 2 + 5 * b; y < 9 + 5 * b; ++y)
      for (int x = 1; x < 12 + 3 * b; ++x)
        batch[b].known[y * S + x] = 0, hole.at<uchar>(y, x) = 255;
    batch[b].parts = MmniPartLabels(hole, {0.0, 0.3}, 3);
    batch[b].seed = 3 + b;
  }
  MmrpOptions o;
  o.steps = 20, o.jump_length = 5, o.resamplings = 2;
  RePaintStats stats;
  const std::vector<std::vector<float>> together = RePaintBatch(model, batch, o, &stats);
  ASSERT_EQ(together.size(), 2u);
  EXPECT_EQ(stats.model_evaluations, 2 * (20 + 3 * 5));
  for (int b = 0; b < 2; ++b) {
    o.seed = batch[b].seed;
    EXPECT_EQ(together[b], RePaint(model, batch[b].known_x, batch[b].known, batch[b].parts, o))
        << "image " << b;
  }
  EXPECT_NE(together[0], together[1]);
}

// A fill sampled at a quarter of the window's size, merged into a window whose known texture has
// fine stripes and noise: the merge must take the low-frequency step away without carrying the
// texture's detail into the hole (an edge-following propagation of the residual drew streaks).
TEST(MmrpTest, MergeCarriesNoTextureDetailIntoTheHole) {
  const int W = 256, S = 64;
  cv::Mat truth(W, W, CV_32FC3);
  cv::RNG rng(7);
  for (int y = 0; y < W; ++y)
    for (int x = 0; x < W; ++x) {
      const float detail = (x % 4 < 2 ? 30.f : -30.f) + float(rng.gaussian(10));
      truth.at<cv::Vec3f>(y, x) =
          cv::Vec3f(60 + 0.3f * x, 90 + 0.2f * y, 120) + cv::Vec3f::all(detail);
    }
  cv::Mat image, known(W, W, CV_8UC1, cv::Scalar(255));
  truth.convertTo(image, CV_8UC3);
  const cv::Rect hole(64, 72, 128, 112);
  known(hole).setTo(0);
  cv::Mat sampled;  // the ideal fill at the model's size: the truth reduced
  cv::resize(truth, sampled, cv::Size(S, S), 0, 0, cv::INTER_AREA);
  const cv::Mat merged = MergeEnlargedFill(image, known, sampled);
  cv::Mat enlarged, smooth_truth;
  cv::resize(sampled, enlarged, cv::Size(W, W), 0, 0, cv::INTER_LINEAR);
  cv::GaussianBlur(truth, smooth_truth, cv::Size(), 3);
  // Inside the hole: the correction added to the enlarged fill is smooth, and the result is the
  // truth's low frequencies.
  cv::Scalar correction_mean, correction_deviation;
  const cv::Rect inner(hole.x + 8, hole.y + 8, hole.width - 16, hole.height - 16);
  cv::meanStdDev(merged(inner) - enlarged(inner), correction_mean, correction_deviation);
  for (int c = 0; c < 3; ++c) EXPECT_LT(correction_deviation[c], 1.5) << "channel " << c;
  cv::Mat error;
  cv::absdiff(merged(hole), smooth_truth(hole), error);
  const cv::Scalar mean_error = cv::mean(error);
  for (int c = 0; c < 3; ++c) EXPECT_LT(mean_error[c], 3.0) << "channel " << c;
  // At the border, the fill meets the known texture's local mean: no step.
  const cv::Rect inside_ring(hole.x, hole.y + 8, 2, hole.height - 16);
  const cv::Rect outside_ring(hole.x - 4, hole.y + 8, 4, hole.height - 16);
  const cv::Scalar in = cv::mean(merged(inside_ring)), out = cv::mean(truth(outside_ring));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(in[c], out[c], 3.0) << "channel " << c;
}

// A 32x32 image with a 10x10 hole in `dir`: the arguments of `twintex inpaint` for it, writing
// DIR/out.png.
std::string WriteSmallHole(const std::filesystem::path& dir) {
  cv::Mat image(32, 32, CV_8UC3, cv::Scalar(90, 120, 150)), mask(32, 32, CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(8, 8, 10, 10)).setTo(0);
  cv::imwrite((dir / "image.png").string(), image);
  cv::imwrite((dir / "mask.png").string(), mask);
  return "inpaint --image " + (dir / "image.png").string() + " --mask " +
         (dir / "mask.png").string() + " --out " + (dir / "out.png").string();
}

TEST(MmrpTest, BackendNeedsLibtorchOrSaysSo) {
  InpaintOptions o;
  o.backend = InpaintBackend::kMmrp;
  if (MmrpAvailable()) {
    EXPECT_EQ(o.Check(), "");
  } else {
    EXPECT_NE(o.Check().find("libtorch"), std::string::npos) << o.Check();
  }
  test::TempDir dir;
  const std::string inpaint_args = WriteSmallHole(dir.path());
  const test::CommandResult r =
      test::RunCli(inpaint_args + " --backend mmrp --model " + (dir / "missing.pt").string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(MmrpAvailable() ? "missing.pt" : "libtorch"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.png"));
}

// Whether libtorch is mapped into this process (/proc/self/maps).
bool LibtorchMapped() {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line))
    if (line.find("libtorch_cpu") != std::string::npos) return true;
  return false;
}

// libtorch is loaded with the first model, not with the program (each command paid 0.5 s and
// 170 MB for it at start); without its module, the backend is refused saying where it looked.
TEST(MmrpTest, LibtorchIsLoadedOnlyForAModel) {
  if (!MmrpAvailable()) GTEST_SKIP() << "built without libtorch";
  EXPECT_FALSE(LibtorchMapped());
  InpaintOptions o;
  o.backend = InpaintBackend::kMmrp;
  EXPECT_EQ(o.Check(), "");
  EXPECT_FALSE(LibtorchMapped());
  const std::shared_ptr<const EpsModel> model = LoadMmrpModel(MmrpModelPath(o.mmrp));
  EXPECT_GT(model->info().image_size, 0);
  EXPECT_TRUE(LibtorchMapped());

  ASSERT_EQ(setenv("TWINTEX_TORCH_MODULE", "/nonexistent/libtwintex_torch.so", 1), 0);
  EXPECT_FALSE(MmrpAvailable());
  EXPECT_NE(o.Check().find("TWINTEX_TORCH_MODULE"), std::string::npos) << o.Check();
  test::TempDir dir;
  const std::string inpaint_args = WriteSmallHole(dir.path());
  const test::CommandResult r = test::RunCli(inpaint_args + " --backend mmrp");
  unsetenv("TWINTEX_TORCH_MODULE");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/libtwintex_torch.so"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.png"));
}

// A guided-diffusion-format checkpoint (random weights, learned sigma, attention, up/down
// ResBlocks), made here with python/, converted by python/convert_guided_diffusion.py and run
// through the C++ sampler.
TEST(MmrpTest, ConvertedGuidedDiffusionCheckpointRunsInTheSampler) {
  if (!MmrpAvailable()) GTEST_SKIP() << "built without libtorch";
  if (std::system("/usr/bin/python3 -c 'import torch' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-torch not installed";
  test::TempDir dir;
  const std::string python = std::string(TWINTEX_SOURCE_DIR) + "/python";
  const std::string make =
      "cd " + python +
      " && /usr/bin/python3 -c \"import torch; from mmrp.unet import UNetConfig, UNetModel; "
      "torch.manual_seed(3); m = UNetModel(UNetConfig(image_size=32, model_channels=32, "
      "channel_mult=[1, 2], attention_ds=[2], num_head_channels=16, learn_sigma=True, "
      "resblock_updown=True)); [torch.nn.init.normal_(p, std=0.02) for p in m.parameters()]; "
      "torch.save(m.state_dict(), '" +
      (dir / "tiny.pt").string() + "')\"";
  ASSERT_EQ(std::system(make.c_str()), 0);
  const std::string convert = "/usr/bin/python3 " + python + "/convert_guided_diffusion.py " +
                              (dir / "tiny.pt").string() + " " + (dir / "tiny_ts.pt").string() +
                              " --image_size 32 --num_channels 32 --channel_mult 1,2 "
                              "--attention_resolutions 16 --num_head_channels 16 "
                              "--learn_sigma True --resblock_updown True > /dev/null";
  ASSERT_EQ(std::system(convert.c_str()), 0);
  // A wrong architecture is refused by name.
  const std::string wrong = "/usr/bin/python3 " + python + "/convert_guided_diffusion.py " +
                            (dir / "tiny.pt").string() + " " + (dir / "wrong.pt").string() +
                            " --image_size 32 --num_channels 64 --channel_mult 1,2 "
                            "> /dev/null 2>&1";
  EXPECT_NE(std::system(wrong.c_str()), 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "wrong.pt"));

  const std::shared_ptr<const EpsModel> model = LoadMmrpModel((dir / "tiny_ts.pt").string());
  EXPECT_EQ(model->info().image_size, 32);
  EXPECT_TRUE(model->info().learn_sigma);
  // The C++ evaluation equals PyTorch's of the converted module, channel for channel.
  const std::string reference =
      "cd " + python + " && /usr/bin/python3 -c \"import torch; m = torch.jit.load('" +
      (dir / "tiny_ts.pt").string() +
      "'); x = torch.sin(torch.arange(3 * 32 * 32, dtype=torch.float32) * 0.37).reshape(1, 3, "
      "32, 32); m(x, torch.tensor([321.0])).detach().numpy().astype('float32').tofile('" +
      (dir / "eps.f32").string() + "')\"";
  ASSERT_EQ(std::system(reference.c_str()), 0);
  const std::string bytes = test::ReadText(dir / "eps.f32");
  ASSERT_EQ(bytes.size(), 6 * 32 * 32 * sizeof(float));
  std::vector<float> x(3 * 32 * 32), eps, v;
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(float(i) * 0.37f);
  model->Predict(x, 321, &eps, &v);
  ASSERT_EQ(eps.size(), x.size());
  ASSERT_EQ(v.size(), x.size());
  const float* want = reinterpret_cast<const float*>(bytes.data());
  double worst = 0;
  for (size_t i = 0; i < x.size(); ++i)
    worst = std::max(
        {worst, double(std::abs(eps[i] - want[i])), double(std::abs(v[i] - want[x.size() + i]))});
  EXPECT_LT(worst, 1e-4);
  cv::Mat image(48, 70, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(image, image, cv::Size(7, 7), 2);
  cv::Mat hole(image.size(), CV_8UC1, cv::Scalar(0));
  hole(cv::Rect(20, 10, 30, 25)).setTo(255);
  hole(cv::Rect(2, 40, 4, 4)).setTo(255);
  MmrpOptions o;
  o.model = (dir / "tiny_ts.pt").string();
  o.steps = 10, o.jump_length = 3, o.resamplings = 2;
  MmrpReport report;
  const cv::Mat a = InpaintMmrp(image, hole == 0, hole, {}, o, &report);
  const cv::Mat b = InpaintMmrp(image, hole == 0, hole, {}, o);
  EXPECT_GE(report.windows, 1);
  EXPECT_GT(report.max_downscale, 1.0);  // the 30 x 25 hole with context exceeds 32 px
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "not deterministic";
  cv::Mat diff;
  cv::absdiff(a, image, diff);
  std::vector<cv::Mat> channels;
  cv::split(diff, channels);
  const cv::Mat diff_gray = cv::max(cv::max(channels[0], channels[1]), channels[2]);
  double outside = 0;
  cv::minMaxLoc(diff_gray, nullptr, &outside, nullptr, nullptr, hole == 0);
  EXPECT_EQ(outside, 0) << "changed outside the hole";
  EXPECT_GT(cv::countNonZero(diff_gray & hole), 0) << "nothing filled";
}

// python/train_mmrp.py trains on a folder of images and exports what the sampler loads, with its
// provenance inside.
TEST(MmrpTest, TrainingScriptExportsAModelTheSamplerRuns) {
  if (!MmrpAvailable()) GTEST_SKIP() << "built without libtorch";
  if (std::system("/usr/bin/python3 -c 'import torch, PIL, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-torch, -pil or -numpy not installed";
  test::TempDir dir;
  std::filesystem::create_directories(dir / "data");
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir / "data" / ("facade" + std::to_string(i) + ".png")).string(),
                test::LatticeFacade(120 + 20 * i, 100));
  const std::string train = "/usr/bin/python3 " + std::string(TWINTEX_SOURCE_DIR) +
                            "/python/train_mmrp.py --data " + (dir / "data").string() + " --out " +
                            (dir / "m.pt").string() +
                            " --size 32 --channels 32 --channel-mult 1,2 --attention-ds 2 "
                            "--iterations 3 --batch 2 --threads 1 > /dev/null";
  ASSERT_EQ(std::system(train.c_str()), 0);
  const std::shared_ptr<const EpsModel> model = LoadMmrpModel((dir / "m.pt").string());
  EXPECT_EQ(model->info().image_size, 32);
  EXPECT_FALSE(model->info().learn_sigma);
  const cv::Mat image = test::LatticeFacade(64, 64);
  cv::Mat hole(image.size(), CV_8UC1, cv::Scalar(0));
  hole(cv::Rect(20, 20, 12, 12)).setTo(255);
  MmrpOptions o;
  o.model = (dir / "m.pt").string();
  o.steps = 4, o.resamplings = 1;
  const cv::Mat out = InpaintMmrp(image, hole == 0, hole, {}, o);
  cv::Mat same;
  cv::compare(out, image, same, cv::CMP_EQ);
  cv::cvtColor(same, same, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero((same != 255) & (hole == 0)), 0);
  // Not a libtorch file at all: refused by name.
  test::WriteText(dir / "bad.pt", "not a model");
  try {
    LoadMmrpModel((dir / "bad.pt").string());
    ADD_FAILURE() << "a text file loaded as a model";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("bad.pt"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace twintex
