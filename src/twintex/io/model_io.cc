#include "twintex/io/model_io.h"

#include <fmt/format.h>
#include <fmt/os.h>

#include <Eigen/Geometry>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "twintex/core/error.h"
#include "twintex/core/triangulate.h"
#include "twintex/io/file_util.h"
#include "twintex/io/mesh_io.h"

#include <tiny_gltf.h>

namespace twintex {
namespace fs = std::filesystem;

void WriteTexturedObj(const fs::path& dir, const std::string& name, const TexturedModel& model) {
  const PolygonMesh& m = model.mesh;
  {
    auto mtl = fmt::output_file((dir / (name + ".mtl")).string());
    for (size_t k = 0; k < model.atlases.size(); ++k) {
      const std::string png = fmt::format("{}_atlas_{}.png", name, k);
      mtl.print("newmtl atlas_{}\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd {}\n\n", k, png);
      if (!cv::imwrite((dir / png).string(), model.atlases[k]))
        throw InputError(dir / png, "cannot write texture");
    }
  }
  auto obj = fmt::output_file((dir / (name + ".obj")).string());
  obj.print("# written by twintex\nmtllib {}.mtl\n", name);
  for (const auto& v : m.vertices) {
    const Eigen::Vector3d w = v + model.origin;
    obj.print("v {:.17g} {:.17g} {:.17g}\n", w.x(), w.y(), w.z());
  }
  for (const auto& t : m.texcoords) obj.print("vt {:.9g} {:.9g}\n", t.x(), t.y());
  int32_t current = -2;
  for (size_t f = 0; f < m.NumFaces(); ++f) {
    const int32_t mat = m.face_material.empty() ? -1 : m.face_material[f];
    if (mat != current && mat >= 0) obj.print("usemtl atlas_{}\n", mat);
    current = mat;
    obj.print("f");
    const auto face = m.Face(f);
    for (size_t i = 0; i < face.size(); ++i) {
      if (m.HasTexcoords()) obj.print(" {}/{}", face[i] + 1, m.FaceTexcoords(f)[i] + 1);
      else obj.print(" {}", face[i] + 1);
    }
    obj.print("\n");
  }
}

TexturedModel ReadTexturedObj(const fs::path& path) {
  TexturedModel model;
  model.mesh = ReadObj(path);
  // mtllib statements, then newmtl / map_Kd pairs.
  const std::string obj = ReadFileBytes(path);
  std::map<std::string, fs::path> maps;
  size_t pos = 0;
  while ((pos = obj.find("mtllib", pos)) != std::string::npos) {
    if (pos != 0 && obj[pos - 1] != '\n') {
      pos += 6;
      continue;
    }
    const size_t eol = obj.find('\n', pos);
    const auto tok = SplitWhitespace(std::string_view(obj).substr(pos, eol - pos));
    pos = eol;
    if (tok.size() < 2) continue;
    const fs::path mtl_path = path.parent_path() / std::string(tok[1]);
    const std::string mtl = ReadFileBytes(mtl_path);
    std::string current;
    size_t p = 0;
    while (p < mtl.size()) {
      size_t e = mtl.find('\n', p);
      if (e == std::string::npos) e = mtl.size();
      const auto t = SplitWhitespace(std::string_view(mtl).substr(p, e - p));
      p = e + 1;
      if (t.size() >= 2 && t[0] == "newmtl") current = std::string(t[1]);
      if (t.size() >= 2 && t[0] == "map_Kd") maps[current] = mtl_path.parent_path() / std::string(t.back());
    }
  }
  for (const std::string& name : model.mesh.material_names) {
    const auto it = maps.find(name);
    if (it == maps.end()) throw InputError(path, "material '" + name + "' has no map_Kd texture");
    cv::Mat img = cv::imread(it->second.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw InputError(it->second, "cannot read texture");
    model.atlases.push_back(img);
  }
  return model;
}

TexturedModel ReadTexturedModel(const fs::path& path) {
  const std::string ext = ToLower(path.extension().string());
  if (ext == ".obj") return ReadTexturedObj(path);
  if (ext == ".glb") return ReadGlb(path);
  throw InputError(path, "unknown model format (expected .obj or .glb)");
}

namespace {

int AddBufferView(tinygltf::Model* g, const void* data, size_t bytes, int target) {
  auto& buf = g->buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  if (target) view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  g->bufferViews.push_back(view);
  return static_cast<int>(g->bufferViews.size() - 1);
}

template <typename T>
int AddAccessor(tinygltf::Model* g, const std::vector<T>& data, int components, int type,
                int component_type, int target, bool minmax) {
  const size_t count = data.size() / components;
  tinygltf::Accessor a;
  a.bufferView = AddBufferView(g, data.data(), data.size() * sizeof(T), target);
  a.componentType = component_type;
  a.count = count;
  a.type = type;
  if (minmax) {
    a.minValues.assign(components, std::numeric_limits<double>::infinity());
    a.maxValues.assign(components, -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < count; ++i)
      for (int c = 0; c < components; ++c) {
        a.minValues[c] = std::min<double>(a.minValues[c], data[i * components + c]);
        a.maxValues[c] = std::max<double>(a.maxValues[c], data[i * components + c]);
      }
  }
  g->accessors.push_back(a);
  return static_cast<int>(g->accessors.size() - 1);
}

}  // namespace

void WriteGlb(const fs::path& path, const TexturedModel& model) {
  const PolygonMesh& m = model.mesh;
  tinygltf::Model g;
  g.asset.version = "2.0";
  g.asset.generator = "twintex";
  g.buffers.emplace_back();
  g.extensionsUsed.push_back("KHR_materials_unlit");

  // Textures and materials.
  for (size_t k = 0; k < model.atlases.size(); ++k) {
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", model.atlases[k], png)) throw InputError(path, "cannot encode texture");
    tinygltf::Image image;
    image.mimeType = "image/png";
    image.bufferView = AddBufferView(&g, png.data(), png.size(), 0);
    image.name = fmt::format("atlas_{}", k);
    g.images.push_back(image);
  }
  if (!model.atlases.empty()) {
    tinygltf::Sampler s;
    s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    s.wrapS = s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    g.samplers.push_back(s);
  }
  for (size_t k = 0; k < model.atlases.size(); ++k) {
    tinygltf::Texture t;
    t.sampler = 0;
    t.source = static_cast<int>(k);
    g.textures.push_back(t);
    tinygltf::Material mat;
    mat.name = fmt::format("atlas_{}", k);
    mat.pbrMetallicRoughness.baseColorTexture.index = static_cast<int>(k);
    mat.pbrMetallicRoughness.metallicFactor = 0.0;
    mat.pbrMetallicRoughness.roughnessFactor = 1.0;
    mat.doubleSided = true;
    mat.extensions["KHR_materials_unlit"] = tinygltf::Value(tinygltf::Value::Object());
    g.materials.push_back(mat);
  }

  // One primitive per material (faces without a material go into an untextured primitive).
  std::map<int32_t, std::vector<size_t>> faces_by_material;
  for (size_t f = 0; f < m.NumFaces(); ++f)
    faces_by_material[m.face_material.empty() ? -1 : m.face_material[f]].push_back(f);
  tinygltf::Mesh mesh;
  for (const auto& [material, faces] : faces_by_material) {
    std::vector<float> pos, nrm, uv;
    std::vector<uint32_t> idx;
    const bool textured = material >= 0 && m.HasTexcoords();
    for (size_t f : faces) {
      const auto face = m.Face(f);
      std::vector<Eigen::Vector3d> corners;
      for (uint32_t v : face) corners.push_back(m.vertices[v]);
      const Eigen::Vector3d n = m.FaceAreaNormal(f).normalized();
      const uint32_t base = static_cast<uint32_t>(pos.size() / 3);
      for (size_t i = 0; i < face.size(); ++i) {
        for (int a = 0; a < 3; ++a) {
          pos.push_back(static_cast<float>(corners[i][a]));
          nrm.push_back(static_cast<float>(n[a]));
        }
        if (textured) {
          const Eigen::Vector2d t = m.texcoords[m.FaceTexcoords(f)[i]];
          uv.push_back(static_cast<float>(t.x()));
          uv.push_back(static_cast<float>(1.0 - t.y()));  // glTF: origin top-left
        }
      }
      for (const auto& tri : TriangulatePolygon(corners))
        for (uint32_t c : tri) idx.push_back(base + c);
    }
    if (idx.empty()) continue;
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] = AddAccessor(&g, pos, 3, TINYGLTF_TYPE_VEC3,
                                              TINYGLTF_COMPONENT_TYPE_FLOAT,
                                              TINYGLTF_TARGET_ARRAY_BUFFER, true);
    prim.attributes["NORMAL"] = AddAccessor(&g, nrm, 3, TINYGLTF_TYPE_VEC3,
                                            TINYGLTF_COMPONENT_TYPE_FLOAT,
                                            TINYGLTF_TARGET_ARRAY_BUFFER, false);
    if (textured)
      prim.attributes["TEXCOORD_0"] = AddAccessor(&g, uv, 2, TINYGLTF_TYPE_VEC2,
                                                  TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                  TINYGLTF_TARGET_ARRAY_BUFFER, false);
    prim.indices = AddAccessor(&g, idx, 1, TINYGLTF_TYPE_SCALAR,
                               TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                               TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER, false);
    if (material >= 0 && material < static_cast<int32_t>(g.materials.size()))
      prim.material = material;
    mesh.primitives.push_back(prim);
  }
  g.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "proxy";
  if (!model.origin.isZero()) node.translation = {model.origin.x(), model.origin.y(), model.origin.z()};
  g.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  g.scenes.push_back(scene);
  g.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&g, path.string(), /*embedImages=*/false,
                                   /*embedBuffers=*/true, /*prettyPrint=*/false,
                                   /*writeBinary=*/true))
    throw InputError(path, "cannot write GLB");
}

