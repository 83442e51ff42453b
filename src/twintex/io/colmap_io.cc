#include "twintex/io/colmap_io.h"

#include <fmt/format.h>
#include <fmt/os.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "twintex/io/file_util.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

constexpr uint64_t kInvalidPoint3DId = std::numeric_limits<uint64_t>::max();

// Lines of a text file with their 1-based numbers, comments and blank lines skipped unless
// `keep_blank` (images.txt has possibly empty POINTS2D lines).
struct TextLine {
  size_t number;
  std::string_view text;
};
std::vector<TextLine> DataLines(const std::string& data, bool keep_blank) {
  std::vector<TextLine> lines;
  size_t pos = 0, number = 0;
  while (pos < data.size()) {
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) eol = data.size();
    std::string_view line(data.data() + pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = eol + 1;
    ++number;
    if (!line.empty() && line[0] == '#') continue;
    if (!keep_blank && SplitWhitespace(line).empty()) continue;
    lines.push_back({number, line});
  }
  return lines;
}

double Number(std::string_view token, const fs::path& path, size_t line, const char* what) {
  double v;
  if (!ParseDouble(token, &v))
    throw InputError(path, fmt::format("line {}: {} '{}' is not a number", line, what, token));
  if (!std::isfinite(v))
    throw InputError(path, fmt::format("line {}: {} is {} (not finite)", line, what, token));
  return v;
}

uint64_t Unsigned(std::string_view token, const fs::path& path, size_t line, const char* what) {
  uint64_t v;
  if (!ParseUint64(token, &v))
    throw InputError(
        path, fmt::format("line {}: {} '{}' is not a non-negative integer", line, what, token));
  return v;
}

void CheckCamera(const Camera& camera, uint32_t id, const fs::path& path) {
  const std::string problem = camera.Check();
  if (!problem.empty()) throw InputError(path, fmt::format("camera {}: {}", id, problem));
}

Eigen::Matrix3d RotationFromQuaternion(double qw, double qx, double qy, double qz,
                                       const fs::path& path, uint32_t image_id) {
  const Eigen::Quaterniond q(qw, qx, qy, qz);
  const double n = q.norm();
  if (!(std::abs(n - 1.0) < 1e-2))
    throw InputError(path,
                     fmt::format("image {}: quaternion has norm {} (expected 1)", image_id, n));
  return q.normalized().toRotationMatrix();
}

void CheckViewsAndCameras(const Scene& scene, const fs::path& images_path) {
  std::map<std::string, uint32_t> names;
  std::set<uint32_t> ids;
  for (const View& v : scene.views) {
    if (!scene.cameras.count(v.camera_id))
      throw InputError(images_path, fmt::format("image {} ({}) refers to camera {} which is not "
                                                "in the cameras file",
                                                v.id, v.name, v.camera_id));
    if (v.name.empty()) throw InputError(images_path, fmt::format("image {} has no name", v.id));
    if (!ids.insert(v.id).second)
      throw InputError(images_path, fmt::format("image id {} appears twice", v.id));
    if (const auto [it, fresh] = names.emplace(v.name, v.id); !fresh)
      throw InputError(images_path, fmt::format("images {} and {} are both named '{}'", it->second,
                                                v.id, v.name));
  }
}

// Every track element names an image of the model.
void CheckTracks(const Scene& scene, const fs::path& points_path) {
  std::set<uint32_t> ids;
  for (const View& v : scene.views) ids.insert(v.id);
  for (const Point3D& p : scene.points3d)
    for (const auto& e : p.track)
      if (!ids.count(e.image_id))
        throw InputError(points_path, fmt::format("point {} is seen by image {}, which is not in "
                                                  "the images file",
                                                  p.id, e.image_id));
}

void SortViews(Scene* scene) {
  std::sort(scene->views.begin(), scene->views.end(),
            [](const View& a, const View& b) { return a.name < b.name; });
}

Eigen::Quaterniond QuaternionOf(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return q;
}

}  // namespace

