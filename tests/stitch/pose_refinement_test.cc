#include "twintex/stitch/pose_refinement.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "test_util.h"
#include "twintex/scene/scene_loader.h"

namespace twintex {
namespace {

struct Pose {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

// The true poses a synthetic scene was rendered with (world frame).
std::map<std::string, Pose> TruePoses(const std::filesystem::path& dir) {
  const auto views =
      nlohmann::json::parse(test::ReadText(dir / "gt" / "photometric.json"))["views"];
  std::map<std::string, Pose> out;
  for (auto it = views.begin(); it != views.end(); ++it) {
    const auto& q = it.value()["true_pose"]["qvec"];
    const auto& t = it.value()["true_pose"]["tvec"];
    out[it.key()] = {Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix(),
                     Eigen::Vector3d(t[0], t[1], t[2])};
  }
  return out;
}

// Median image distance (px) between where `view`'s pose and the true pose put the proxy's
// vertices (those in front of the camera and inside the photo).
double MedianReprojectionError(const Scene& scene, const View& view, const Pose& truth) {
  const Camera& camera = scene.CameraOf(view);
  const Eigen::Vector3d t = scene.WorldTranslation(view);
  std::vector<double> d;
  for (const Eigen::Vector3d& local : scene.mesh->vertices) {
    const Eigen::Vector3d X = local + scene.origin;
    const Eigen::Vector3d a = view.R * X + t, b = truth.R * X + truth.t;
    if (a.z() < 0.1 || b.z() < 0.1) continue;
    const Eigen::Vector2d pa = camera.ImgFromCam(a.head<2>() / a.z());
    const Eigen::Vector2d pb = camera.ImgFromCam(b.head<2>() / b.z());
    if (pb.x() < 0 || pb.y() < 0 || pb.x() >= camera.width || pb.y() >= camera.height) continue;
    d.push_back((pa - pb).norm());
  }
  if (d.empty()) return -1;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

struct Refined {
  std::vector<PoseRefinement> results;
  std::vector<double> before, after;  // per accepted view
  size_t views = 0;
  size_t decodes = 0, cached_full = 0;  // photo decodes; photos the cache then holds at full size
};

Refined RefineSynthetic(double noise_deg, double noise_dist, double proxy_error = 0,
                        bool tie_points = true, int max_side = 2000,
                        size_t photo_budget = size_t(1) << 30) {
  test::TempDir tmp;
  synth::SynthOptions o = test::SmallPreset("building", 800, 600, 12);
  o.pose_noise_deg = noise_deg;
  o.pose_noise_dist = noise_dist;
  o.proxy_error = proxy_error;
  o.proxy_tilt_deg = proxy_error > 0 ? 1 : 0;
  o.supersampling = 1;
  synth::WriteSynthScene(o, tmp.path());
  Scene scene = LoadScene(ResolveSceneFolder(tmp.path()));
  const Scene input = scene;
  const auto truth = TruePoses(tmp.path());
  const auto planes = SegmentPlanes(*scene.mesh, EstimateUp(scene));
  const RayCaster occluders(*scene.mesh);
  PhotoCache photos(scene, photo_budget);
  Refined r;
  r.views = scene.views.size();
  PoseRefinementOptions options;
  options.check_tie_points = tie_points;
  options.max_side = max_side;
  r.results = RefinePoses(&scene, planes, occluders, std::vector<bool>(scene.views.size(), false),
                          &photos, EdgeRegistrationOptions(), options);
  r.decodes = photos.decodes();
  for (size_t v = 0; v < scene.views.size(); ++v)
    r.cached_full += photos.Available(v, 1) == PhotoCache::Availability::kCached;
  for (const PoseRefinement& p : r.results) {
    const View& refined = scene.views[p.view_index];
    const View& original = input.views[p.view_index];
    if (!p.accepted) {
      EXPECT_TRUE(refined.R.isApprox(original.R) && refined.t.isApprox(original.t)) << p.view;
      continue;
    }
    r.before.push_back(MedianReprojectionError(input, original, truth.at(p.view)));
    r.after.push_back(MedianReprojectionError(scene, refined, truth.at(p.view)));
  }
  return r;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The synthetic building with the benchmark's calibration error: most photos are refined, and
// those are brought to within a pixel of their true poses.
TEST(PoseRefinementTest, RecoversTheTruePoses) {
  const Refined r = RefineSynthetic(0.3, 0.05);
  ASSERT_EQ(r.results.size(), r.views);
  ASSERT_GE(r.after.size(), r.views / 2);
  const double before = Median(r.before), after = Median(r.after);
  std::cerr << "median reprojection error of the refined photos: " << before << " -> " << after
            << " px (" << r.after.size() << " of " << r.views << " photos refined)\n";
  EXPECT_GT(before, 1.5);  // at 800 px wide, 0.3 degrees is about 4 px
  EXPECT_LT(after, 0.6);
  EXPECT_LT(after, 0.25 * before);
  // Measured over all the proxy's vertices, seen or not: a photo whose error was already small
  // may lose a little where it sees no edge (0.25 px at most here).
  for (size_t k = 0; k < r.after.size(); ++k) EXPECT_LT(r.after[k], r.before[k] + 1.0);
}

// Photos larger than the refinement works at (here 800 px wide, worked at 400): where the
// cache holds them all at full size, they are decoded once at full size, reduced in memory, and
// left there for the planes; with a smaller cache, decoded at the refinement's reduction. Both
// recover the poses alike.
TEST(PoseRefinementTest, ReducedPhotosComeFromTheFullSizeOnesTheCacheKeeps) {
  const Refined kept = RefineSynthetic(0.3, 0.05, 0, true, 400);
  const Refined decoded = RefineSynthetic(0.3, 0.05, 0, true, 400, 800 * 600 * 3 * 2);
  for (const Refined* r : {&kept, &decoded}) {
    std::cerr << (r == &kept ? "kept: " : "decoded: ") << r->after.size() << " refined, "
              << Median(r->before) << " -> " << Median(r->after) << " px\n";
    ASSERT_EQ(r->results.size(), r->views);
    ASSERT_GE(r->after.size(), r->views / 3);
    EXPECT_LT(Median(r->after), 0.4 * Median(r->before));  // 2.6 -> 0.8 px at half size
    EXPECT_EQ(r->decodes, r->views);
    for (const PoseRefinement& p : r->results) EXPECT_EQ(p.reduction, 2);
  }
  EXPECT_EQ(kept.cached_full, kept.views);
  EXPECT_EQ(decoded.cached_full, 0u);
  EXPECT_LE(std::abs(double(kept.after.size()) - double(decoded.after.size())), 1.0);
  EXPECT_LT(std::abs(Median(kept.after) - Median(decoded.after)), 0.2);
}

// Poses that already agree with the edges stay where they are.
TEST(PoseRefinementTest, KeepsCorrectPoses) {
  const Refined r = RefineSynthetic(0, 0);
  for (size_t k = 0; k < r.after.size(); ++k) EXPECT_LT(r.after[k], 0.5);
  for (const PoseRefinement& p : r.results)
    if (p.accepted) {
      EXPECT_LT(p.shift_px, 0.6) << p.view;
    }
}

// Exact photos and a proxy 0.15 m off (a modelled proxy): a photo pulled onto the proxy's
// edges would leave where its own tie points put it; every such refinement is refused.
TEST(PoseRefinementTest, TiePointsRefuseAPullOntoAProxyThatIsOff) {
  const Refined r = RefineSynthetic(0, 0, 0.15);
  // The photos the edge criteria alone would move (checked against their tie points): all of
  // them, exact as they are, refused.
  size_t checked = 0;
  for (const PoseRefinement& p : r.results) {
    if (p.tie_points == 0) continue;
    ++checked;
    EXPECT_TRUE(p.refused_by_tie_points) << p.view;
    EXPECT_FALSE(p.accepted) << p.view;
    EXPECT_GT(p.tie_error_after_px, p.tie_error_before_px + 0.5) << p.view;
  }
  EXPECT_GE(checked, 1u);
  EXPECT_TRUE(r.after.empty());
}

// Per plane, the agreeing share of its boundary's clearly seen length over all photos (NaN
// where no photo saw it clearly), as RefineScenePoses sums it.
std::map<int, double> BoundaryAgreement(const Refined& r) {
  std::map<int, std::pair<double, double>> sums;
  for (const PoseRefinement& p : r.results)
    for (const PoseRefinement::PlaneEdges& e : p.plane_edges)
      sums[e.plane].first += e.informative, sums[e.plane].second += e.agreeing;
  std::map<int, double> out;
  for (const auto& [plane, s] : sums)
    if (s.first > 0) out[plane] = s.second / s.first;
  return out;
}

// The share of the planes' boundary length that agrees: with an exact proxy, and with noisy
// poses once refined, most of it; with exact photos and a proxy 0.15 m off (walls moved along
// their normals and tilted, as modelled proxies are), little.
TEST(PoseRefinementTest, BoundaryAgreementTellsAProxyThatIsOffFromOneThatFits) {
  auto confirmed_share = [](const std::map<int, double>& agreement) {
    size_t confirmed = 0;
    for (const auto& [plane, a] : agreement) confirmed += a >= 0.5;
    return agreement.empty() ? 0.0 : double(confirmed) / agreement.size();
  };
  const std::map<int, double> exact = BoundaryAgreement(RefineSynthetic(0, 0));
  const std::map<int, double> noisy = BoundaryAgreement(RefineSynthetic(0.3, 0.05));
  const std::map<int, double> off = BoundaryAgreement(RefineSynthetic(0, 0, 0.15));
  std::cerr << "planes confirmed: exact " << confirmed_share(exact) << " of " << exact.size()
            << ", noisy poses refined " << confirmed_share(noisy) << " of " << noisy.size()
            << ", proxy off " << confirmed_share(off) << " of " << off.size() << "\n";
  for (const auto* a : {&exact, &noisy, &off}) EXPECT_GE(a->size(), 5u);
  EXPECT_GE(confirmed_share(exact), 0.7);
  EXPECT_GE(confirmed_share(noisy), 0.6);
  EXPECT_LE(confirmed_share(off), 0.4);
}

TEST(PoseRefinementTest, OptionsCheck) {
  PoseRefinementOptions o;
  EXPECT_EQ(o.Check(), "");
  o.min_agreement = 1.5;
  EXPECT_NE(o.Check(), "");
  o = {};
  o.passes = 0;
  EXPECT_NE(o.Check(), "");
}

}  // namespace
}  // namespace twintex
