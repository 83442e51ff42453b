#include "twintex/io/model_io.h"

#include <fmt/format.h>
#include <fmt/os.h>
#include <tbb/parallel_for.h>
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <span>

#include "twintex/core/error.h"
#include "twintex/core/triangulate.h"
#include "twintex/io/file_util.h"
#include "twintex/io/image_io.h"
#include "twintex/io/mesh_io.h"
#include "twintex/io/png_encode.h"

namespace twintex {
namespace fs = std::filesystem;

EncodedAtlases EncodeAtlases(const TexturedModel& model, const fs::path& destination) {
  EncodedAtlases png(model.atlases.size());
  std::vector<std::string> failed(png.size());
  tbb::parallel_for(size_t(0), png.size(), [&](size_t k) {
    try {
      png[k] = EncodePng(model.atlases[k]);
    } catch (const std::exception& e) {
      failed[k] = e.what();
    }
  });
  for (size_t k = 0; k < png.size(); ++k)
    if (!failed[k].empty())
      throw InputError(destination, fmt::format("cannot encode atlas {} as PNG: {}", k, failed[k]));
  return png;
}

void WriteTexturedObj(const fs::path& dir, const std::string& name, const TexturedModel& model,
                      const EncodedAtlases* png) {
  const PolygonMesh& m = model.mesh;
  EncodedAtlases own;
  if (!png) own = EncodeAtlases(model, dir / (name + ".obj")), png = &own;
  {
    auto mtl = fmt::output_file((dir / (name + ".mtl")).string());
    for (size_t k = 0; k < model.atlases.size(); ++k) {
      const std::string file = fmt::format("{}_atlas_{}.png", name, k);
      mtl.print("newmtl atlas_{}\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd {}\n\n", k, file);
      const std::vector<unsigned char>& bytes = (*png)[k];
      WriteFileAtomically(
          dir / file, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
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
      if (m.HasTexcoords())
        obj.print(" {}/{}", face[i] + 1, m.FaceTexcoords(f)[i] + 1);
      else
        obj.print(" {}", face[i] + 1);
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
      if (t.size() >= 2 && t[0] == "map_Kd")
        maps[current] = mtl_path.parent_path() / std::string(t.back());
    }
  }
  for (const std::string& name : model.mesh.material_names) {
    const auto it = maps.find(name);
    if (it == maps.end()) throw InputError(path, "material '" + name + "' has no map_Kd texture");
    model.atlases.push_back(ReadImage(it->second));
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

void WriteGlb(const fs::path& path, const TexturedModel& model, const EncodedAtlases* encoded) {
  const PolygonMesh& m = model.mesh;
  EncodedAtlases own;
  if (!encoded) own = EncodeAtlases(model, path), encoded = &own;
  tinygltf::Model g;
  g.asset.version = "2.0";
  g.asset.generator = "twintex";
  g.buffers.emplace_back();
  g.extensionsUsed.push_back("KHR_materials_unlit");

  // Textures and materials.
  for (size_t k = 0; k < model.atlases.size(); ++k) {
    const std::vector<unsigned char>& png = (*encoded)[k];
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
    std::vector<float> pos, nrm, uv, plane;
    std::vector<uint32_t> idx;
    const bool textured = material >= 0 && m.HasTexcoords();
    const bool planes = model.face_plane.size() == m.NumFaces();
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
        if (planes) plane.push_back(static_cast<float>(model.face_plane[f]));
      }
      for (const auto& tri : TriangulatePolygon(corners))
        for (uint32_t c : tri) idx.push_back(base + c);
    }
    if (idx.empty()) continue;
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] =
        AddAccessor(&g, pos, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT,
                    TINYGLTF_TARGET_ARRAY_BUFFER, true);
    prim.attributes["NORMAL"] =
        AddAccessor(&g, nrm, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT,
                    TINYGLTF_TARGET_ARRAY_BUFFER, false);
    if (textured)
      prim.attributes["TEXCOORD_0"] =
          AddAccessor(&g, uv, 2, TINYGLTF_TYPE_VEC2, TINYGLTF_COMPONENT_TYPE_FLOAT,
                      TINYGLTF_TARGET_ARRAY_BUFFER, false);
    // The proxy plane of each vertex (an application-specific attribute, glTF 2.0 §3.7.2.1):
    // a viewer names the plane under the cursor. Float: exact for ids below 2^24.
    if (planes)
      prim.attributes["_PLANE"] =
          AddAccessor(&g, plane, 1, TINYGLTF_TYPE_SCALAR, TINYGLTF_COMPONENT_TYPE_FLOAT,
                      TINYGLTF_TARGET_ARRAY_BUFFER, false);
    prim.indices =
        AddAccessor(&g, idx, 1, TINYGLTF_TYPE_SCALAR, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                    TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER, false);
    if (material >= 0 && material < static_cast<int32_t>(g.materials.size()))
      prim.material = material;
    mesh.primitives.push_back(prim);
  }
  g.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "proxy";
  if (!model.origin.isZero())
    node.translation = {model.origin.x(), model.origin.y(), model.origin.z()};
  g.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  if (model.up.squaredNorm() > 0) {
    // glTF is y-up: the root node turns the scene's up into +y (the smallest such rotation), so
    // viewers show the building standing; the proxy node below keeps the scene's frame.
    const Eigen::Quaterniond q =
        Eigen::Quaterniond::FromTwoVectors(model.up.normalized(), Eigen::Vector3d::UnitY());
    tinygltf::Node root;
    root.name = "y_up";
    root.children = {0};
    root.rotation = {q.x(), q.y(), q.z(), q.w()};
    g.nodes.push_back(root);
    scene.nodes = {1};
  }
  g.scenes.push_back(scene);
  g.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&g, path.string(), /*embedImages=*/false,
                                   /*embedBuffers=*/true, /*prettyPrint=*/false,
                                   /*writeBinary=*/true))
    throw InputError(path, "cannot write GLB");
}