void ReadColmapText(const fs::path& dir, Scene* scene) {
  // cameras.txt
  const fs::path cameras_path = dir / "cameras.txt";
  const std::string cameras_data = ReadFileBytes(cameras_path);
  for (const TextLine& l : DataLines(cameras_data, false)) {
    const auto tok = SplitWhitespace(l.text);
    if (tok.size() < 4)
      throw InputError(cameras_path, fmt::format("line {}: expected CAMERA_ID MODEL WIDTH HEIGHT "
                                                 "PARAMS[]",
                                                 l.number));
    const uint32_t id =
        static_cast<uint32_t>(Unsigned(tok[0], cameras_path, l.number, "camera id"));
    const auto model = CameraModelFromName(tok[1]);
    if (!model)
      throw InputError(cameras_path,
                       fmt::format("line {}: unknown camera model '{}'", l.number, tok[1]));
    Camera camera;
    camera.model = *model;
    const uint64_t w = Unsigned(tok[2], cameras_path, l.number, "width");
    const uint64_t h = Unsigned(tok[3], cameras_path, l.number, "height");
    if (w > (1u << 20) || h > (1u << 20))
      throw InputError(cameras_path,
                       fmt::format("line {}: implausible image size {}x{}", l.number, w, h));
    camera.width = static_cast<int>(w);
    camera.height = static_cast<int>(h);
    for (size_t i = 4; i < tok.size(); ++i)
      camera.params.push_back(Number(tok[i], cameras_path, l.number, "camera parameter"));
    CheckCamera(camera, id, cameras_path);
    if (!scene->cameras.emplace(id, camera).second)
      throw InputError(cameras_path, fmt::format("line {}: duplicate camera id {}", l.number, id));
  }
  if (scene->cameras.empty()) throw InputError(cameras_path, "no cameras in file");

  // images.txt: two lines per image.
  const fs::path images_path = dir / "images.txt";
  const std::string images_data = ReadFileBytes(images_path);
  const auto lines = DataLines(images_data, true);
  std::set<uint32_t> ids;
  for (size_t i = 0; i < lines.size(); ++i) {
    const TextLine& l = lines[i];
    const auto tok = SplitWhitespace(l.text);
    if (tok.empty()) continue;  // stray blank line between records
    if (tok.size() < 10)
      throw InputError(images_path, fmt::format("line {}: expected IMAGE_ID QW QX QY QZ TX TY TZ "
                                                "CAMERA_ID NAME",
                                                l.number));
    View v;
    v.id = static_cast<uint32_t>(Unsigned(tok[0], images_path, l.number, "image id"));
    double q[4], t[3];
    for (int k = 0; k < 4; ++k) q[k] = Number(tok[1 + k], images_path, l.number, "quaternion");
    for (int k = 0; k < 3; ++k) t[k] = Number(tok[5 + k], images_path, l.number, "translation");
    v.R = RotationFromQuaternion(q[0], q[1], q[2], q[3], images_path, v.id);
    v.t = Eigen::Vector3d(t[0], t[1], t[2]);
    v.camera_id = static_cast<uint32_t>(Unsigned(tok[8], images_path, l.number, "camera id"));
    // The name is the rest of the line (names may contain spaces).
    const size_t name_start = tok[9].data() - l.text.data();
    v.name = std::string(l.text.substr(name_start));
    while (!v.name.empty() && (v.name.back() == ' ' || v.name.back() == '\t')) v.name.pop_back();
    if (!ids.insert(v.id).second)
      throw InputError(images_path, fmt::format("line {}: duplicate image id {}", l.number, v.id));
    if (i + 1 < lines.size()) {
      const TextLine& pl = lines[++i];
      const auto pt = SplitWhitespace(pl.text);
      if (pt.size() % 3 != 0)
        throw InputError(images_path, fmt::format("line {}: POINTS2D must be triples (X Y "
                                                  "POINT3D_ID), got {} values",
                                                  pl.number, pt.size()));
      v.points2d.reserve(pt.size() / 3);
      for (size_t k = 0; k < pt.size(); k += 3) {
        View::Point2D p;
        p.xy = {Number(pt[k], images_path, pl.number, "point x"),
                Number(pt[k + 1], images_path, pl.number, "point y")};
        if (!ParseInt64(pt[k + 2], &p.point3d_id))
          throw InputError(images_path,
                           fmt::format("line {}: bad POINT3D_ID '{}'", pl.number, pt[k + 2]));
        v.points2d.push_back(p);
      }
    }
    scene->views.push_back(std::move(v));
  }
  if (scene->views.empty()) throw InputError(images_path, "no images in file");
  CheckViewsAndCameras(*scene, images_path);

  // points3D.txt (optional).
  const fs::path points_path = dir / "points3D.txt";
  if (fs::exists(points_path)) {
    const std::string points_data = ReadFileBytes(points_path, /*allow_empty=*/true);
    for (const TextLine& l : DataLines(points_data, false)) {
      const auto tok = SplitWhitespace(l.text);
      if (tok.size() < 8 || (tok.size() - 8) % 2 != 0)
        throw InputError(points_path, fmt::format("line {}: expected POINT3D_ID X Y Z R G B ERROR "
                                                  "TRACK[]",
                                                  l.number));
      Point3D p;
      p.id = Unsigned(tok[0], points_path, l.number, "point id");
      for (int k = 0; k < 3; ++k)
        p.xyz[k] = Number(tok[1 + k], points_path, l.number, "coordinate");
      for (int k = 0; k < 3; ++k) {
        const uint64_t c = Unsigned(tok[4 + k], points_path, l.number, "colour");
        if (c > 255)
          throw InputError(points_path, fmt::format("line {}: colour {} > 255", l.number, c));
        p.rgb[k] = static_cast<uint8_t>(c);
      }
      p.error = Number(tok[7], points_path, l.number, "error");
      for (size_t k = 8; k < tok.size(); k += 2)
        p.track.push_back(
            {static_cast<uint32_t>(Unsigned(tok[k], points_path, l.number, "image id")),
             static_cast<uint32_t>(Unsigned(tok[k + 1], points_path, l.number, "index"))});
      scene->points3d.push_back(std::move(p));
    }
    CheckTracks(*scene, points_path);
  }
  SortViews(scene);
}