TexturedModel ReadGlb(const fs::path& path) {
  tinygltf::Model g;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  if (!loader.LoadBinaryFromFile(&g, &err, &warn, path.string()))
    throw InputError(path, "cannot read GLB: " + err);
  TexturedModel model;
  if (!g.nodes.empty() && g.nodes[0].translation.size() == 3)
    model.origin = {g.nodes[0].translation[0], g.nodes[0].translation[1], g.nodes[0].translation[2]};
  for (const auto& image : g.images) {
    cv::Mat rgba(image.height, image.width, image.component == 4 ? CV_8UC4 : CV_8UC3,
                 const_cast<unsigned char*>(image.image.data()));
    cv::Mat bgr;
    cv::cvtColor(rgba, bgr, image.component == 4 ? cv::COLOR_RGBA2BGR : cv::COLOR_RGB2BGR);
    model.atlases.push_back(bgr);
  }
  auto read_floats = [&](int accessor, int components) {
    const auto& a = g.accessors.at(accessor);
    const auto& v = g.bufferViews.at(a.bufferView);
    const auto& b = g.buffers.at(v.buffer);
    const size_t stride = v.byteStride ? v.byteStride : components * sizeof(float);
    std::vector<float> out(a.count * components);
    for (size_t i = 0; i < a.count; ++i)
      std::memcpy(&out[i * components], b.data.data() + v.byteOffset + a.byteOffset + i * stride,
                  components * sizeof(float));
    return out;
  };
  for (const auto& mesh : g.meshes)
    for (const auto& prim : mesh.primitives) {
      const auto pos = read_floats(prim.attributes.at("POSITION"), 3);
      std::vector<float> uv;
      if (prim.attributes.count("TEXCOORD_0")) uv = read_floats(prim.attributes.at("TEXCOORD_0"), 2);
      const uint32_t base = static_cast<uint32_t>(model.mesh.vertices.size());
      const uint32_t uv_base = static_cast<uint32_t>(model.mesh.texcoords.size());
      for (size_t i = 0; i < pos.size() / 3; ++i)
        model.mesh.vertices.emplace_back(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
      for (size_t i = 0; i < uv.size() / 2; ++i)
        model.mesh.texcoords.emplace_back(uv[2 * i], 1.0 - uv[2 * i + 1]);
      const auto& a = g.accessors.at(prim.indices);
      const auto& v = g.bufferViews.at(a.bufferView);
      const unsigned char* p = g.buffers.at(v.buffer).data.data() + v.byteOffset + a.byteOffset;
      for (size_t i = 0; i + 2 < a.count; i += 3) {
        uint32_t tri[3];
        for (int c = 0; c < 3; ++c) {
          const size_t k = i + c;
          switch (a.componentType) {
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: tri[c] = reinterpret_cast<const uint32_t*>(p)[k]; break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: tri[c] = reinterpret_cast<const uint16_t*>(p)[k]; break;
            default: tri[c] = p[k];
          }
        }
        const uint32_t ids[3] = {base + tri[0], base + tri[1], base + tri[2]};
        const uint32_t uvs[3] = {uv_base + tri[0], uv_base + tri[1], uv_base + tri[2]};
        model.mesh.AddFace(ids, uv.empty() ? std::span<const uint32_t>() : std::span<const uint32_t>(uvs),
                           -1, prim.material);
      }
    }
  return model;
}

}  // namespace twintex
