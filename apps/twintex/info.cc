// twintex info: validate and summarise a scene.
#include <fmt/format.h>

#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "twintex/scene/scene_loader.h"

namespace twintex::cli {
namespace {

nlohmann::json SceneSummary(const Scene& s) {
  nlohmann::json j;
  j["layout"] = s.layout;
  j["calibration_format"] = std::string(CalibrationFormatName(s.format));
  j["calibration"] = s.cameras_path.string();
  j["images"] = s.images_dir.string();
  j["origin"] = {s.origin.x(), s.origin.y(), s.origin.z()};
  j["num_cameras"] = s.views.size();
  j["num_intrinsics"] = s.cameras.size();
  j["num_points3d"] = s.points3d.size();
  for (const auto& [id, c] : s.cameras) {
    nlohmann::json cj = {{"id", id},
                         {"model", std::string(CameraModelName(c.model))},
                         {"width", c.width},
                         {"height", c.height},
                         {"params", c.params}};
    j["intrinsics"].push_back(cj);
  }
  for (const View& v : s.views) {
    const Eigen::Vector3d C = v.Center() + s.origin;
    j["views"].push_back({{"id", v.id},
                          {"image", v.name},
                          {"path", v.image_path.string()},
                          {"camera", v.camera_id},
                          {"center", {C.x(), C.y(), C.z()}}});
  }
  if (s.mesh) {
    const BoundingBox b = s.mesh->Bounds();
    std::map<size_t, size_t> sizes;
    for (size_t f = 0; f < s.mesh->NumFaces(); ++f) ++sizes[s.mesh->FaceSize(f)];
    nlohmann::json mj = {
        {"path", s.mesh_path.string()},
        {"vertices", s.mesh->vertices.size()},
        {"faces", s.mesh->NumFaces()},
        {"triangles", sizes[3]},
        {"quads", sizes[4]},
        {"polygons", s.mesh->NumFaces() - sizes[3] - sizes[4]},
        {"degenerate_faces_skipped", s.mesh_cleanup.degenerate_faces},
        {"bbox_min",
         {b.min.x() + s.origin.x(), b.min.y() + s.origin.y(), b.min.z() + s.origin.z()}},
        {"bbox_max",
         {b.max.x() + s.origin.x(), b.max.y() + s.origin.y(), b.max.z() + s.origin.z()}}};
    j["mesh"] = mj;
  }
  return j;
}

void PrintSummary(const Scene& s, const nlohmann::json& j) {
  std::map<std::string, int> size_counts;
  for (const View& v : s.views) {
    const Camera& c = s.CameraOf(v);
    ++size_counts[fmt::format("{}x{} {}", c.width, c.height, CameraModelName(c.model))];
  }
  fmt::print("Layout        {}\n", s.layout);
  fmt::print("Calibration   {} ({})\n", s.cameras_path.string(), CalibrationFormatName(s.format));
  fmt::print("Images        {}\n", s.images_dir.string());
  fmt::print("Cameras       {} ({} intrinsics)\n", s.views.size(), s.cameras.size());
  for (const auto& [k, n] : size_counts) fmt::print("              {} x {}\n", n, k);
  fmt::print("Images check  all {} present, sizes match calibration\n", s.views.size());
  fmt::print("Points3D      {}\n", s.points3d.size());
  if (s.mesh) {
    const auto& m = j["mesh"];
    fmt::print("Mesh          {}: {} vertices, {} faces ({} triangles, {} quads, {} polygons)",
               s.mesh_path.string(), m["vertices"].get<size_t>(), m["faces"].get<size_t>(),
               m["triangles"].get<size_t>(), m["quads"].get<size_t>(), m["polygons"].get<size_t>());
    if (s.mesh_cleanup.degenerate_faces)
      fmt::print(", {} degenerate faces skipped", s.mesh_cleanup.degenerate_faces);
    fmt::print("\n");
    const auto& lo = m["bbox_min"];
    const auto& hi = m["bbox_max"];
    fmt::print("Bounding box  [{:.3f} {:.3f} {:.3f}] .. [{:.3f} {:.3f} {:.3f}]\n",
               lo[0].get<double>(), lo[1].get<double>(), lo[2].get<double>(), hi[0].get<double>(),
               hi[1].get<double>(), hi[2].get<double>());
  } else {
    fmt::print("Mesh          none\n");
  }
  if (!s.origin.isZero())
    fmt::print("Local origin  {:.3f} {:.3f} {:.3f} (georeferenced coordinates)\n", s.origin.x(),
               s.origin.y(), s.origin.z());
  fmt::print("\n{:>5}  {:<28} {:>6}  {:<16} {:>11}  {}\n", "id", "image", "camera", "model", "size",
             "centre");
  for (const View& v : s.views) {
    const Camera& c = s.CameraOf(v);
    const Eigen::Vector3d C = v.Center() + s.origin;
    fmt::print("{:>5}  {:<28} {:>6}  {:<16} {:>11}  {:.3f} {:.3f} {:.3f}\n", v.id, v.name,
               v.camera_id, CameraModelName(c.model), fmt::format("{}x{}", c.width, c.height),
               C.x(), C.y(), C.z());
  }
}

}  // namespace

void RegisterInfo(CLI::App* app) {
  auto* cmd = app->add_subcommand("info", "Validate and summarise a scene");
  auto args = std::make_shared<SceneArgs>();
  auto json = std::make_shared<bool>(false);
  args->Add(cmd);
  cmd->add_flag("--json", *json, "Print the summary as JSON");
  cmd->callback([args, json] {
    const Scene scene = LoadScene(args->Resolve());
    const nlohmann::json j = SceneSummary(scene);
    if (*json)
      std::cout << j.dump(2) << "\n";
    else
      PrintSummary(scene, j);
  });
}

}  // namespace twintex::cli