void ReadColmapBinary(const fs::path& dir, Scene* scene) {
  auto open = [](const fs::path& path, std::string* data) {
    *data = ReadFileBytes(path);
    if ((*data)[0] == '#')
      throw InputError(path, "looks like a COLMAP text file, expected binary (rename to .txt?)");
  };
  auto check_count = [](const BinaryCursor& c, uint64_t count, size_t min_record,
                        const char* what) {
    if (count > c.Remaining() / min_record)
      throw InputError(c.path(), fmt::format("truncated or not a COLMAP binary file: declares {} "
                                             "{} but only {} bytes follow",
                                             count, what, c.Remaining()));
  };
  auto check_end = [](const BinaryCursor& c) {
    if (c.Remaining() != 0)
      throw InputError(c.path(), fmt::format("{} unexpected bytes after the last record (not a "
                                             "COLMAP binary file?)",
                                             c.Remaining()));
  };

  const fs::path cameras_path = dir / "cameras.bin";
  std::string data;
  open(cameras_path, &data);
  {
    BinaryCursor c(data, cameras_path);
    const uint64_t n = c.Read<uint64_t>();
    check_count(c, n, 4 + 4 + 8 + 8 + 8 * 3, "cameras");
    for (uint64_t i = 0; i < n; ++i) {
      const uint32_t id = c.Read<uint32_t>();
      const int32_t model_id = c.Read<int32_t>();
      const auto model = CameraModelFromInt(model_id);
      if (!model)
        throw InputError(cameras_path,
                         fmt::format("camera {}: unknown camera model id {}", id, model_id));
      Camera camera;
      camera.model = *model;
      const uint64_t w = c.Read<uint64_t>(), h = c.Read<uint64_t>();
      if (w > (1u << 20) || h > (1u << 20))
        throw InputError(cameras_path,
                         fmt::format("camera {}: implausible image size {}x{}", id, w, h));
      camera.width = static_cast<int>(w);
      camera.height = static_cast<int>(h);
      camera.params.resize(CameraModelNumParams(*model));
      for (double& p : camera.params) p = c.Read<double>();
      CheckCamera(camera, id, cameras_path);
      if (!scene->cameras.emplace(id, camera).second)
        throw InputError(cameras_path, fmt::format("duplicate camera id {}", id));
    }
    check_end(c);
  }
  if (scene->cameras.empty()) throw InputError(cameras_path, "no cameras in file");

  const fs::path images_path = dir / "images.bin";
  open(images_path, &data);
  {
    BinaryCursor c(data, images_path);
    const uint64_t n = c.Read<uint64_t>();
    check_count(c, n, 4 + 8 * 7 + 4 + 1 + 8, "images");
    std::set<uint32_t> ids;
    for (uint64_t i = 0; i < n; ++i) {
      View v;
      v.id = c.Read<uint32_t>();
      double q[4], t[3];
      for (double& x : q) x = c.Read<double>();
      for (double& x : t) x = c.Read<double>();
      for (double x : q)
        if (!std::isfinite(x))
          throw InputError(images_path, fmt::format("image {}: quaternion is not finite", v.id));
      for (double x : t)
        if (!std::isfinite(x))
          throw InputError(images_path, fmt::format("image {}: translation is not finite", v.id));
      v.R = RotationFromQuaternion(q[0], q[1], q[2], q[3], images_path, v.id);
      v.t = Eigen::Vector3d(t[0], t[1], t[2]);
      v.camera_id = c.Read<uint32_t>();
      v.name = c.ReadCString();
      if (!ids.insert(v.id).second)
        throw InputError(images_path, fmt::format("duplicate image id {}", v.id));
      const uint64_t np = c.Read<uint64_t>();
      check_count(c, np, 24, "2D points");
      v.points2d.resize(np);
      for (auto& p : v.points2d) {
        p.xy.x() = c.Read<double>();
        p.xy.y() = c.Read<double>();
        const uint64_t pid = c.Read<uint64_t>();
        p.point3d_id = pid == kInvalidPoint3DId ? -1 : static_cast<int64_t>(pid);
        if (!p.xy.allFinite())
          throw InputError(images_path, fmt::format("image {}: 2D point is not finite", v.id));
      }
      scene->views.push_back(std::move(v));
    }
    check_end(c);
  }
  if (scene->views.empty()) throw InputError(images_path, "no images in file");
  CheckViewsAndCameras(*scene, images_path);

  const fs::path points_path = dir / "points3D.bin";
  if (fs::exists(points_path)) {
    data = ReadFileBytes(points_path, /*allow_empty=*/true);
    if (!data.empty()) {
      if (data[0] == '#') open(points_path, &data);  // reports the text/binary mix-up
      BinaryCursor c(data, points_path);
      const uint64_t n = c.Read<uint64_t>();
      check_count(c, n, 8 + 24 + 3 + 8 + 8, "points");
      scene->points3d.resize(n);
      for (Point3D& p : scene->points3d) {
        p.id = c.Read<uint64_t>();
        for (int k = 0; k < 3; ++k) p.xyz[k] = c.Read<double>();
        for (int k = 0; k < 3; ++k) p.rgb[k] = c.Read<uint8_t>();
        p.error = c.Read<double>();
        if (!p.xyz.allFinite())
          throw InputError(points_path, fmt::format("point {}: coordinate is not finite", p.id));
        const uint64_t len = c.Read<uint64_t>();
        check_count(c, len, 8, "track elements");
        p.track.resize(len);
        for (auto& e : p.track) {
          e.image_id = c.Read<uint32_t>();
          e.point2d_idx = c.Read<uint32_t>();
        }
      }
      check_end(c);
      CheckTracks(*scene, points_path);
    }
  }
  SortViews(scene);
}

