#include "twintex/synth/demo_scene.h"

#include <fmt/format.h>
#include <fmt/os.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "twintex/io/camera_files_io.h"
#include "twintex/io/colmap_io.h"
#include "twintex/io/mesh_io.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

// Building footprint 12 x 8, height 9 (metres); z up; ground at z = 0 extends 30 m.
constexpr double kSizeX = 12, kSizeY = 8, kHeight = 9, kGround = 30;

PolygonMesh DemoProxy() {
  PolygonMesh m;
  const double X = kSizeX / 2, Y = kSizeY / 2;
  m.vertices = {{-X, -Y, 0},
                {X, -Y, 0},
                {X, Y, 0},
                {-X, Y, 0},
                {-X, -Y, kHeight},
                {X, -Y, kHeight},
                {X, Y, kHeight},
                {-X, Y, kHeight},
                {-kGround, -kGround, 0},
                {kGround, -kGround, 0},
                {kGround, kGround, 0},
                {-kGround, kGround, 0}};
  // Outward normals: walls, roof, ground (up).
  const std::vector<std::vector<uint32_t>> faces = {{0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6},
                                                    {3, 0, 4, 7}, {4, 5, 6, 7}, {8, 9, 10, 11}};
  for (const auto& f : faces) m.AddFace(f);
  return m;
}

// Procedural albedo (RGB in [0,1]) at local facade coordinates (s along the wall, h up).
Eigen::Vector3d FacadeColor(double s, double h, int wall) {
  const Eigen::Vector3d plaster =
      wall % 2 ? Eigen::Vector3d(0.85, 0.78, 0.62) : Eigen::Vector3d(0.80, 0.70, 0.58);
  if (h < 1.0) return Eigen::Vector3d(0.45, 0.42, 0.40) * (0.9 + 0.1 * std::sin(s * 20));
  const double bay = 2.0, floor = 2.8;
  const double fs_ = std::fmod(s + 100 * bay, bay) / bay, fh = std::fmod(h - 1.0, floor) / floor;
  if (std::abs(fh - 0.93) < 0.04) return {0.6, 0.55, 0.5};  // cornice line
  const bool in_window = fs_ > 0.25 && fs_ < 0.75 && fh > 0.25 && fh < 0.8;
  const bool in_frame = fs_ > 0.21 && fs_ < 0.79 && fh > 0.2 && fh < 0.84;
  if (in_window) return Eigen::Vector3d(0.15, 0.2, 0.28) + Eigen::Vector3d::Constant(0.25 * fh);
  if (in_frame) return {0.95, 0.95, 0.93};
  return plaster;
}

Eigen::Vector3d FaceColor(int face, const Eigen::Vector3d& p) {
  if (face < 4) {
    const double s = face % 2 == 0 ? p.x() * (face == 0 ? 1 : -1) : p.y() * (face == 1 ? 1 : -1);
    return FacadeColor(s, p.z(), face);
  }
  if (face == 4)
    return Eigen::Vector3d(0.55, 0.25, 0.2) *
           (0.85 + 0.15 * (std::fmod(std::abs(p.x()) * 2, 1.0) < 0.5));
  const bool check =
      (static_cast<int>(std::floor(p.x() / 2)) + static_cast<int>(std::floor(p.y() / 2))) % 2;
  return Eigen::Vector3d::Constant(check ? 0.42 : 0.5);
}

Eigen::Vector3d SkyColor(const Eigen::Vector3d& dir) {
  const double t = std::clamp(dir.z(), 0.0, 1.0);
  return Eigen::Vector3d(0.75, 0.85, 0.95) * (1 - t) + Eigen::Vector3d(0.35, 0.55, 0.85) * t;
}

