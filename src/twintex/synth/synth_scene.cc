#include "twintex/synth/synth_scene.h"

#include <fmt/format.h>
#include <fmt/os.h>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <chrono>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "twintex/core/polygon2.h"
#include "twintex/core/progress.h"
#include "twintex/eval/evaluate.h"
#include "twintex/io/camera_files_io.h"
#include "twintex/io/colmap_io.h"
#include "twintex/io/mesh_io.h"
#include "twintex/io/model_io.h"
#include "twintex/render/orthographic.h"
#include "twintex/render/renderer.h"
#include "twintex/scene/scene.h"
#include "twintex/synth/random.h"
#include "twintex/synth/world.h"

namespace twintex::synth {
namespace fs = std::filesystem;
using Vec3 = Eigen::Vector3d;
namespace {

double Gaussian(std::mt19937& rng) {
  // Box-Muller on our own uniforms (deterministic across standard libraries).
  const double u1 = std::max(1e-12, Uniform(rng, 0, 1)), u2 = Uniform(rng, 0, 1);
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

View LookAt(const Vec3& C, const Vec3& target, uint32_t id, const std::string& name) {
  const Vec3 z = (target - C).normalized();
  Vec3 x = z.cross(Vec3::UnitZ());
  if (x.norm() < 1e-6) x = Vec3::UnitX();
  x.normalize();
  const Vec3 y = z.cross(x);
  View v;
  v.id = id;
  v.name = name;
  v.camera_id = 1;
  v.R.row(0) = x;
  v.R.row(1) = y;
  v.R.row(2) = z;
  v.t = -v.R * C;
  return v;
}

// Camera centres and targets for the preset: oblique drone orbits at three altitudes, per-wall
// drone views, and ground-level views in front of the front walls.
std::vector<View> MakeViews(const SynthOptions& o, const World& w,
                            const std::vector<BuildingSpec>& specs, std::mt19937& rng) {
  std::vector<View> views;
  const BoundingBox& b = w.building_bounds;
  const Vec3 c = b.Center();
  const double H = b.max.z();
  auto add = [&](const Vec3& C, const Vec3& t) {
    views.push_back(LookAt(C, t, static_cast<uint32_t>(views.size() + 1),
                           fmt::format("{:04d}.jpg", views.size())));
  };
  auto target = [&](const Vec3& base, double spread) {
    return Vec3(base + Vec3(Uniform(rng, -spread, spread), Uniform(rng, -spread, spread),
                            Uniform(rng, -spread / 2, spread / 2)));
  };
  if (o.preset == "facade") {
    // An arc in front of the front wall of the first building.
    const BuildingSpec& s = specs[0];
    const Eigen::Matrix3d R = Eigen::AngleAxisd(s.heading, Vec3::UnitZ()).toRotationMatrix();
    const Vec3 x = R * Vec3::UnitX(), n = -(R * Vec3::UnitY());
    const Vec3 mid = Vec3(s.position.x(), s.position.y(), 0) + x * s.width / 2;
    const double wall_h = s.floors * s.floor_height;
    for (int i = 0; i < o.views; ++i) {
      const double a =
          (-50 + 100.0 * i / std::max(1, o.views - 1)) * M_PI / 180 + Uniform(rng, -0.05, 0.05);
      const double dist = s.width * Uniform(rng, 0.9, 1.4);
      const double h = i % 3 == 0 ? 1.6 : i % 3 == 1 ? wall_h * 0.6 : wall_h * 1.3;
      const Vec3 C = mid + dist * (std::cos(a) * n + std::sin(a) * x) + Vec3(0, 0, h);
      add(C, target(mid + Vec3(0, 0, wall_h / 2), 2.0));
    }
    return views;
  }
  if (o.capture == "ground") {
    // Photos from the ground only (1.5-2 m up, around the buildings, looking at their lower
    // floors): the ground is seen at 75-88 degrees from its normal, as on many real captures.
    const double radius = 0.5 * (b.max - b.min).head<2>().norm() + 8;
    for (int i = 0; i < o.views; ++i) {
      const double a = 2 * M_PI * (i + Uniform(rng, -0.3, 0.3)) / o.views;
      const Vec3 C = Vec3(c.x(), c.y(), 0) +
                     Vec3(radius * std::cos(a), radius * std::sin(a), Uniform(rng, 1.5, 2.0));
      add(C, target(Vec3(c.x(), c.y(), H * 0.3), (b.max - b.min).head<2>().norm() * 0.1));
    }
    return views;
  }
  std::vector<const BuildingSpec*> fronts;  // street-facing parts
  for (const BuildingSpec& s : specs)
    if (s.street_front) fronts.push_back(&s);
  const int ground = o.views * 3 / 10, walls = o.preset == "block" ? o.views * 3 / 10 : 0;
  const int orbit = o.views - ground - walls;
  const double radius = 0.5 * (b.max - b.min).head<2>().norm() + (o.preset == "block" ? 20 : 14);
  const double altitudes[3] = {H * 0.8 + 4, H * 1.6 + 8, H * 2.4 + 14};
  for (int i = 0; i < orbit; ++i) {
    const int ring = i % 3;
    const double a = 2 * M_PI * (i + Uniform(rng, -0.3, 0.3)) / orbit;
    const Vec3 C = c + Vec3(radius * std::cos(a), radius * std::sin(a), 0) +
                   Vec3(0, 0, altitudes[ring] - c.z());
    add(C, target(Vec3(c.x(), c.y(), H * 0.4), (b.max - b.min).head<2>().norm() * 0.15));
  }
  for (int i = 0; i < walls; ++i) {
    const BuildingSpec& s = *fronts[i % fronts.size()];
    const Eigen::Matrix3d R = Eigen::AngleAxisd(s.heading, Vec3::UnitZ()).toRotationMatrix();
    const Vec3 x = R * Vec3::UnitX(), n = -(R * Vec3::UnitY());
    const Vec3 mid = Vec3(s.position.x(), s.position.y(), 0) + x * s.width / 2;
    const double h = s.floors * s.floor_height;
    const Vec3 C = mid + n * Uniform(rng, 14, 22) + x * Uniform(rng, -8, 8) +
                   Vec3(0, 0, h + Uniform(rng, 2, 10));
    add(C, target(mid + Vec3(0, 0, h / 2), 1.5));
  }
  for (int i = 0; i < ground; ++i) {
    const BuildingSpec& s = *fronts[i % fronts.size()];
    const Eigen::Matrix3d R = Eigen::AngleAxisd(s.heading, Vec3::UnitZ()).toRotationMatrix();
    const Vec3 x = R * Vec3::UnitX(), n = -(R * Vec3::UnitY());
    const Vec3 base = Vec3(s.position.x(), s.position.y(), 0);
    const double along = s.width * Uniform(rng, -0.2, 1.2);
    const Vec3 C = base + x * along + n * Uniform(rng, 11, 16) + Vec3(0, 0, 1.6);
    add(C, target(base + x * s.width * Uniform(rng, 0.3, 0.7) +
                      Vec3(0, 0, s.floors * s.floor_height * 0.45),
                  1.0));
  }
  return views;
}

// Perturbs a pose: rotation by a random axis-angle of std `deg`, centre by std `dist` per axis.
View Perturb(const View& v, double deg, double dist, std::mt19937& rng) {
  if (deg == 0 && dist == 0) return v;
  const Vec3 axis = Vec3(Gaussian(rng), Gaussian(rng), Gaussian(rng)).normalized();
  const double angle = deg * M_PI / 180 * Gaussian(rng);
  const Vec3 C = v.Center() + dist * Vec3(Gaussian(rng), Gaussian(rng), Gaussian(rng));
  View p = v;
  p.R = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * v.R;
  p.t = -p.R * C;
  return p;
}

// A modelled proxy's error: every plane but the ground moved along its normal by N(0, sigma)
// and tilted by N(0, tilt_deg) degrees about an axis in the plane through its centroid (roofs
// included, so their heights are off too); each corner then moves to the least-squares meeting
// point of its planes (held to its place where fewer than three planes fix it), so the proxy
// stays closed. Bays, balconies, porticos, eaves and cornices are never in the proxy.
PolygonMesh PerturbProxy(const PolygonMesh& proxy, double sigma, double tilt_deg,
                         std::mt19937& rng) {
  const size_t nf = proxy.NumFaces();
  std::vector<Vec3> normal(nf);
  std::vector<double> offset(nf);
  std::vector<std::vector<size_t>> faces_of(proxy.vertices.size());
  for (size_t f = 0; f < nf; ++f) {
    const auto face = proxy.Face(f);
    Vec3 n = proxy.FaceAreaNormal(f).normalized(), c = Vec3::Zero();
    for (uint32_t id : face) c += proxy.vertices[id], faces_of[id].push_back(f);
    c /= double(face.size());
    const int g = proxy.face_group.empty() ? -1 : proxy.face_group[f];
    const bool ground = g >= 0 && proxy.group_names[g] == "ground";
    if (!ground) {
      Vec3 axis(Gaussian(rng), Gaussian(rng), Gaussian(rng));
      axis -= n * axis.dot(n);
      const double shift = sigma * Gaussian(rng), tilt = tilt_deg * M_PI / 180 * Gaussian(rng);
      c += shift * n;
      if (axis.norm() > 1e-9) n = Eigen::AngleAxisd(tilt, axis.normalized()) * n;
    }
    normal[f] = n;
    offset[f] = n.dot(c);
  }
  PolygonMesh out = proxy;
  for (size_t v = 0; v < proxy.vertices.size(); ++v) {
    const double hold = 1e-4;
    Eigen::Matrix3d A = hold * Eigen::Matrix3d::Identity();
    Vec3 b = hold * proxy.vertices[v];
    for (size_t f : faces_of[v]) A += normal[f] * normal[f].transpose(), b += offset[f] * normal[f];
    out.vertices[v] = A.ldlt().solve(b);
  }
  return out;
}

struct PlaneFrame : PlaneRaster {
  std::string name;
  std::vector<Eigen::Vector2d> polygon;  // in (u, -v) metres relative to `corner`
};

PlaneFrame MakePlaneFrame(const PolygonMesh& proxy, size_t f, double texel,
                          const std::string& name) {
  PlaneFrame p;
  p.name = name;
  const auto face = proxy.Face(f);
  p.normal = proxy.FaceAreaNormal(f).normalized();
  if (std::abs(p.normal.z()) < 0.9) {
    p.u = Vec3::UnitZ().cross(p.normal).normalized();  // horizontal, to the right seen from outside
  } else {
    size_t best = 0;  // along the longest boundary edge
    for (size_t i = 0; i < face.size(); ++i)
      if ((proxy.vertices[face[(i + 1) % face.size()]] - proxy.vertices[face[i]]).norm() >
          (proxy.vertices[face[(best + 1) % face.size()]] - proxy.vertices[face[best]]).norm())
        best = i;
    p.u =
        (proxy.vertices[face[(best + 1) % face.size()]] - proxy.vertices[face[best]]).normalized();
  }
  p.v = p.normal.cross(p.u);
  double u0 = 1e30, u1 = -1e30, v0 = 1e30, v1 = -1e30;
  for (uint32_t id : face) {
    const Vec3& x = proxy.vertices[id];
    u0 = std::min(u0, x.dot(p.u));
    u1 = std::max(u1, x.dot(p.u));
    v0 = std::min(v0, x.dot(p.v));
    v1 = std::max(v1, x.dot(p.v));
  }
  p.texel = std::max(texel, std::max(u1 - u0, v1 - v0) / 4096);
  p.width = std::max(1, static_cast<int>(std::ceil((u1 - u0) / p.texel)));
  p.height = std::max(1, static_cast<int>(std::ceil((v1 - v0) / p.texel)));
  const Vec3 any = proxy.vertices[face[0]];
  const double d = any.dot(p.normal);
  p.corner = u0 * p.u + v1 * p.v + d * p.normal;
  for (uint32_t id : face) {
    const Vec3 r = proxy.vertices[id] - p.corner;
    p.polygon.emplace_back(r.dot(p.u), -r.dot(p.v));
  }
  return p;
}

// The plane of face `f` of the true proxy: the plane that the written proxy's face `f` models.
Eigen::Hyperplane<double, 3> ModelledPlane(const PolygonMesh& true_proxy, size_t f) {
  return Eigen::Hyperplane<double, 3>(true_proxy.FaceAreaNormal(f).normalized(),
                                      true_proxy.vertices[true_proxy.Face(f)[0]]);
}

// Ground-truth rectified texture of a proxy plane: an orthographic view of the true buildings
// (no occluders) along the plane normal. Mask: where that view meets the true surface on the
// plane this proxy plane models (`modelled`, within 1 cm) and not inside a solid (ground under a
// house); with an exact proxy the modelled plane is the plane itself. With a proxy that is off,
// this keeps the whole wall (what its texture should show, seen orthographically) instead of
// the strip where the true and the written plane cross, so that its lines can be measured.
// `height`: how far in front of the plane the true surface lies (CV_32F). Returns the number of
// texels inside the polygon.
size_t RenderPlaneTruth(const Renderer& buildings, const PlaneFrame& p,
                        const Eigen::Hyperplane<double, 3>& modelled, cv::Mat* texture,
                        cv::Mat* mask, cv::Mat* height) {
  cv::Mat inside(p.height, p.width, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < p.height; ++r)
    for (int c = 0; c < p.width; ++c)
      if (PointInPolygon(p.polygon, {(c + 0.5) * p.texel, (r + 0.5) * p.texel}))
        inside.at<uchar>(r, c) = 255;
  const double D = 2.5, tol = 0.01;
  const OrthographicResult ortho = RenderOrthographic(buildings, p, D, inside);
  *texture = ortho.color;
  *mask = cv::Mat(p.height, p.width, CV_8UC1, cv::Scalar(0));
  *height = D - ortho.distance;
  const Eigen::Vector3f n = p.normal.cast<float>();
  tbb::parallel_for(0, p.height, [&](int r) {
    for (int c = 0; c < p.width; ++c) {
      if (!ortho.hit.at<uchar>(r, c)) continue;
      const Vec3 surface = p.TexelCenter(c, r) + height->at<float>(r, c) * p.normal;
      if (std::abs(modelled.signedDistance(surface)) > tol) continue;
      const RayHit out = buildings.Trace((surface + 1e-3 * p.normal).cast<float>(), n, 0, 0, 1e4f);
      if (out.hit && out.normal.dot(n) > 0) continue;  // inside a solid
      mask->at<uchar>(r, c) = 255;
    }
  });
  return cv::countNonZero(inside);
}

// The texels of `mask` that at least one of `views` sees: the true surface point in frame, in
// front of the plane, and no static geometry (trees, parked cars, other walls, balconies) on
// the way to the camera. Where none does, no texturing method can show the truth's edges.
cv::Mat SeenMask(const Renderer& world, const PlaneFrame& p, const cv::Mat& mask,
                 const cv::Mat& height, const Camera& camera,
                 const std::vector<const View*>& views) {
  cv::Mat seen(mask.size(), CV_8UC1, cv::Scalar(0));
  tbb::parallel_for(0, mask.rows, [&](int r) {
    for (int c = 0; c < mask.cols; ++c) {
      if (!mask.at<uchar>(r, c)) continue;
      // Just outside the true surface.
      const Vec3 X = p.TexelCenter(c, r) + (height.at<float>(r, c) + 0.015) * p.normal;
      for (const View* v : views) {
        const Vec3 to_camera = v->Center() - X;
        if (to_camera.dot(p.normal) <= 0) continue;
        const auto px = v->Project(camera, X);
        if (!px || px->x() < 0 || px->y() < 0 || px->x() >= camera.width ||
            px->y() >= camera.height)
          continue;
        const float dist = static_cast<float>(to_camera.norm());
        if (world.Trace(X.cast<float>(), (to_camera / dist).cast<float>(), 0, 0, dist).hit)
          continue;
        seen.at<uchar>(r, c) = 255;
        break;
      }
    }
  });
  return seen;
}

nlohmann::json Json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

cv::Vec3f SkyColor(const Vec3& d) {
  const double t = std::clamp(d.normalized().z(), 0.0, 1.0);
  const Vec3 horizon(235, 215, 190), zenith(215, 140, 85);  // BGR
  const Vec3 c = horizon * (1 - std::sqrt(t)) + zenith * std::sqrt(t);
  return cv::Vec3f(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]));
}

cv::Mat ApplyPhotometric(const cv::Mat& img, const Photometric& p, double vignetting) {
  cv::Mat out(img.size(), CV_32FC3);
  const double cx = img.cols / 2.0, cy = img.rows / 2.0, r2max = cx * cx + cy * cy;
  tbb::parallel_for(0, img.rows, [&](int y) {
    for (int x = 0; x < img.cols; ++x) {
      const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
      const double g = p.exposure * (1 - vignetting * (dx * dx + dy * dy) / r2max);
      const cv::Vec3f v = img.at<cv::Vec3f>(y, x);
      out.at<cv::Vec3f>(y, x) = cv::Vec3f(static_cast<float>(v[0] * g * p.white_balance[0]),
                                          static_cast<float>(v[1] * g * p.white_balance[1]),
                                          static_cast<float>(v[2] * g * p.white_balance[2]));
    }
  });
  return out;
}

SynthOptions SynthOptions::ForPreset(const std::string& preset) {
  SynthOptions o;
  o.preset = preset;
  if (preset == "facade") {
    o.views = 12;
    o.width = 1600;
    o.height = 1200;
  } else if (preset == "block") {
    o.views = 150;
    o.width = 3000;
    o.height = 2000;
    o.buildings = 8;
    o.facade_texel = 0.03;
  }
  return o;
}

std::string SynthOptions::Check() const {
  if (preset != "facade" && preset != "building" && preset != "block")
    return fmt::format("unknown preset '{}' (facade, building, block)", preset);
  if (capture != "mixed" && capture != "ground")
    return fmt::format("unknown capture '{}' (mixed, ground)", capture);
  // Limits that keep a typo from asking for days of rendering or more memory than a machine has.
  if (width < 32 || height < 32 || width > 16384 || height > 16384 ||
      int64_t(width) * height > (int64_t(64) << 20))
    return fmt::format(
        "image size {}x{}: each side must be 32..16384 and the photo at most 64 "
        "megapixels",
        width, height);
  if (views < 2 || views > 2000) return fmt::format("views {}: must be 2..2000", views);
  if (buildings > 64) return fmt::format("buildings {}: must be 1..64", buildings);
  if (facade_texel < 0.002)
    return fmt::format("facade texel {} m: must be at least 0.002", facade_texel);
  if (pose_noise_deg < 0 || pose_noise_dist < 0 || focal_noise < 0) return "noise must be >= 0";
  if (!(proxy_error >= 0 && proxy_error <= 5) || !(proxy_tilt_deg >= 0 && proxy_tilt_deg <= 20))
    return "proxy error must be 0..5 m and its tilt 0..20 degrees";
  if (buildings < 1) return "need at least one building";
  if (!(facade_texel > 0)) return "facade texel must be positive";
  if (supersampling < 1 || supersampling > 8) return "supersampling must be 1..8";
  if (holdout_fraction < 0 || holdout_fraction >= 1) return "holdout fraction must be in [0, 1)";
  return {};
}

void WriteSynthScene(const SynthOptions& o, const fs::path& dir) {
  auto t0 = std::chrono::steady_clock::now();
  auto lap = [&t0](const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    spdlog::debug("synth: {} took {:.2f} s", stage,
                  std::chrono::duration<double>(now - t0).count());
    t0 = now;
  };
  const std::string problem = o.Check();
  if (!problem.empty()) throw std::invalid_argument("SynthOptions: " + problem);
  std::mt19937 rng(o.seed);
  std::vector<BuildingSpec> specs = o.preset == "facade"     ? OneWallSpec()
                                    : o.preset == "building" ? OneBuildingSpec(rng)
                                                             : BlockSpecs(o.buildings, rng);
  WorldOptions wo;
  wo.facade_texel = o.facade_texel;
  wo.occluders = o.occluders;
  wo.seed = o.seed;
  wo.ground_half_size = o.preset == "block" ? 140 : 60;
  World world = MakeWorld(specs, wo);
  ModelBuilder truth = world.buildings;
  truth.Append(world.occluders);
  // The proxy as written (proxy.ply, gt/planes): with proxy_error, off the true geometry.
  std::mt19937 proxy_rng(o.seed + 29);
  const PolygonMesh written_proxy =
      o.proxy_error > 0 || o.proxy_tilt_deg > 0
          ? PerturbProxy(world.proxy, o.proxy_error, o.proxy_tilt_deg, proxy_rng)
          : world.proxy;

  // Cameras: ~65 degrees horizontal field of view.
  const double f = 0.5 * o.width / std::tan(32.5 * M_PI / 180);
  const Camera camera = Camera::Pinhole(o.width, o.height, f, f, o.width / 2.0, o.height / 2.0);
  std::vector<View> views = MakeViews(o, world, specs, rng);
  const size_t n = views.size();
  std::vector<Photometric> photometric(n);
  std::vector<double> car_s(n);
  for (size_t i = 0; i < n; ++i) {
    photometric[i].exposure = Uniform(rng, 1 - o.exposure_range, 1 + o.exposure_range);
    for (int c = 0; c < 3; ++c)
      photometric[i].white_balance[c] =
          Uniform(rng, 1 - o.white_balance_range, 1 + o.white_balance_range);
    car_s[i] = -0.5 + 2.0 * i / std::max<size_t>(1, n - 1);  // in [0,1] for about half the photos
  }

  fs::create_directories(dir / "images");
  fs::create_directories(dir / "sparse");
  fs::create_directories(dir / "cams");
  fs::create_directories(dir / "gt" / "planes");
  if (o.occluders) fs::create_directories(dir / "gt" / "masks");

  lap("world");
  // Photos.
  const Renderer static_renderer(truth.model());
  lap("BVH");
  {
    Progress progress("synth: photos", n, "views");
    for (size_t i = 0; i < n; ++i) {
      std::vector<const Renderer*> layers = {&static_renderer};
      std::unique_ptr<Renderer> car;
      if (car_s[i] >= 0 && car_s[i] <= 1 && o.occluders) {
        car = std::make_unique<Renderer>(PlaceMovingCar(world.moving_car, car_s[i]).model());
        layers.push_back(car.get());
      }
      RenderOptions ro;
      ro.supersampling = o.supersampling;
      RenderResult r = RenderLayers(layers, camera, views[i], Vec3::Zero(), ro);
      // gt/masks: the moving car's pixels black (COLMAP's mask convention, NAME.png), grown by
      // 2 px as a segmentation would be, for `--masks` (docs/masks.md).
      cv::Mat usable(o.height, o.width, CV_8UC1, cv::Scalar(255));
      if (car) {
        RenderOptions single;
        single.supersampling = 1;
        const RenderResult alone =
            RenderLayers({car.get()}, camera, views[i], Vec3::Zero(), single);
        const cv::Mat front =
            (alone.depth > 0) & (alone.depth <= r.depth * 1.0001f + 1e-6f) & (r.depth > 0);
        cv::Mat grown;
        cv::dilate(front, grown, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
        usable.setTo(0, grown);
      }
      if (o.occluders &&
          !cv::imwrite((dir / "gt" / "masks" / (views[i].name + ".png")).string(), usable))
        throw std::runtime_error("cannot write the mask of " + views[i].name);
      // Sky behind everything not covered.
      const Eigen::Matrix3d Rt = views[i].R.transpose();
      tbb::parallel_for(0, o.height, [&](int y) {
        for (int x = 0; x < o.width; ++x) {
          const float cov = r.coverage.at<float>(y, x);
          if (cov >= 1) continue;
          const Vec3 d = Rt * Vec3((x + 0.5 - camera.PrincipalX()) / f,
                                   (y + 0.5 - camera.PrincipalY()) / f, 1);
          r.color.at<cv::Vec3f>(y, x) += SkyColor(d) * (1 - cov);
        }
      });
      cv::Mat photo = ApplyPhotometric(r.color, photometric[i], o.vignetting);
      // Sensor noise, one generator per row (deterministic whatever the thread count).
      cv::Mat photo8(photo.size(), CV_8UC3);
      tbb::parallel_for(0, o.height, [&](int y) {
        cv::RNG row_rng(((o.seed * 1000003ull + i) << 16) ^ static_cast<uint64_t>(y));
        cv::Mat noise(1, o.width, CV_32FC3);
        row_rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
        cv::Mat row = photo.row(y) + noise;
        row.convertTo(photo8.row(y), CV_8UC3);
      });
      if (!cv::imwrite((dir / "images" / views[i].name).string(), photo8,
                       {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality}))
        throw std::runtime_error("cannot write " + views[i].name);
      progress.Step();
    }
  }

  lap("photos");
  // Sparse points: samples of the true building surfaces, observed where visible.
  Scene scene;
  std::vector<View> written(n);
  std::mt19937 noise_rng(o.seed + 17);
  for (size_t i = 0; i < n; ++i)
    written[i] = Perturb(views[i], o.pose_noise_deg, o.pose_noise_dist, noise_rng);
  if (o.focal_noise > 0) {
    for (size_t i = 0; i < n; ++i) {
      const double fi = f * (1 + o.focal_noise * Gaussian(noise_rng));
      scene.cameras[static_cast<uint32_t>(i + 1)] =
          Camera::Pinhole(o.width, o.height, fi, fi, o.width / 2.0, o.height / 2.0);
      written[i].camera_id = static_cast<uint32_t>(i + 1);
    }
  } else {
    scene.cameras[1] = camera;
  }
  {
    const PolygonMesh& proxy = world.proxy;
    std::vector<double> area(proxy.NumFaces());
    double total = 0;
    for (size_t k = 0; k + 1 < proxy.NumFaces(); ++k)
      total += area[k] = proxy.FaceAreaNormal(k).norm();
    const Renderer buildings_only(world.buildings.model());
    uint64_t next_id = 1;
    for (int s = 0; s < 4000; ++s) {
      double pick = Uniform(rng, 0, total);
      size_t k = 0;
      while (k + 2 < proxy.NumFaces() && pick > area[k]) pick -= area[k++];
      // Random point in the face (rejection in its bounding box).
      const auto face = proxy.Face(k);
      BoundingBox bb;
      for (uint32_t id : face) bb.Extend(proxy.vertices[id]);
      const Vec3 nrm = proxy.FaceAreaNormal(k).normalized();
      Vec3 X = bb.min +
               (bb.max - bb.min)
                   .cwiseProduct(Vec3(Uniform(rng, 0, 1), Uniform(rng, 0, 1), Uniform(rng, 0, 1)));
      X -= nrm * (X - proxy.vertices[face[0]]).dot(nrm);
      const RayHit surface = buildings_only.Trace((X + nrm).cast<float>(), -nrm.cast<float>());
      if (!surface.hit || std::abs(surface.distance - 1.0) > 0.01)
        continue;  // not on the true surface
      Point3D p;
      p.id = next_id;
      p.xyz = X;
      p.error = 0.3;
      for (size_t i = 0; i < n; ++i) {
        const auto px = views[i].Project(camera, X);
        if (!px || px->x() < 0 || px->y() < 0 || px->x() >= o.width || px->y() >= o.height)
          continue;
        const Vec3 C = views[i].Center();
        const double dist = (X - C).norm();
        const RayHit h = static_renderer.Trace(C.cast<float>(), ((X - C) / dist).cast<float>());
        if (!h.hit || std::abs(h.distance - dist) > 0.02) continue;
        p.track.push_back({views[i].id, static_cast<uint32_t>(written[i].points2d.size())});
        written[i].points2d.push_back({*px, static_cast<int64_t>(p.id)});
      }
      if (p.track.size() < 2) {
        for (const auto& e : p.track) written[e.image_id - 1].points2d.pop_back();
        continue;
      }
      scene.points3d.push_back(p);
      ++next_id;
    }
  }
  scene.views = written;
  WriteColmapText(scene, dir / "sparse");
  for (const View& v : scene.views)
    WriteCamFile(dir / "cams" / (fs::path(v.name).stem().string() + ".cam"), scene.CameraOf(v), v.R,
                 v.t);
  WritePly(dir / "proxy.ply", written_proxy, PlyFormat::kAscii);

  lap("sparse points");
  // Ground truth: true geometry, the moving car, photometric record, plane textures.
  WriteTexturedObj(dir / "gt", "truth", truth.model());
  lap("gt/truth.obj");
  if (o.occluders) WriteTexturedObj(dir / "gt", "moving_car", world.moving_car.model.model());
  nlohmann::json photo_json;
  photo_json["vignetting"] = o.vignetting;
  photo_json["noise_sigma"] = o.noise_sigma;
  photo_json["jpeg_quality"] = o.jpeg_quality;
  photo_json["model"] =
      "photo = jpeg(clamp(render * exposure * white_balance[c] * (1 - vignetting * r^2) + noise)), "
      "r = 1 at the corners; sky where nothing is hit";
  for (size_t i = 0; i < n; ++i) {
    nlohmann::json v = {{"exposure", photometric[i].exposure},
                        {"white_balance_bgr",
                         {photometric[i].white_balance[0], photometric[i].white_balance[1],
                          photometric[i].white_balance[2]}}};
    if (o.occluders && car_s[i] >= 0 && car_s[i] <= 1) {
      const Eigen::Vector2d p = world.moving_car.start + car_s[i] * world.moving_car.path_length *
                                                             world.moving_car.direction;
      v["moving_car"] = {
          {"s", car_s[i]},
          {"position", {p.x(), p.y()}},
          {"heading", std::atan2(world.moving_car.direction.y(), world.moving_car.direction.x())}};
    }
    // The true pose (the written calibration may be perturbed).
    const Eigen::Quaterniond q(views[i].R);
    v["true_pose"] = {
        {"qvec", {q.w(), q.x(), q.y(), q.z()}}, {"tvec", Json(views[i].t)}, {"focal", f}};
    photo_json["views"][views[i].name] = v;
  }
  {
    auto out = fmt::output_file((dir / "gt" / "photometric.json").string());
    out.print("{}\n", photo_json.dump(1));
  }
  // Every `step`-th photo is held out for evaluation (holdout.txt); the others are the input.
  const size_t holdout_step =
      o.holdout_fraction > 0 ? static_cast<size_t>(std::round(1 / o.holdout_fraction)) : 0;
  auto held_out = [&](size_t i) { return holdout_step && i % holdout_step == holdout_step / 2; };
  {
    const Renderer buildings_only(world.buildings.model());
    std::vector<const View*> input_views;
    for (size_t i = 0; i < n; ++i)
      if (!held_out(i)) input_views.push_back(&views[i]);
    nlohmann::json planes;
    Progress progress("synth: plane truth", written_proxy.NumFaces(), "planes");
    for (size_t k = 0; k < written_proxy.NumFaces(); ++k) {
      const std::string name = written_proxy.group_names[written_proxy.face_group[k]];
      const bool ground = name == "ground";
      const PlaneFrame p = MakePlaneFrame(written_proxy, k, ground ? 0.1 : o.facade_texel, name);
      cv::Mat texture, mask, height;
      const size_t inside = RenderPlaneTruth(buildings_only, p, ModelledPlane(world.proxy, k),
                                             &texture, &mask, &height);
      const std::string file = fmt::format("{:03d}", k);
      cv::imwrite((dir / "gt" / "planes" / (file + ".png")).string(), texture);
      cv::imwrite((dir / "gt" / "planes" / (file + "_mask.png")).string(), mask);
      const cv::Mat seen = SeenMask(static_renderer, p, mask, height, camera, input_views);
      cv::imwrite((dir / "gt" / "planes" / (file + "_seen.png")).string(), seen);
      const double coincident = cv::countNonZero(mask);
      planes.push_back({{"face", k},
                        {"name", name},
                        {"texture", "planes/" + file + ".png"},
                        {"mask", "planes/" + file + "_mask.png"},
                        {"seen", "planes/" + file + "_seen.png"},
                        {"corner", Json(p.corner)},
                        {"u", Json(p.u)},
                        {"v", Json(p.v)},
                        {"normal", Json(p.normal)},
                        {"texel_size", p.texel},
                        {"width", p.width},
                        {"height", p.height},
                        {"coincident_fraction", coincident / std::max(1.0, double(inside))},
                        {"seen_fraction", cv::countNonZero(seen) / std::max(1.0, coincident)}});
      progress.Step();
    }
    nlohmann::json doc = {
        {"pixel_to_world",
         "X = corner + (col + 0.5) * texel_size * u - (row + 0.5) * texel_size * v"},
        {"planes", planes}};
    {
      auto out = fmt::output_file((dir / "gt" / "planes.json").string());
      out.print("{}\n", doc.dump(1));
    }
    // The proxy textured with the true plane textures: an oracle for eval comparisons.
    lap("gt planes");
    WriteGlb(dir / "gt" / "oracle.glb",
             GroundTruthProxyModel(written_proxy, ReadGroundTruthPlanes(dir / "gt")));
    lap("gt/oracle.glb");
  }
  {
    auto out = fmt::output_file((dir / "holdout.txt").string());
    for (size_t i = 0; i < n; ++i)
      if (held_out(i)) out.print("{}\n", views[i].name);
  }
  nlohmann::json j;
  j["generator"] = "twintex synth";
  j["preset"] = o.preset;
  j["seed"] = o.seed;
  j["proxy_error"] = {{"sigma_m", o.proxy_error}, {"tilt_deg", o.proxy_tilt_deg}};
  j["capture"] = o.capture;
  j["image_size"] = {o.width, o.height};
  j["views"] = n;
  j["pose_noise"] = {o.pose_noise_deg, o.pose_noise_dist};
  j["focal_noise"] = o.focal_noise;
  j["occluders"] = o.occluders;
  j["buildings"] = o.preset == "block" ? o.buildings : 1;
  j["building_parts"] = specs.size();
  j["facade_texel"] = o.facade_texel;
  j["supersampling"] = o.supersampling;
  j["holdout_fraction"] = o.holdout_fraction;
  j["exposure_range"] = o.exposure_range;
  j["white_balance_range"] = o.white_balance_range;
  j["vignetting"] = o.vignetting;
  j["noise_sigma"] = o.noise_sigma;
  j["jpeg_quality"] = o.jpeg_quality;
  j["proxy_planes"] = world.proxy.NumFaces();
  j["true_triangles"] = truth.model().mesh.NumTriangles();
  auto out = fmt::output_file((dir / "scene.json").string());
  out.print("{}\n", j.dump(2));
}

}  // namespace twintex::synth
