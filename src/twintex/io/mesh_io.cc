#include "twintex/io/mesh_io.h"

#include <fmt/format.h>
#include <fmt/os.h>

#include <charconv>
#include <cmath>
#include <unordered_map>

#include "twintex/io/file_util.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(std::string_view s, PlyType* t) {
  static const std::pair<std::string_view, PlyType> kTypes[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [name, type] : kTypes)
    if (s == name) {
      *t = type;
      return true;
    }
  return false;
}

size_t PlyTypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

double ReadPlyBinary(BinaryCursor& c, PlyType t) {
  switch (t) {
    case PlyType::kInt8:
      return c.Read<int8_t>();
    case PlyType::kUint8:
      return c.Read<uint8_t>();
    case PlyType::kInt16:
      return c.Read<int16_t>();
    case PlyType::kUint16:
      return c.Read<uint16_t>();
    case PlyType::kInt32:
      return c.Read<int32_t>();
    case PlyType::kUint32:
      return c.Read<uint32_t>();
    case PlyType::kFloat32:
      return c.Read<float>();
    case PlyType::kFloat64:
      return c.Read<double>();
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};
struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

// Cursor over ASCII PLY body tokens.
class AsciiTokens {
 public:
  AsciiTokens(std::string_view data, size_t pos, const fs::path& path)
      : data_(data), pos_(pos), path_(path) {}
  double Next() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ >= data_.size()) throw InputError(path_, "truncated: file ends inside the data");
    size_t end = pos_;
    while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
    double v;
    if (!ParseDouble(data_.substr(pos_, end - pos_), &v))
      throw InputError(path_, fmt::format("not a number: '{}'", data_.substr(pos_, end - pos_)));
    pos_ = end;
    return v;
  }

 private:
  std::string_view data_;
  size_t pos_;
  const fs::path& path_;
};

void CheckFaceIndex(double index, size_t num_vertices, size_t face, const fs::path& path) {
  if (!(index >= 0 && index < static_cast<double>(num_vertices)) || index != std::floor(index))
    throw InputError(path, fmt::format("face {} has vertex index {} out of range (0..{})", face,
                                       index, num_vertices == 0 ? 0 : num_vertices - 1));
}

}  // namespace

PolygonMesh ReadPly(const fs::path& path) {
  const std::string data = ReadFileBytes(path);
  if (data.compare(0, 3, "ply") != 0 || (data.size() > 3 && data[3] != '\n' && data[3] != '\r'))
    throw InputError(path, "not a PLY file (missing 'ply' magic)");
  size_t pos = 0;
  std::string format;
  std::vector<PlyElement> elements;
  bool header_done = false;
  while (!header_done) {
    const size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) throw InputError(path, "truncated PLY header (no end_header)");
    std::string_view line(data.data() + pos, eol - pos);
    pos = eol + 1;
    const auto tok = SplitWhitespace(line);
    if (tok.empty() || tok[0] == "ply" || tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      if (tok.size() < 2) throw InputError(path, "bad PLY format line");
      format = tok[1];
    } else if (tok[0] == "element") {
      PlyElement e;
      if (tok.size() != 3 || !ParseUint64(tok[2], &e.count))
        throw InputError(path, fmt::format("bad PLY element line '{}'", line));
      e.name = tok[1];
      elements.push_back(e);
    } else if (tok[0] == "property") {
      if (elements.empty()) throw InputError(path, "PLY property before any element");
      PlyProperty p;
      bool ok;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        ok = ParsePlyType(tok[2], &p.count_type) && ParsePlyType(tok[3], &p.type);
        p.name = tok[4];
      } else {
        ok = tok.size() == 3 && ParsePlyType(tok[1], &p.type);
        if (ok) p.name = tok[2];
      }
      if (!ok) throw InputError(path, fmt::format("bad PLY property line '{}'", line));
      elements.back().properties.push_back(p);
    } else if (tok[0] == "end_header") {
      header_done = true;
    } else {
      throw InputError(path, fmt::format("unknown PLY header line '{}'", line));
    }
  }
  const bool ascii = format == "ascii";
  if (!ascii && format != "binary_little_endian" && format != "binary_big_endian")
    throw InputError(path, fmt::format("unknown PLY format '{}'", format));

  PolygonMesh mesh;
  size_t num_vertices = 0;
  BinaryCursor bin(std::string_view(data).substr(ascii ? data.size() : pos), path,
                   format == "binary_big_endian");
  AsciiTokens txt(data, pos, path);
  auto read_value = [&](PlyType t) { return ascii ? txt.Next() : ReadPlyBinary(bin, t); };
  std::vector<uint32_t> ids;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    int xyz[3] = {-1, -1, -1};
    int face_prop = -1;
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const auto& p = e.properties[i];
      if (is_vertex && !p.is_list && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z')
        xyz[p.name[0] - 'x'] = static_cast<int>(i);
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        face_prop = static_cast<int>(i);
    }
    if (is_vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0))
      throw InputError(path, "PLY vertex element lacks x, y or z");
    if (is_face && face_prop < 0) throw InputError(path, "PLY face element lacks vertex_indices");
    // Guard against absurd counts before reserving memory.
    // (ASCII: at least one digit and one separator per value.)
    size_t min_record = 0;
    for (const auto& p : e.properties)
      min_record += ascii ? 2 : p.is_list ? PlyTypeSize(p.count_type) : PlyTypeSize(p.type);
    const size_t remaining = ascii ? data.size() - pos : bin.Remaining();
    if (e.count > remaining / std::max<size_t>(min_record, 1) + 1)
      throw InputError(path, fmt::format("truncated: element '{}' declares {} records but the file "
                                         "is too short",
                                         e.name, e.count));
    if (is_vertex) {
      num_vertices = e.count;
      mesh.vertices.resize(e.count);
    }
    if (is_face) mesh.face_offsets.reserve(e.count + 1);
    for (uint64_t r = 0; r < e.count; ++r) {
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const auto& p = e.properties[i];
        if (!p.is_list) {
          const double v = read_value(p.type);
          if (is_vertex) {
            for (int a = 0; a < 3; ++a)
              if (xyz[a] == static_cast<int>(i)) mesh.vertices[r][a] = v;
          }
          continue;
        }
        const double n = read_value(p.count_type);
        if (!(n >= 0) || n != std::floor(n) || n > 1e6)
          throw InputError(path, fmt::format("bad list length {} in element '{}'", n, e.name));
        const bool keep = is_face && face_prop == static_cast<int>(i);
        ids.clear();
        for (int k = 0; k < static_cast<int>(n); ++k) {
          const double idx = read_value(p.type);
          if (keep) {
            CheckFaceIndex(idx, num_vertices, r, path);
            ids.push_back(static_cast<uint32_t>(idx));
          }
        }
        if (keep) mesh.AddFace(ids);
      }
    }
  }
  for (size_t v = 0; v < mesh.vertices.size(); ++v)
    if (!mesh.vertices[v].allFinite())
      throw InputError(path, fmt::format("vertex {} has a non-finite coordinate", v));
  return mesh;
}