void WriteColmapText(const Scene& scene, const fs::path& dir) {
  {
    auto out = fmt::output_file((dir / "cameras.txt").string());
    out.print(
        "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, "
        "HEIGHT, PARAMS[]\n# Number of cameras: {}\n",
        scene.cameras.size());
    for (const auto& [id, cam] : scene.cameras) {
      out.print("{} {} {} {}", id, CameraModelName(cam.model), cam.width, cam.height);
      for (double p : cam.params) out.print(" {:.17g}", p);
      out.print("\n");
    }
  }
  {
    auto out = fmt::output_file((dir / "images.txt").string());
    out.print(
        "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, "
        "TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n# Number of images: "
        "{}\n",
        scene.views.size());
    for (const View& v : scene.views) {
      const Eigen::Quaterniond q = QuaternionOf(v.R);
      const Eigen::Vector3d t = scene.WorldTranslation(v);
      out.print("{} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {} {}\n", v.id, q.w(),
                q.x(), q.y(), q.z(), t.x(), t.y(), t.z(), v.camera_id, v.name);
      std::string line;
      for (const auto& p : v.points2d)
        line += fmt::format("{}{:.17g} {:.17g} {}", line.empty() ? "" : " ", p.xy.x(), p.xy.y(),
                            p.point3d_id);
      out.print("{}\n", line);
    }
  }
  {
    auto out = fmt::output_file((dir / "points3D.txt").string());
    out.print(
        "# 3D point list with one line of data per point:\n#   POINT3D_ID, X, Y, Z, R, G, B, "
        "ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n# Number of points: {}\n",
        scene.points3d.size());
    for (const Point3D& p : scene.points3d) {
      const Eigen::Vector3d X = p.xyz + scene.origin;
      out.print("{} {:.17g} {:.17g} {:.17g} {} {} {} {:.17g}", p.id, X.x(), X.y(), X.z(), p.rgb[0],
                p.rgb[1], p.rgb[2], p.error);
      for (const auto& e : p.track) out.print(" {} {}", e.image_id, e.point2d_idx);
      out.print("\n");
    }
  }
}

