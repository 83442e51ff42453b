#include "twintex/io/mesh_io.h"

#include <gtest/gtest.h>

#include "test_util.h"
#include "twintex/core/error.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;
using test::TempDir;
using test::WriteText;

// A pentagon, a quad sharing an edge with it, and a triangle on that same edge (non-manifold),
// plus a duplicated vertex.
PolygonMesh MixedMesh() {
  PolygonMesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0},   {2.5, 1, 0}, {1, 2, 0},  {-0.5, 1, 0},
                {2, 0, 1}, {2.5, 1, 1}, {2.5, 1, 1}, {3, 0, 0.5}};
  const std::vector<std::vector<uint32_t>> faces = {
      {0, 1, 2, 3, 4}, {1, 5, 6, 2}, {1, 2, 8}, {2, 7, 6}};
  for (const auto& f : faces) m.AddFace(f);
  return m;
}

void ExpectSameMesh(const PolygonMesh& a, const PolygonMesh& b, double tol) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (size_t i = 0; i < a.vertices.size(); ++i)
    EXPECT_LE((a.vertices[i] - b.vertices[i]).norm(), tol) << i;
  ASSERT_EQ(a.NumFaces(), b.NumFaces());
  EXPECT_EQ(a.face_vertices, b.face_vertices);
  EXPECT_EQ(a.face_offsets, b.face_offsets);
}

class PlyFormatTest : public ::testing::TestWithParam<PlyFormat> {};

TEST_P(PlyFormatTest, RoundTripKeepsPolygonsAndPrecision) {
  TempDir tmp;
  PolygonMesh m = MixedMesh();
  for (auto& v : m.vertices) v += Eigen::Vector3d(512345.6789, 5412345.4321, 0);  // georeferenced
  WritePly(tmp / "m.ply", m, GetParam());
  const PolygonMesh r = ReadPly(tmp / "m.ply");
  ExpectSameMesh(m, r, 1e-9);
  EXPECT_EQ(r.FaceSize(0), 5u);
  EXPECT_EQ(r.FaceSize(1), 4u);
}

INSTANTIATE_TEST_SUITE_P(Formats, PlyFormatTest,
                         ::testing::Values(PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian,
                                           PlyFormat::kBinaryBigEndian));

TEST(PlyTest, ReadsFloatBigEndianWithExtraPropertiesAndElements) {
  // Hand-made big-endian file: float xyz + uchar colour, uint list indices, an extra element.
  std::string body;
  auto put_be = [&](auto v) {
    char b[sizeof(v)];
    std::memcpy(b, &v, sizeof(v));
    std::reverse(b, b + sizeof(v));
    body.append(b, sizeof(v));
  };
  const float xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : xyz) {
    for (float c : p) put_be(c);
    body.push_back(char(200));
  }
  put_be(uint8_t(4));
  for (uint32_t i : {0u, 1u, 2u, 3u}) put_be(i);
  put_be(int32_t(7));  // the extra element's value
  const std::string header =
      "ply\nformat binary_big_endian 1.0\ncomment hi\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nproperty uchar red\nelement face 1\n"
      "property list uchar uint vertex_index\nelement extra 1\nproperty int value\nend_header\n";
  TempDir tmp;
  WriteText(tmp / "q.ply", header + body);
  const PolygonMesh m = ReadPly(tmp / "q.ply");
  ASSERT_EQ(m.NumFaces(), 1u);
  EXPECT_EQ(m.FaceSize(0), 4u);
  EXPECT_EQ(m.vertices[2], Eigen::Vector3d(1, 1, 0));
}

TEST(PlyTest, DatasetProxiesLoad) {
  const fs::path castle = test::Dataset("castle-P19");
  if (castle.empty()) GTEST_SKIP() << "../shared/datasets not present";
  const PolygonMesh ply = ReadMesh(castle / "proxy.ply");
  const PolygonMesh obj = ReadMesh(castle / "proxy.obj");
  EXPECT_EQ(ply.NumFaces(), 32u);
  ExpectSameMesh(ply, obj, 1e-6);
  EXPECT_EQ(obj.group_names.size(), 14u);  // one group per planar part
}

TEST(ObjTest, ReadsNgonsNegativeIndicesGroupsAndTexcoords) {
  TempDir tmp;
  WriteText(tmp / "m.obj",
            "# test\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\n"
            "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 1\nvn 0 0 1\n"
            "g wall one\nusemtl a\nf 1/1/1 2/2/1 3/3/1 5/5/1 4/4/1\ng roof\nf -3 -2 -1\n");
  const PolygonMesh m = ReadObj(tmp / "m.obj");
  ASSERT_EQ(m.NumFaces(), 2u);
  EXPECT_EQ(m.FaceSize(0), 5u);
  EXPECT_EQ(std::vector<uint32_t>(m.Face(1).begin(), m.Face(1).end()),
            (std::vector<uint32_t>{2, 3, 4}));
  EXPECT_EQ(m.group_names, (std::vector<std::string>{"wall one", "roof"}));
  EXPECT_EQ(m.face_group, (std::vector<int32_t>{0, 1}));
  ASSERT_TRUE(m.HasTexcoords());
  EXPECT_EQ(m.texcoords[m.FaceTexcoords(0)[3]], Eigen::Vector2d(0.5, 1));
}

TEST(MeshTest, DegenerateFacesAreReportedAndSkipped) {
  TempDir tmp;
  WriteText(tmp / "d.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 2 2 0\nv 0 1 0\n"
            "f 1 2 3\n"        // fine
            "f 1 1 2\n"        // two distinct corners
            "f 1 3 4\n"        // collinear: zero area
            "f 1 2 2 3 5\n");  // repeated corner: kept as a quad
  MeshCleanupReport report;
  const PolygonMesh m = ReadMesh(tmp / "d.obj", &report);
  EXPECT_EQ(report.degenerate_faces, 2u);
  EXPECT_EQ(report.repeated_corners, 2u);
  ASSERT_EQ(m.NumFaces(), 2u);
  EXPECT_EQ(m.FaceSize(1), 4u);
}

TEST(MeshTest, BadMeshesAreRejectedWithTheReason) {
  TempDir tmp;
  auto expect_error = [&](const std::string& name, const std::string& text,
                          const std::string& what) {
    WriteText(tmp / name, text);
    try {
      ReadMesh(tmp / name);
      ADD_FAILURE() << name << ": no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.path(), tmp / name);
      EXPECT_NE(e.message().find(what), std::string::npos) << e.message();
    }
  };
  expect_error("empty.ply", "", "empty");
  expect_error("magic.ply", "plx\nformat ascii 1.0\n", "missing 'ply' magic");
  expect_error("nofaces.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nelement face 0\nproperty list uchar int vertex_indices\n"
               "end_header\n0 0 0\n",
               "zero faces");
  expect_error("range.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
               "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
               "out of range");
  expect_error("truncated.ply",
               "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
               "property float y\nproperty float z\nelement face 1\n"
               "property list uchar int vertex_indices\nend_header\n\x01\x02",
               "truncated");
  expect_error("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "non-finite");
  expect_error("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "out of range");
  expect_error("nofaces.obj", "v 0 0 0\n", "zero faces");
  expect_error("mesh.stl", "solid x", "unknown mesh format");
}

}  // namespace
}  // namespace twintex
