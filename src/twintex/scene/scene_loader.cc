#include "twintex/scene/scene_loader.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>

#include "twintex/io/camera_files_io.h"
#include "twintex/io/colmap_io.h"
#include "twintex/io/file_util.h"
#include "twintex/io/image_io.h"
#include "twintex/io/mesh_io.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return !p.empty() && fs::is_directory(p, ec);
}

std::vector<fs::path> FilesWithExtension(const fs::path& dir, std::string_view ext) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && ToLower(e.path().extension().string()) == ext)
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

bool HasColmapModel(const fs::path& dir, CalibrationFormat* format) {
  std::error_code ec;
  if (fs::exists(dir / "cameras.txt", ec) || fs::exists(dir / "images.txt", ec)) {
    *format = CalibrationFormat::kColmapText;
    return true;
  }
  if (fs::exists(dir / "cameras.bin", ec) || fs::exists(dir / "images.bin", ec)) {
    *format = CalibrationFormat::kColmapBinary;
    return true;
  }
  return false;
}

// Index of the photos in a folder: lower-cased relative name and lower-cased stem to path.
struct ImageIndex {
  std::map<std::string, fs::path> by_name;
  std::map<std::string, std::vector<fs::path>> by_stem;
  explicit ImageIndex(const fs::path& dir) {
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(dir, ec);
         it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (ec) break;
      if (!it->is_regular_file() || !IsImageExtension(it->path())) continue;
      by_name[ToLower(fs::relative(it->path(), dir).generic_string())] = it->path();
      if (it.depth() == 0) by_stem[ToLower(it->path().stem().string())].push_back(it->path());
    }
  }
  fs::path Find(const fs::path& dir, const std::string& name) const {
    std::error_code ec;
    if (fs::exists(dir / name, ec)) return dir / name;
    if (auto it = by_name.find(ToLower(name)); it != by_name.end()) return it->second;
    return {};
  }
  fs::path FindStem(const std::string& stem) const {
    auto it = by_stem.find(ToLower(stem));
    return it != by_stem.end() && it->second.size() == 1 ? it->second.front() : fs::path();
  }
};

void ReadPerImageFiles(const SceneInput& input, CalibrationFormat format, const ImageIndex& index,
                       Scene* scene) {
  const bool mve = format == CalibrationFormat::kMveCam;
  const auto files = FilesWithExtension(input.cameras, mve ? ".cam" : ".camera");
  uint32_t next_id = 1;
  for (const fs::path& file : files) {
    // Strecha names "0000.jpg.camera"; .cam files are named after the image stem.
    const std::string stem = file.stem().string();
    fs::path image = index.Find(input.images, stem);
    if (image.empty() || !IsImageExtension(image)) image = index.FindStem(stem);
    if (image.empty() && fs::path(stem).has_extension())
      image = index.FindStem(fs::path(stem).stem().string());
    if (image.empty())
      throw InputError(file, fmt::format("refers to image '{}' which is missing in {}", stem,
                                         input.images.string()));
    View view;
    view.id = next_id++;
    view.name = fs::relative(image, input.images).generic_string();
    view.image_path = image;
    view.camera_id = view.id;  // one camera per file
    Camera camera;
    if (mve) {
      const CamFile cam = ReadCamFile(file);
      const cv::Size size = ReadImageSize(image);
      camera = CameraFromCamFile(cam, size.width, size.height, file);
      view.R = cam.R;
      view.t = cam.t;
    } else {
      const StrechaCamera s = ReadStrechaCamera(file);
      camera = s.camera;
      view.R = s.R;
      view.t = s.t;
    }
    scene->cameras.emplace(view.camera_id, camera);
    scene->views.push_back(std::move(view));
  }
  if (scene->views.empty())
    throw InputError(input.cameras, mve ? "no .cam files found" : "no .camera files found");
  std::sort(scene->views.begin(), scene->views.end(),
            [](const View& a, const View& b) { return a.name < b.name; });
}

}  // namespace

CalibrationFormat DetectCalibrationFormat(const fs::path& path, fs::path* model_dir) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "calibration path not found");
  fs::path dir = path;
  if (!fs::is_directory(path, ec)) {
    const std::string ext = ToLower(path.extension().string());
    if (ext == ".txt" || ext == ".bin")
      dir = path.parent_path();
    else
      throw InputError(path, "expected a COLMAP model folder or a folder of .cam/.camera files");
  }
  CalibrationFormat format;
  if (HasColmapModel(dir, &format) || HasColmapModel(dir / "0", &format)) {
    *model_dir = HasColmapModel(dir, &format) ? dir : dir / "0";
    HasColmapModel(*model_dir, &format);
    return format;
  }
  *model_dir = dir;
  if (!FilesWithExtension(dir, ".cam").empty()) return CalibrationFormat::kMveCam;
  if (!FilesWithExtension(dir, ".camera").empty()) return CalibrationFormat::kStrecha;
  throw InputError(dir,
                   "no calibration found (expected COLMAP cameras/images .txt or .bin, "
                   ".cam files, or .camera files)");
}

