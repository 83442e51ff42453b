#include "twintex/synth/synth_scene.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_util.h"
#include "twintex/eval/image_metrics.h"
#include "twintex/io/mesh_io.h"
#include "twintex/io/model_io.h"
#include "twintex/render/renderer.h"
#include "twintex/scene/scene_loader.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

// Renders gt/ from every camera of a synthetic scene with its recorded photometric effects.
std::vector<double> GroundTruthPsnr(const fs::path& dir) {
  const Scene scene = LoadScene(ResolveSceneFolder(dir));
  const nlohmann::json photo =
      nlohmann::json::parse(test::ReadText(dir / "gt" / "photometric.json"));
  const nlohmann::json params = nlohmann::json::parse(test::ReadText(dir / "scene.json"));
  const TexturedModel truth = ReadTexturedObj(dir / "gt" / "truth.obj");
  const Renderer renderer(truth);
  const bool has_car = fs::exists(dir / "gt" / "moving_car.obj");
  const TexturedModel car =
      has_car ? ReadTexturedObj(dir / "gt" / "moving_car.obj") : TexturedModel();
  std::vector<double> psnr;
  for (const View& v : scene.views) {
    const auto& pv = photo["views"][v.name];
    std::vector<const Renderer*> layers = {&renderer};
    std::unique_ptr<Renderer> car_renderer;
    if (pv.contains("moving_car")) {
      TexturedModel placed = car;
      const double h = pv["moving_car"]["heading"];
      const Eigen::Matrix3d R = Eigen::AngleAxisd(h, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector3d p(pv["moving_car"]["position"][0], pv["moving_car"]["position"][1], 0);
      for (auto& x : placed.mesh.vertices) x = R * x + p;
      car_renderer = std::make_unique<Renderer>(placed);
      layers.push_back(car_renderer.get());
    }
    RenderOptions ro;
    ro.supersampling = params["supersampling"];
    RenderResult r = RenderLayers(layers, scene.CameraOf(v), v, scene.origin, ro);
    const Camera& cam = scene.CameraOf(v);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const float cov = r.coverage.at<float>(y, x);
        const Eigen::Vector3d d =
            v.R.transpose() * Eigen::Vector3d((x + 0.5 - cam.PrincipalX()) / cam.FocalX(),
                                              (y + 0.5 - cam.PrincipalY()) / cam.FocalY(), 1);
        r.color.at<cv::Vec3f>(y, x) += synth::SkyColor(d) * (1 - cov);
      }
    synth::Photometric p;
    p.exposure = pv["exposure"];
    for (int c = 0; c < 3; ++c) p.white_balance[c] = pv["white_balance_bgr"][c];
    const cv::Mat rendered = ToBgr8(synth::ApplyPhotometric(r.color, p, photo["vignetting"]));
    const cv::Mat image = cv::imread(v.image_path.string());
    psnr.push_back(Psnr(rendered, image));
  }
  return psnr;
}

// Acceptance (#3): generator and renderer agree, PSNR >= 35 dB on every photo.
TEST(SynthSceneTest, GroundTruthReproducesEveryPhoto) {
  for (const std::string preset : {"facade", "building"}) {
    test::TempDir tmp;
    const synth::SynthOptions o = test::SmallPreset(preset, 320, 240, preset == "facade" ? 6 : 10);
    WriteSynthScene(o, tmp.path());
    const auto psnr = GroundTruthPsnr(tmp.path());
    ASSERT_EQ(psnr.size(), static_cast<size_t>(o.views));
    for (size_t i = 0; i < psnr.size(); ++i) EXPECT_GE(psnr[i], 35.0) << preset << " view " << i;
    std::printf("%s: gt reproduces photos at PSNR %.1f..%.1f dB\n", preset.c_str(),
                *std::min_element(psnr.begin(), psnr.end()),
                *std::max_element(psnr.begin(), psnr.end()));
  }
}