namespace {

// Decodes a glTF image through twintex's own reader (size limits before allocation, truncation
// checks) instead of tinygltf's stb_image. The pixels stay in OpenCV's BGR order: ReadGlb is
// their only reader, and a round trip through RGB would convert every atlas twice.
bool LoadGltfImage(tinygltf::Image* image, const int index, std::string* err, std::string*, int,
                   int, const unsigned char* bytes, int size, void* user) {
  const fs::path& path = *static_cast<const fs::path*>(user);
  try {
    const cv::Mat bgr = DecodeImage(
        std::string_view(reinterpret_cast<const char*>(bytes), size_t(std::max(size, 0))),
        fmt::format("{} (image {})", path.string(), index));
    image->width = bgr.cols;
    image->height = bgr.rows;
    image->component = 3;
    image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image->image.assign(bgr.data, bgr.data + bgr.total() * 3);
    return true;
  } catch (const InputError& e) {
    if (err) *err += e.message();
    return false;
  }
}

// The bytes of an accessor, every element checked to lie inside its buffer.
struct AccessorView {
  const unsigned char* data = nullptr;
  size_t count = 0, stride = 0;
};

AccessorView ViewAccessor(const tinygltf::Model& g, int index, int type, std::span<const int> kinds,
                          const fs::path& path, const char* what) {
  if (index < 0 || size_t(index) >= g.accessors.size())
    throw InputError(path, fmt::format("{}: accessor {} does not exist", what, index));
  const tinygltf::Accessor& a = g.accessors[size_t(index)];
  if (a.sparse.isSparse)
    throw InputError(path, fmt::format("{}: sparse accessors are not supported", what));
  if (a.type != type || std::find(kinds.begin(), kinds.end(), a.componentType) == kinds.end())
    throw InputError(path, fmt::format("{}: accessor {} has an unexpected type", what, index));
  if (a.bufferView < 0 || size_t(a.bufferView) >= g.bufferViews.size())
    throw InputError(path, fmt::format("{}: accessor {} has no valid bufferView", what, index));
  const tinygltf::BufferView& v = g.bufferViews[size_t(a.bufferView)];
  if (v.buffer < 0 || size_t(v.buffer) >= g.buffers.size())
    throw InputError(path,
                     fmt::format("{}: bufferView {} has no valid buffer", what, a.bufferView));
  const std::vector<unsigned char>& b = g.buffers[size_t(v.buffer)].data;
  const size_t element = size_t(tinygltf::GetComponentSizeInBytes(a.componentType)) *
                         size_t(tinygltf::GetNumComponentsInType(a.type));
  const size_t stride = v.byteStride ? v.byteStride : element;
  // Unsigned 128-bit sums: offsets and counts from the file cannot overflow the check.
  using u128 = unsigned __int128;
  const u128 view_end = u128(v.byteOffset) + v.byteLength;
  const u128 used = a.count == 0 ? 0 : u128(a.count - 1) * stride + element;
  if (stride < element || view_end > b.size() || u128(a.byteOffset) + used > v.byteLength)
    throw InputError(path, fmt::format("{}: accessor {} ({} elements) runs past the end of its "
                                       "buffer",
                                       what, index, a.count));
  return {b.data() + v.byteOffset + a.byteOffset, a.count, stride};
}

std::vector<float> ReadFloats(const tinygltf::Model& g, int index, int type, const fs::path& path,
                              const char* what) {
  const int kinds[] = {TINYGLTF_COMPONENT_TYPE_FLOAT};
  const AccessorView view = ViewAccessor(g, index, type, kinds, path, what);
  const int components = tinygltf::GetNumComponentsInType(type);
  std::vector<float> out(view.count * components);
  for (size_t i = 0; i < view.count; ++i)
    std::memcpy(&out[i * components], view.data + i * view.stride, components * sizeof(float));
  for (float x : out)
    if (!std::isfinite(x))
      throw InputError(path, fmt::format("{}: value {} is not finite", what, x));
  return out;
}

// The atlas (glTF image) a material's base colour texture shows, or -1.
int MaterialImage(const tinygltf::Model& g, int material) {
  if (material < 0 || size_t(material) >= g.materials.size()) return -1;
  const int texture = g.materials[size_t(material)].pbrMetallicRoughness.baseColorTexture.index;
  if (texture < 0 || size_t(texture) >= g.textures.size()) return -1;
  const int source = g.textures[size_t(texture)].source;
  return source >= 0 && size_t(source) < g.images.size() ? source : -1;
}

// The GLB container and the JSON's buffer layout, checked before tinygltf sees them: tinygltf
// hands an image's bufferView to the decoder without checking that it lies in the buffer.
void CheckGlbLayout(std::string_view data, const fs::path& path) {
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, data.data() + at, 4);
    return v;
  };
  if (data.size() < 20 || data.substr(0, 4) != "glTF") throw InputError(path, "not a GLB file");
  if (u32(4) != 2) throw InputError(path, fmt::format("GLB version {} (expected 2)", u32(4)));
  if (u32(8) > data.size()) throw InputError(path, "truncated GLB (shorter than its header says)");
  const size_t json_length = u32(12);
  if (data.substr(16, 4) != "JSON" || json_length > data.size() - 20)
    throw InputError(path, "corrupt GLB (bad JSON chunk)");
  size_t bin_length = 0;
  const size_t bin_at = 20 + json_length;
  if (data.size() >= bin_at + 8 && data.substr(bin_at + 4, 4) == std::string_view("BIN\0", 4)) {
    bin_length = u32(bin_at);
    if (bin_length > data.size() - bin_at - 8) throw InputError(path, "truncated GLB (BIN chunk)");
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(data.substr(20, json_length));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("corrupt GLB JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(path, "corrupt GLB JSON (not an object)");
  auto list = [&](const char* name) {
    const auto it = j.find(name);
    if (it == j.end()) return nlohmann::json::array();
    if (!it->is_array()) throw InputError(path, fmt::format("GLB: '{}' is not a list", name));
    return *it;
  };
  auto count = [&](const nlohmann::json& o, const char* key, const char* what) -> uint64_t {
    if (!o.is_object()) throw InputError(path, fmt::format("GLB: a {} is not an object", what));
    const auto it = o.find(key);
    if (it == o.end()) return 0;
    if (!it->is_number_unsigned())
      throw InputError(path, fmt::format("GLB: {} {} is not a count", what, key));
    return it->get<uint64_t>();
  };
  const nlohmann::json buffers = list("buffers"), views = list("bufferViews");
  std::vector<uint64_t> buffer_length;
  for (const auto& b : buffers) {
    buffer_length.push_back(count(b, "byteLength", "buffer"));
    if (b.contains("uri"))
      throw InputError(path, "GLB refers to an external buffer (only self-contained GLB is read)");
    if (buffer_length.size() == 1 && buffer_length[0] > bin_length)
      throw InputError(path, "GLB buffer is longer than its BIN chunk");
    if (buffer_length.size() > 1) throw InputError(path, "GLB has more than one buffer");
  }
  for (const auto& v : views) {
    const uint64_t buffer = count(v, "buffer", "bufferView");
    const uint64_t offset = count(v, "byteOffset", "bufferView");
    const uint64_t length = count(v, "byteLength", "bufferView");
    if (buffer >= buffer_length.size() || offset > buffer_length[buffer] ||
        length > buffer_length[buffer] - offset)
      throw InputError(path, "GLB bufferView lies outside its buffer");
  }
  for (const char* name : {"images", "accessors"})
    for (const auto& x : list(name)) {
      if (name == std::string("images") && x.is_object() && x.contains("uri"))
        throw InputError(path, "GLB refers to an external image (only self-contained GLB is read)");
      if (x.is_object() && x.contains("bufferView") && count(x, "bufferView", name) >= views.size())
        throw InputError(path,
                         fmt::format("GLB: one of the {} refers to a missing bufferView", name));
    }
}

}  // namespace