SceneInput ResolveSceneFolder(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir, "scene folder not found");
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "is not a folder");
  SceneInput in;
  // TwinTex / authors' layout.
  const fs::path scene_dir = FindCaseInsensitive(dir, "Scene");
  const fs::path mesh_dir = FindCaseInsensitive(dir, "Mesh");
  if (IsDir(scene_dir) && IsDir(mesh_dir)) {
    in.layout = "twintex";
    in.images = scene_dir;
    in.cameras = scene_dir;
    in.mesh = FindCaseInsensitive(mesh_dir, "simplify_mesh.ply");
    if (in.mesh.empty()) throw InputError(mesh_dir, "TwinTex layout without simplify_mesh.ply");
    in.occluder_mesh = FindCaseInsensitive(mesh_dir, "original_mesh.ply");
    return in;
  }
  // COLMAP workspace / ../shared/datasets layout.
  const fs::path images = dir / "images";
  if (IsDir(images)) {
    in.layout = "colmap";
    in.images = images;
    CalibrationFormat f;
    for (const fs::path& c : {dir / "sparse" / "0", dir / "sparse"})
      if (HasColmapModel(c, &f)) {
        in.cameras = c;
        break;
      }
    if (in.cameras.empty()) {
      for (const fs::path& c : {dir / "cams", dir / "strecha"})
        if (IsDir(c)) {
          in.cameras = c;
          in.layout = "files";
          break;
        }
    }
    if (in.cameras.empty())
      throw InputError(dir,
                       "has images/ but no calibration (sparse/, sparse/0/, cams/ or strecha/)");
    for (const char* m : {"proxy.ply", "proxy.obj"})
      if (fs::exists(dir / m, ec)) {
        in.mesh = dir / m;
        break;
      }
    return in;
  }
  throw InputError(dir,
                   "not a recognised scene folder (expected Scene/ + Mesh/, or images/ + "
                   "sparse/)");
}

Scene LoadScene(const SceneInput& input, const SceneLoadOptions& options) {
  Scene scene;
  if (input.cameras.empty()) throw InputError("--cameras", "no calibration given");
  if (input.images.empty()) throw InputError("--images", "no image folder given");
  if (!IsDir(input.images)) throw InputError(input.images, "image folder not found");
  fs::path model_dir;
  scene.format = DetectCalibrationFormat(input.cameras, &model_dir);
  scene.cameras_path = model_dir;
  scene.images_dir = input.images;
  scene.layout = input.layout;
  const ImageIndex index(input.images);
  switch (scene.format) {
    case CalibrationFormat::kColmapText:
      ReadColmapText(model_dir, &scene);
      break;
    case CalibrationFormat::kColmapBinary:
      ReadColmapBinary(model_dir, &scene);
      break;
    case CalibrationFormat::kMveCam:
    case CalibrationFormat::kStrecha:
      ReadPerImageFiles(input, scene.format, index, &scene);
      break;
  }
  const bool colmap = scene.format == CalibrationFormat::kColmapText ||
                      scene.format == CalibrationFormat::kColmapBinary;
  const fs::path images_file =
      model_dir / (scene.format == CalibrationFormat::kColmapText ? "images.txt" : "images.bin");
  if (colmap) {
    for (View& v : scene.views) {
      v.image_path = index.Find(input.images, v.name);
      if (v.image_path.empty() && options.check_images)
        throw InputError(images_file, fmt::format("image {} refers to '{}' which is missing in {}",
                                                  v.id, v.name, input.images.string()));
    }
  }
  if (options.check_images) {
    // Header reads only; in parallel for scenes of thousands of photos.
    std::vector<cv::Size> sizes(scene.views.size());
    tbb::parallel_for(size_t(0), scene.views.size(),
                      [&](size_t i) { sizes[i] = ReadImageSize(scene.views[i].image_path); });
    for (size_t i = 0; i < scene.views.size(); ++i) {
      const Camera& cam = scene.CameraOf(scene.views[i]);
      if (sizes[i].width != cam.width || sizes[i].height != cam.height)
        throw InputError(scene.views[i].image_path,
                         fmt::format("image is {}x{} but its calibration says {}x{}",
                                     sizes[i].width, sizes[i].height, cam.width, cam.height));
    }
  }
  if (!input.mesh.empty()) {
    scene.mesh = ReadMesh(input.mesh, &scene.mesh_cleanup);
    scene.mesh_path = input.mesh;
  }
  scene.SetOrigin(ChooseLocalOrigin(scene));
  return scene;
}

}  // namespace twintex