PolygonMesh ReadObj(const fs::path& path) {
  const std::string data = ReadFileBytes(path);
  PolygonMesh mesh;
  std::unordered_map<std::string, int32_t> groups, materials;
  int32_t group = -1, material = -1;
  std::vector<uint32_t> ids, uvs;
  size_t pos = 0, line_no = 0;
  if (data.find('\0') != std::string::npos) throw InputError(path, "not an OBJ file (binary data)");
  auto resolve = [&](int64_t idx, size_t count, const char* what) -> uint32_t {
    const int64_t r = idx > 0 ? idx - 1 : static_cast<int64_t>(count) + idx;
    if (idx == 0 || r < 0 || r >= static_cast<int64_t>(count))
      throw InputError(path, fmt::format("line {}: {} index {} out of range (1..{})", line_no, what,
                                         idx, count));
    return static_cast<uint32_t>(r);
  };
  while (pos < data.size()) {
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) eol = data.size();
    std::string_view line(data.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const auto tok = SplitWhitespace(line);
    if (tok.empty()) continue;
    if (tok[0] == "v") {
      Eigen::Vector3d p;
      if (tok.size() < 4 || !ParseDouble(tok[1], &p.x()) || !ParseDouble(tok[2], &p.y()) ||
          !ParseDouble(tok[3], &p.z()))
        throw InputError(path, fmt::format("line {}: bad vertex '{}'", line_no, line));
      if (!p.allFinite())
        throw InputError(path, fmt::format("line {}: non-finite vertex coordinate", line_no));
      mesh.vertices.push_back(p);
    } else if (tok[0] == "vt") {
      Eigen::Vector2d t;
      if (tok.size() < 3 || !ParseDouble(tok[1], &t.x()) || !ParseDouble(tok[2], &t.y()) ||
          !t.allFinite())
        throw InputError(path, fmt::format("line {}: bad texture coordinate '{}'", line_no, line));
      mesh.texcoords.push_back(t);
    } else if (tok[0] == "f") {
      if (tok.size() < 4)
        throw InputError(path, fmt::format("line {}: face with fewer than 3 corners", line_no));
      ids.clear();
      uvs.clear();
      for (size_t i = 1; i < tok.size(); ++i) {
        const std::string_view c = tok[i];
        const size_t s1 = c.find('/');
        int64_t v, t;
        if (!ParseInt64(c.substr(0, s1), &v))
          throw InputError(path, fmt::format("line {}: bad face corner '{}'", line_no, c));
        ids.push_back(resolve(v, mesh.vertices.size(), "vertex"));
        if (s1 != std::string_view::npos) {
          const std::string_view rest = c.substr(s1 + 1);
          const std::string_view ts = rest.substr(0, rest.find('/'));
          if (!ts.empty()) {
            if (!ParseInt64(ts, &t))
              throw InputError(path, fmt::format("line {}: bad face corner '{}'", line_no, c));
            uvs.push_back(resolve(t, mesh.texcoords.size(), "texture coordinate"));
          }
        }
      }
      if (!uvs.empty() && uvs.size() != ids.size())
        throw InputError(path,
                         fmt::format("line {}: texture coordinates on only some corners", line_no));
      mesh.AddFace(ids, uvs, group, material);
    } else if (tok[0] == "g" || tok[0] == "o") {
      const std::string name = tok.size() > 1 ? std::string(line.substr(line.find(tok[1]))) : "";
      auto [it, inserted] = groups.emplace(name, static_cast<int32_t>(mesh.group_names.size()));
      if (inserted) mesh.group_names.push_back(name);
      group = it->second;
    } else if (tok[0] == "usemtl") {
      const std::string name = tok.size() > 1 ? std::string(tok[1]) : "";
      auto [it, inserted] =
          materials.emplace(name, static_cast<int32_t>(mesh.material_names.size()));
      if (inserted) mesh.material_names.push_back(name);
      material = it->second;
    }
    // vn, vp, l, p, s, mtllib and unknown statements are ignored.
  }
  if (mesh.vertices.empty()) throw InputError(path, "not an OBJ file (no vertices)");
  return mesh;
}