void WriteColmapBinary(const Scene& scene, const fs::path& dir) {
  auto write = [](const fs::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw InputError(path, "cannot write file");
  };
  std::string b;
  auto put = [&b](auto value) { b.append(reinterpret_cast<const char*>(&value), sizeof(value)); };
  put(static_cast<uint64_t>(scene.cameras.size()));
  for (const auto& [id, cam] : scene.cameras) {
    put(id);
    put(static_cast<int32_t>(cam.model));
    put(static_cast<uint64_t>(cam.width));
    put(static_cast<uint64_t>(cam.height));
    for (double p : cam.params) put(p);
  }
  write(dir / "cameras.bin", b);
  b.clear();
  put(static_cast<uint64_t>(scene.views.size()));
  for (const View& v : scene.views) {
    put(v.id);
    const Eigen::Quaterniond q = QuaternionOf(v.R);
    for (double x : {q.w(), q.x(), q.y(), q.z()}) put(x);
    const Eigen::Vector3d t = scene.WorldTranslation(v);
    for (int k = 0; k < 3; ++k) put(t[k]);
    put(v.camera_id);
    b.append(v.name);
    b.push_back('\0');
    put(static_cast<uint64_t>(v.points2d.size()));
    for (const auto& p : v.points2d) {
      put(p.xy.x());
      put(p.xy.y());
      put(p.point3d_id < 0 ? kInvalidPoint3DId : static_cast<uint64_t>(p.point3d_id));
    }
  }
  write(dir / "images.bin", b);
  b.clear();
  put(static_cast<uint64_t>(scene.points3d.size()));
  for (const Point3D& p : scene.points3d) {
    put(p.id);
    const Eigen::Vector3d X = p.xyz + scene.origin;
    for (int k = 0; k < 3; ++k) put(X[k]);
    for (int k = 0; k < 3; ++k) put(p.rgb[k]);
    put(p.error);
    put(static_cast<uint64_t>(p.track.size()));
    for (const auto& e : p.track) {
      put(e.image_id);
      put(e.point2d_idx);
    }
  }
  write(dir / "points3D.bin", b);
}

}  // namespace twintex