TexturedModel ReadGlb(const fs::path& path) { return ReadGlbFromMemory(ReadFileBytes(path), path); }

TexturedModel ReadGlbFromMemory(std::string_view data, const fs::path& path) {
  tinygltf::Model g;
  tinygltf::TinyGLTF loader;
  fs::path image_path = path;
  loader.SetImageLoader(LoadGltfImage, &image_path);
  std::string err, warn;
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  if (data.size() > UINT32_MAX) throw InputError(path, "GLB larger than 4 GB");
  CheckGlbLayout(data, path);
  bool loaded = false;
  try {
    loaded = loader.LoadBinaryFromMemory(&g, &err, &warn, bytes, static_cast<unsigned>(data.size()),
                                         path.parent_path().string());
  } catch (const std::exception& e) {  // nlohmann::json inside tinygltf
    throw InputError(path, std::string("cannot read GLB: ") + e.what());
  }
  if (!loaded) {
    while (!err.empty() && err.back() == '\n') err.pop_back();
    std::replace(err.begin(), err.end(), '\n', ' ');
    throw InputError(path, "cannot read GLB: " + err);
  }
  TexturedModel model;
  if (!g.nodes.empty() && g.nodes[0].translation.size() == 3) {
    model.origin = {g.nodes[0].translation[0], g.nodes[0].translation[1],
                    g.nodes[0].translation[2]};
    if (!model.origin.allFinite()) throw InputError(path, "root node translation is not finite");
  }
  for (const tinygltf::Node& n : g.nodes)  // the parent's rotation to y-up, as WriteGlb writes it
    if (n.rotation.size() == 4 &&
        std::find(n.children.begin(), n.children.end(), 0) != n.children.end()) {
      const Eigen::Quaterniond q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
      if (!q.coeffs().allFinite() || std::abs(q.norm() - 1) > 1e-3)
        throw InputError(path, "a node's rotation is not a unit quaternion");
      model.up = q.normalized().conjugate() * Eigen::Vector3d::UnitY();
    }
  for (const auto& image : g.images) {  // BGR, as LoadGltfImage decoded them
    if (image.width <= 0 || image.height <= 0 || image.bits != 8 || image.component != 3 ||
        image.image.size() != size_t(image.width) * image.height * 3)
      throw InputError(path, "an image is missing or not an 8-bit colour image");
    model.atlases.push_back(
        cv::Mat(image.height, image.width, CV_8UC3, const_cast<unsigned char*>(image.image.data()))
            .clone());
  }
  const int index_kinds[] = {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT};
  bool any_plane = false;
  for (const auto& mesh : g.meshes)
    for (const auto& prim : mesh.primitives) {
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1)
        throw InputError(path, "only triangle primitives are supported");
      const auto position = prim.attributes.find("POSITION");
      if (position == prim.attributes.end()) throw InputError(path, "a primitive has no POSITION");
      const auto pos = ReadFloats(g, position->second, TINYGLTF_TYPE_VEC3, path, "POSITION");
      std::vector<float> uv;
      if (const auto t = prim.attributes.find("TEXCOORD_0"); t != prim.attributes.end())
        uv = ReadFloats(g, t->second, TINYGLTF_TYPE_VEC2, path, "TEXCOORD_0");
      std::vector<float> plane;  // twintex's own: the proxy plane of each vertex
      if (const auto t = prim.attributes.find("_PLANE"); t != prim.attributes.end())
        plane = ReadFloats(g, t->second, TINYGLTF_TYPE_SCALAR, path, "_PLANE");
      const size_t num_vertices = pos.size() / 3;
      if (!uv.empty() && uv.size() / 2 != num_vertices)
        throw InputError(path, "TEXCOORD_0 and POSITION have different counts");
      if (!plane.empty() && plane.size() != num_vertices)
        throw InputError(path, "_PLANE and POSITION have different counts");
      any_plane |= !plane.empty();
      if (model.mesh.vertices.size() + num_vertices > UINT32_MAX)
        throw InputError(path, "too many vertices");
      const uint32_t base = static_cast<uint32_t>(model.mesh.vertices.size());
      const uint32_t uv_base = static_cast<uint32_t>(model.mesh.texcoords.size());
      for (size_t i = 0; i < num_vertices; ++i)
        model.mesh.vertices.emplace_back(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
      for (size_t i = 0; i < uv.size() / 2; ++i)
        model.mesh.texcoords.emplace_back(uv[2 * i], 1.0 - uv[2 * i + 1]);
      const int material = MaterialImage(g, prim.material);
      if (prim.indices < 0) throw InputError(path, "a primitive has no indices");
      const AccessorView idx =
          ViewAccessor(g, prim.indices, TINYGLTF_TYPE_SCALAR, index_kinds, path, "indices");
      const int type = g.accessors[size_t(prim.indices)].componentType;
      auto index_at = [&](size_t k) -> uint32_t {
        const unsigned char* p = idx.data + k * idx.stride;
        if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
          uint32_t v;
          std::memcpy(&v, p, 4);
          return v;
        }
        if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
          uint16_t v;
          std::memcpy(&v, p, 2);
          return v;
        }
        return *p;
      };
      for (size_t i = 0; i + 2 < idx.count; i += 3) {
        uint32_t tri[3];
        for (int c = 0; c < 3; ++c) {
          tri[c] = index_at(i + c);
          if (tri[c] >= num_vertices)
            throw InputError(path, fmt::format("index {} refers to vertex {} of {}", i + c, tri[c],
                                               num_vertices));
        }
        const uint32_t ids[3] = {base + tri[0], base + tri[1], base + tri[2]};
        const uint32_t uvs[3] = {uv_base + tri[0], uv_base + tri[1], uv_base + tri[2]};
        model.mesh.AddFace(
            ids, uv.empty() ? std::span<const uint32_t>() : std::span<const uint32_t>(uvs), -1,
            material);
        const float id = plane.empty() ? -1.0f : plane[tri[0]];
        model.face_plane.push_back(std::isfinite(id) ? static_cast<int32_t>(std::lround(id)) : -1);
      }
    }
  if (model.mesh.NumFaces() == 0) throw InputError(path, "the model has no triangles");
  if (!any_plane) model.face_plane.clear();
  return model;
}

}  // namespace twintex