PolygonMesh ReadMesh(const fs::path& path, MeshCleanupReport* cleanup) {
  const std::string ext = ToLower(path.extension().string());
  PolygonMesh mesh;
  if (ext == ".ply") {
    mesh = ReadPly(path);
  } else if (ext == ".obj") {
    mesh = ReadObj(path);
  } else {
    throw InputError(path, "unknown mesh format (expected .ply or .obj)");
  }
  const MeshCleanupReport report = RemoveDegenerateFaces(&mesh);
  if (cleanup) *cleanup = report;
  if (mesh.NumFaces() == 0)
    throw InputError(
        path, report.degenerate_faces
                  ? fmt::format("mesh has no valid faces ({} degenerate)", report.degenerate_faces)
                  : "mesh has zero faces");
  return mesh;
}

void WritePly(const fs::path& path, const PolygonMesh& mesh, PlyFormat format,
              bool double_precision) {
  std::string out;
  const char* fmt_name = format == PlyFormat::kAscii                ? "ascii"
                         : format == PlyFormat::kBinaryLittleEndian ? "binary_little_endian"
                                                                    : "binary_big_endian";
  const char* type = double_precision ? "double" : "float";
  out += fmt::format(
      "ply\nformat {} 1.0\ncomment written by twintex\nelement vertex {}\nproperty {} x\n"
      "property {} y\nproperty {} z\nelement face {}\nproperty list uchar int vertex_indices\n"
      "end_header\n",
      fmt_name, mesh.vertices.size(), type, type, type, mesh.NumFaces());
  const bool swap = format == PlyFormat::kBinaryBigEndian;
  auto put = [&](auto value) {
    char bytes[sizeof(value)];
    std::memcpy(bytes, &value, sizeof(value));
    if (swap) std::reverse(bytes, bytes + sizeof(value));
    out.append(bytes, sizeof(value));
  };
  for (const auto& v : mesh.vertices) {
    if (format == PlyFormat::kAscii) {
      out += double_precision ? fmt::format("{:.17g} {:.17g} {:.17g}\n", v.x(), v.y(), v.z())
                              : fmt::format("{} {} {}\n", float(v.x()), float(v.y()), float(v.z()));
    } else {
      for (int a = 0; a < 3; ++a) {
        if (double_precision)
          put(v[a]);
        else
          put(static_cast<float>(v[a]));
      }
    }
  }
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    const auto face = mesh.Face(f);
    if (face.size() > 255) throw std::runtime_error("WritePly: face with more than 255 corners");
    if (format == PlyFormat::kAscii) {
      out += std::to_string(face.size());
      for (uint32_t i : face) fmt::format_to(std::back_inserter(out), " {}", i);
      out += '\n';
    } else {
      put(static_cast<uint8_t>(face.size()));
      for (uint32_t i : face) put(static_cast<int32_t>(i));
    }
  }
  auto file = fmt::output_file(path.string());
  file.print("{}", out);
}

void WriteObj(const fs::path& path, const PolygonMesh& mesh) {
  auto out = fmt::output_file(path.string());
  out.print("# written by twintex\n");
  for (const auto& v : mesh.vertices) out.print("v {:.17g} {:.17g} {:.17g}\n", v.x(), v.y(), v.z());
  int32_t group = -2;
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    const int32_t g = mesh.face_group.empty() ? -1 : mesh.face_group[f];
    if (g != group && g >= 0) out.print("g {}\n", mesh.group_names[g]);
    group = g;
    out.print("f");
    for (uint32_t i : mesh.Face(f)) out.print(" {}", i + 1);
    out.print("\n");
  }
}

}  // namespace twintex