// First hit of the ray o + s d (s > 0) with a proxy face; -1 if none.
int Trace(const PolygonMesh& mesh, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
          Eigen::Vector3d* hit) {
  int best = -1;
  double best_s = std::numeric_limits<double>::infinity();
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    const auto face = mesh.Face(f);
    const Eigen::Vector3d n = mesh.FaceAreaNormal(f).normalized();
    const Eigen::Vector3d& a = mesh.vertices[face[0]];
    const double denom = n.dot(d);
    if (std::abs(denom) < 1e-12) continue;
    const double s = n.dot(a - o) / denom;
    if (!(s > 1e-9 && s < best_s)) continue;
    const Eigen::Vector3d p = o + s * d;
    bool inside = true;
    for (size_t i = 0; i < face.size() && inside; ++i) {
      const Eigen::Vector3d& p0 = mesh.vertices[face[i]];
      const Eigen::Vector3d& p1 = mesh.vertices[face[(i + 1) % face.size()]];
      inside = n.dot((p1 - p0).cross(p - p0)) >= 0;  // convex faces
    }
    if (inside) {
      best = static_cast<int>(f);
      best_s = s;
      *hit = p;
    }
  }
  return best;
}

}  // namespace

std::string DemoSceneOptions::Check() const {
  if (width < 16 || height < 16 || width > 16384 || height > 16384 ||
      int64_t(width) * height > (int64_t(64) << 20))
    return fmt::format(
        "image size {}x{}: each side must be 16..16384 and the photo at most 64 "
        "megapixels",
        width, height);
  if (num_views < 2 || num_views > 2000) return fmt::format("views {}: must be 2..2000", num_views);
  const int extra = CameraModelNumParams(camera_model) -
                    (camera_model == CameraModelId::kSimplePinhole ||
                             camera_model == CameraModelId::kSimpleRadial ||
                             camera_model == CameraModelId::kRadial ||
                             camera_model == CameraModelId::kSimpleRadialFisheye ||
                             camera_model == CameraModelId::kRadialFisheye
                         ? 3
                         : 4);
  if (static_cast<int>(distortion.size()) > extra)
    return fmt::format("{} takes {} distortion parameters", CameraModelName(camera_model), extra);
  return {};
}

Scene MakeDemoScene(const DemoSceneOptions& o) {
  const std::string problem = o.Check();
  if (!problem.empty()) throw std::invalid_argument("DemoSceneOptions: " + problem);
  Scene scene;
  scene.mesh = DemoProxy();
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  // Camera: ~60 degree horizontal field of view.
  const double f = 0.5 * o.width / std::tan(30.0 * M_PI / 180.0);
  Camera cam;
  cam.model = o.camera_model;
  cam.width = o.width;
  cam.height = o.height;
  const bool single_focal = CameraModelParamNames(o.camera_model).substr(0, 2) == "f,";
  cam.params = single_focal ? std::vector<double>{f, o.width / 2.0, o.height / 2.0}
                            : std::vector<double>{f, f, o.width / 2.0, o.height / 2.0};
  cam.params.resize(CameraModelNumParams(o.camera_model), 0.0);
  for (size_t i = 0; i < o.distortion.size(); ++i)
    cam.params[(single_focal ? 3 : 4) + i] = o.distortion[i];
  scene.cameras[1] = cam;
  for (int i = 0; i < o.num_views; ++i) {
    const double angle = 2 * M_PI * (i + 0.2 * jitter(rng)) / o.num_views;
    const double radius = 24 + 3 * jitter(rng);
    const double height = (i % 2 ? 11.0 : 2.0) + jitter(rng);
    const Eigen::Vector3d C(radius * std::cos(angle), radius * std::sin(angle), height);
    const Eigen::Vector3d target(2 * jitter(rng), 2 * jitter(rng), 4.5);
    const Eigen::Vector3d z = (target - C).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d y = z.cross(x);
    View v;
    v.id = i + 1;
    v.name = fmt::format("{:04d}.jpg", i);
    v.camera_id = 1;
    v.R.row(0) = x;
    v.R.row(1) = y;
    v.R.row(2) = z;
    v.t = -v.R * C;
    scene.views.push_back(v);
  }
  // Sparse points: facade corners and window corners seen by the views, as SfM would have.
  for (uint64_t k = 0; k < 200; ++k) {
    const int face = static_cast<int>(k % 4);
    const auto fv = scene.mesh->Face(face);
    const Eigen::Vector3d a = scene.mesh->vertices[fv[0]], b = scene.mesh->vertices[fv[1]];
    const double s = 0.5 + 0.5 * jitter(rng), h = kHeight * (0.5 + 0.5 * jitter(rng));
    Point3D p;
    p.id = k + 1;
    p.xyz = a + s * (b - a) + Eigen::Vector3d(0, 0, h);
    p.error = 0.5;
    for (const View& v : scene.views) {
      const auto px = v.Project(cam, p.xyz);
      if (!px || px->x() < 0 || px->y() < 0 || px->x() >= o.width || px->y() >= o.height) continue;
      p.track.push_back({v.id, static_cast<uint32_t>(scene.views[v.id - 1].points2d.size())});
      scene.views[v.id - 1].points2d.push_back({*px, static_cast<int64_t>(p.id)});
    }
    if (!p.track.empty()) scene.points3d.push_back(p);
  }
  // Move everything by the world offset (georeferenced variant): X_world = X + offset.
  if (!o.world_offset.isZero()) {
    for (auto& x : scene.mesh->vertices) x += o.world_offset;
    for (auto& p : scene.points3d) p.xyz += o.world_offset;
    for (View& v : scene.views) v.t -= v.R * o.world_offset;
  }
  return scene;
}