TEST(SynthSceneTest, WritesEverythingTheIssueLists) {
  test::TempDir tmp;
  synth::SynthOptions o = test::SmallPreset("building", 160, 120, 10);
  o.pose_noise_deg = 0.3;
  o.pose_noise_dist = 0.05;
  WriteSynthScene(o, tmp.path());
  for (const char* f :
       {"images/0000.jpg", "sparse/cameras.txt", "sparse/images.txt", "sparse/points3D.txt",
        "cams/0000.cam", "proxy.ply", "gt/truth.obj", "gt/moving_car.obj", "gt/photometric.json",
        "gt/planes.json", "holdout.txt", "scene.json"})
    EXPECT_TRUE(fs::exists(tmp / f)) << f;
  const PolygonMesh proxy = ReadMesh(tmp / "proxy.ply");
  EXPECT_GE(proxy.NumFaces(), 18u);
  EXPECT_LE(proxy.NumFaces(), 24u);
  // The proxy differs from the truth: walls with recessed windows and balconies do not coincide
  // everywhere, roofs and the ground nearly do.
  const auto planes = nlohmann::json::parse(test::ReadText(tmp / "gt" / "planes.json"))["planes"];
  ASSERT_EQ(planes.size(), proxy.NumFaces());
  int walls_with_detail = 0;
  double seen_total = 0, mask_total = 0;
  for (const auto& p : planes) {
    const double f = p["coincident_fraction"];
    if (std::string(p["name"]).find("wall") != std::string::npos && f > 0.3 && f < 0.97)
      ++walls_with_detail;
    const cv::Mat mask =
        cv::imread((tmp / "gt" / std::string(p["mask"])).string(), cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(mask.cols, p["width"].get<int>());
    // What the input photos see of it: part of the mask, as planes.json says.
    const cv::Mat seen =
        cv::imread((tmp / "gt" / std::string(p["seen"])).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(seen.size(), mask.size());
    EXPECT_EQ(cv::countNonZero(seen & ~mask), 0);
    if (cv::countNonZero(mask) > 0) {
      EXPECT_NEAR(p["seen_fraction"].get<double>(),
                  double(cv::countNonZero(seen)) / cv::countNonZero(mask), 1e-9);
    }
    seen_total += cv::countNonZero(seen), mask_total += cv::countNonZero(mask);
  }
  EXPECT_GE(walls_with_detail, 8);
  // Nine input photos see much of the building, not all of it (walls facing away, parts behind
  // trees and other walls).
  EXPECT_GT(seen_total, 0.3 * mask_total);
  EXPECT_LT(seen_total, 0.99 * mask_total);
  // The written calibration is perturbed by about the requested amount.
  const Scene s = LoadScene(ResolveSceneFolder(tmp.path()));
  const auto photo = nlohmann::json::parse(test::ReadText(tmp / "gt" / "photometric.json"));
  double angle_sum = 0;
  for (const View& v : s.views) {
    const auto& q = photo["views"][v.name]["true_pose"]["qvec"];
    const Eigen::Matrix3d R_true = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
    angle_sum += Eigen::AngleAxisd(R_true * v.R.transpose()).angle() * 180 / M_PI;
  }
  const double mean_angle = angle_sum / s.views.size();
  EXPECT_GT(mean_angle, 0.05);
  EXPECT_LT(mean_angle, 1.0);
  EXPECT_GT(s.points3d.size(), 200u);
  // Holdout: about 10 %.
  const std::string holdout = test::ReadText(tmp / "holdout.txt");
  EXPECT_EQ(std::count(holdout.begin(), holdout.end(), '\n'), 1);
}

// With a proxy that is off, a plane's gt mask still keeps the wall it models (seen
// orthographically), not just the strip where the true and the written plane cross: about what
// the exact proxy's mask keeps, so that the truth's lines can be measured there.
TEST(SynthSceneTest, ProxyErrorKeepsTheModelledWallInTheMask) {
  test::TempDir tmp;
  synth::SynthOptions o = test::SmallPreset("building", 160, 120, 6);
  WriteSynthScene(o, tmp / "exact");
  o.proxy_error = 0.15;
  o.proxy_tilt_deg = 1;
  WriteSynthScene(o, tmp / "off");
  const auto read = [&](const char* name) {
    return nlohmann::json::parse(test::ReadText(tmp / name / "gt" / "planes.json"))["planes"];
  };
  const auto exact = read("exact"), off = read("off");
  ASSERT_EQ(exact.size(), off.size());
  EXPECT_NE(test::ReadText(tmp / "exact" / "proxy.ply"), test::ReadText(tmp / "off" / "proxy.ply"));
  int walls = 0;
  for (size_t k = 0; k < exact.size(); ++k) {
    const double e = exact[k]["coincident_fraction"], f = off[k]["coincident_fraction"];
    if (std::string(exact[k]["name"]).find("wall") == std::string::npos || e < 0.3) continue;
    ++walls;
    EXPECT_GT(f, 0.8 * e) << exact[k]["name"];
    const cv::Mat mask = cv::imread((tmp / "off" / "gt" / std::string(off[k]["mask"])).string(),
                                    cv::IMREAD_GRAYSCALE),
                  seen = cv::imread((tmp / "off" / "gt" / std::string(off[k]["seen"])).string(),
                                    cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(cv::countNonZero(seen & ~mask), 0);
    EXPECT_GT(cv::countNonZero(seen), 0) << exact[k]["name"];
  }
  EXPECT_GE(walls, 8);
}

TEST(SynthSceneTest, SameSeedSameBytes) {
  test::TempDir tmp;
  synth::SynthOptions o = test::SmallPreset("facade", 160, 120, 3);
  WriteSynthScene(o, tmp / "a");
  WriteSynthScene(o, tmp / "b");
  for (const char* f :
       {"images/0000.jpg", "images/0002.jpg", "sparse/points3D.txt", "proxy.ply",
        "gt/truth_atlas_20.png", "gt/planes/000.png", "gt/photometric.json", "scene.json"})
    EXPECT_EQ(test::ReadText(tmp / "a" / f), test::ReadText(tmp / "b" / f)) << f;
  o.seed = 2;
  WriteSynthScene(o, tmp / "c");
  EXPECT_NE(test::ReadText(tmp / "a" / "images/0000.jpg"),
            test::ReadText(tmp / "c" / "images/0000.jpg"));
}

}  // namespace
}  // namespace twintex
