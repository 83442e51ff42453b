#include "twintex/synth/model_builder.h"

namespace twintex::synth {

int ModelBuilder::AddMaterial(const cv::Mat& texture) {
  model_.atlases.push_back(texture);
  model_.mesh.material_names.push_back("material_" + std::to_string(model_.atlases.size() - 1));
  return static_cast<int>(model_.atlases.size() - 1);
}

int ModelBuilder::AddGroup(const std::string& name) {
  model_.mesh.group_names.push_back(name);
  return static_cast<int>(model_.mesh.group_names.size() - 1);
}

size_t ModelBuilder::AddPolygon(const std::vector<Eigen::Vector3d>& corners,
                                const std::vector<Eigen::Vector2d>& uvs, int material, int group) {
  PolygonMesh& m = model_.mesh;
  std::vector<uint32_t> ids, tids;
  for (size_t i = 0; i < corners.size(); ++i) {
    ids.push_back(static_cast<uint32_t>(m.vertices.size()));
    m.vertices.push_back(corners[i]);
    tids.push_back(static_cast<uint32_t>(m.texcoords.size()));
    m.texcoords.push_back(uvs[i]);
  }
  m.AddFace(ids, tids, group, material);
  return m.NumFaces() - 1;
}

size_t ModelBuilder::AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c, const Eigen::Vector3d& d, int material,
                             Eigen::Vector4d r, int group) {
  return AddPolygon({a, b, c, d}, {{r[0], r[1]}, {r[2], r[1]}, {r[2], r[3]}, {r[0], r[3]}},
                    material, group);
}

size_t ModelBuilder::AddBox(const Eigen::Vector3d& c, const Eigen::Vector3d& h,
                            const Eigen::Matrix3d& axes, int material, int group) {
  const Eigen::Vector3d x = axes.col(0) * h.x(), y = axes.col(1) * h.y(), z = axes.col(2) * h.z();
  auto p = [&](int sx, int sy, int sz) { return Eigen::Vector3d(c + sx * x + sy * y + sz * z); };
  const size_t first = model_.mesh.NumFaces();
  AddQuad(p(-1, -1, -1), p(1, -1, -1), p(1, -1, 1), p(-1, -1, 1), material, {0, 0, 1, 1}, group);
  AddQuad(p(1, -1, -1), p(1, 1, -1), p(1, 1, 1), p(1, -1, 1), material, {0, 0, 1, 1}, group);
  AddQuad(p(1, 1, -1), p(-1, 1, -1), p(-1, 1, 1), p(1, 1, 1), material, {0, 0, 1, 1}, group);
  AddQuad(p(-1, 1, -1), p(-1, -1, -1), p(-1, -1, 1), p(-1, 1, 1), material, {0, 0, 1, 1}, group);
  AddQuad(p(-1, -1, 1), p(1, -1, 1), p(1, 1, 1), p(-1, 1, 1), material, {0, 0, 1, 1}, group);
  AddQuad(p(-1, 1, -1), p(1, 1, -1), p(1, -1, -1), p(-1, -1, -1), material, {0, 0, 1, 1}, group);
  return first;
}

void ModelBuilder::Append(const ModelBuilder& other) {
  const int material_base = static_cast<int>(model_.atlases.size());
  const int group_base = static_cast<int>(model_.mesh.group_names.size());
  for (const cv::Mat& t : other.model_.atlases) AddMaterial(t);
  for (const auto& g : other.model_.mesh.group_names) AddGroup(g);
  const PolygonMesh& o = other.model_.mesh;
  for (size_t f = 0; f < o.NumFaces(); ++f) {
    std::vector<Eigen::Vector3d> corners;
    std::vector<Eigen::Vector2d> uvs;
    for (size_t i = 0; i < o.FaceSize(f); ++i) {
      corners.push_back(o.vertices[o.Face(f)[i]]);
      uvs.push_back(o.texcoords[o.FaceTexcoords(f)[i]]);
    }
    const int g = o.face_group.empty() || o.face_group[f] < 0 ? -1 : o.face_group[f] + group_base;
    AddPolygon(corners, uvs, o.face_material[f] + material_base, g);
  }
}

}  // namespace twintex::synth