cv::Mat RenderDemoPhoto(const Scene& scene, size_t index) {
  const View& view = scene.views.at(index);
  const Camera& cam = scene.CameraOf(view);
  cv::Mat img(cam.height, cam.width, CV_8UC3);
  // Trace in the building's own frame (precise whatever the world offset or local origin).
  const Eigen::Vector3d offset =
      scene.mesh->vertices[0] - Eigen::Vector3d(-kSizeX / 2, -kSizeY / 2, 0);
  PolygonMesh mesh = *scene.mesh;
  for (auto& x : mesh.vertices) x -= offset;
  const Eigen::Vector3d C = view.Center() - offset;
  const Eigen::Matrix3d Rt = view.R.transpose();
  constexpr int kSamples = 2;  // 2x2 supersampling
  tbb::parallel_for(0, cam.height, [&](int y) {
    for (int x = 0; x < cam.width; ++x) {
      Eigen::Vector3d color = Eigen::Vector3d::Zero();
      for (int sy = 0; sy < kSamples; ++sy)
        for (int sx = 0; sx < kSamples; ++sx) {
          Eigen::Vector2d n;
          cam.CamFromImg({x + (sx + 0.5) / kSamples, y + (sy + 0.5) / kSamples}, &n);
          const Eigen::Vector3d d = (Rt * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
          Eigen::Vector3d hit;
          const int face = Trace(mesh, C, d, &hit);
          color += face < 0 ? SkyColor(d) : FaceColor(face, hit);
        }
      color /= kSamples * kSamples;
      auto& px = img.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c)
        px[2 - c] = static_cast<uint8_t>(std::clamp(color[c] * 255.0 + 0.5, 0.0, 255.0));
    }
  });
  return img;
}

void WriteDemoScene(const DemoSceneOptions& o, const fs::path& dir) {
  const Scene scene = MakeDemoScene(o);
  fs::create_directories(dir / "images");
  fs::create_directories(dir / "sparse");
  tbb::parallel_for(size_t(0), scene.views.size(), [&](size_t i) {
    const cv::Mat img = RenderDemoPhoto(scene, i);
    cv::imwrite((dir / "images" / scene.views[i].name).string(), img,
                {cv::IMWRITE_JPEG_QUALITY, 95});
  });
  WriteColmapText(scene, dir / "sparse");
  if (RepresentableAsCam(scene.cameras.at(1))) {
    fs::create_directories(dir / "cams");
    for (const View& v : scene.views)
      WriteCamFile(dir / "cams" / (fs::path(v.name).stem().string() + ".cam"), scene.CameraOf(v),
                   v.R, scene.WorldTranslation(v));
  }
  WritePly(dir / "proxy.ply", *scene.mesh, PlyFormat::kAscii);
  nlohmann::json j;
  j["generator"] = "twintex synth --preset box";
  j["seed"] = o.seed;
  j["image_size"] = {o.width, o.height};
  j["views"] = o.num_views;
  j["camera_model"] = std::string(CameraModelName(o.camera_model));
  j["distortion"] = o.distortion;
  j["world_offset"] = {o.world_offset.x(), o.world_offset.y(), o.world_offset.z()};
  auto out = fmt::output_file((dir / "scene.json").string());
  out.print("{}\n", j.dump(2));
}

}  // namespace twintex
