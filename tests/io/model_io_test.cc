#include "twintex/io/model_io.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "test_util.h"
#include "twintex/core/error.h"
#include "twintex/io/mesh_io.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

// Two textured faces (a pentagon and a quad) on two atlases. Atlas 0 is red in its top-left
// quarter (image rows 0..H/2), blue elsewhere; the pentagon's first corner has UV (0.1, 0.9) in
// OBJ convention (v up), i.e. in the red quarter.
TexturedModel MakeModel(const Eigen::Vector3d& origin) {
  TexturedModel m;
  m.origin = origin;
  m.mesh.vertices = {{0, 0, 0},    {2, 0, 0}, {2.5, 1, 0}, {1, 2, 0},
                     {-0.5, 1, 0}, {2, 0, 1}, {2.5, 1, 1}};
  m.mesh.texcoords = {{0.1, 0.9}, {0.8, 0.9}, {0.9, 0.5}, {0.5, 0.1}, {0.05, 0.5},
                      {0.2, 0.2}, {0.8, 0.2}, {0.8, 0.8}, {0.2, 0.8}};
  const uint32_t f0[] = {0, 1, 2, 3, 4}, t0[] = {0, 1, 2, 3, 4};
  const uint32_t f1[] = {1, 5, 6, 2}, t1[] = {5, 6, 7, 8};
  m.mesh.AddFace(f0, t0, -1, 0);
  m.mesh.AddFace(f1, t1, -1, 1);
  cv::Mat a(64, 128, CV_8UC3, cv::Scalar(255, 0, 0));      // BGR blue
  a(cv::Rect(0, 0, 64, 32)).setTo(cv::Scalar(0, 0, 255));  // red top-left
  m.atlases = {a, cv::Mat(32, 32, CV_8UC3, cv::Scalar(0, 255, 0))};
  m.face_plane = {7, 3};
  return m;
}

TEST(ObjWriterTest, RoundTripKeepsGeometryUvsAndMaterials) {
  TempDir tmp;
  const TexturedModel m = MakeModel(Eigen::Vector3d(512345, 5412345, 100));
  WriteTexturedObj(tmp.path(), "model", m);
  const PolygonMesh r = ReadObj(tmp / "model.obj");
  ASSERT_EQ(r.vertices.size(), m.mesh.vertices.size());
  for (size_t i = 0; i < r.vertices.size(); ++i)
    EXPECT_LT((r.vertices[i] - (m.mesh.vertices[i] + m.origin)).norm(), 1e-9);
  EXPECT_EQ(r.face_vertices, m.mesh.face_vertices);
  ASSERT_TRUE(r.HasTexcoords());
  for (size_t k = 0; k < r.face_texcoords.size(); ++k)
    EXPECT_LT(
        (r.texcoords[r.face_texcoords[k]] - m.mesh.texcoords[m.mesh.face_texcoords[k]]).norm(),
        1e-8);
  EXPECT_EQ(r.material_names, (std::vector<std::string>{"atlas_0", "atlas_1"}));
  EXPECT_EQ(r.face_material, m.mesh.face_material);
  const std::string mtl = test::ReadText(tmp / "model.mtl");
  EXPECT_NE(mtl.find("map_Kd model_atlas_0.png"), std::string::npos);
  const cv::Mat atlas = cv::imread((tmp / "model_atlas_0.png").string());
  ASSERT_FALSE(atlas.empty());
  // OBJ convention: v up, so UV (0.1, 0.9) is in the image's top rows: red.
  const Eigen::Vector2d uv = r.texcoords[r.FaceTexcoords(0)[0]];
  const cv::Vec3b px =
      atlas.at<cv::Vec3b>(int((1 - uv.y()) * atlas.rows), int(uv.x() * atlas.cols));
  EXPECT_EQ(px, cv::Vec3b(0, 0, 255));
}

TEST(GlbWriterTest, RoundTripKeepsGeometryUvsAndTextures) {
  TempDir tmp;
  const TexturedModel m = MakeModel(Eigen::Vector3d(512345, 5412345, 100));
  WriteGlb(tmp / "model.glb", m);
  const TexturedModel r = ReadGlb(tmp / "model.glb");
  EXPECT_EQ(r.origin, m.origin);
  ASSERT_EQ(r.atlases.size(), 2u);
  cv::Mat diff;
  cv::absdiff(r.atlases[0], m.atlases[0], diff);
  EXPECT_EQ(cv::sum(diff), cv::Scalar(0, 0, 0, 0));
  // Triangulated: pentagon -> 3 triangles, quad -> 2; the area is preserved.
  EXPECT_EQ(r.mesh.NumFaces(), 5u);
  // Each triangle keeps its polygon's plane (_PLANE); a mesh primitive per material, so the
  // pentagon's three come first.
  EXPECT_EQ(r.face_plane, (std::vector<int32_t>{7, 7, 7, 3, 3}));
  double area_in = 0, area_out = 0;
  for (size_t f = 0; f < m.mesh.NumFaces(); ++f) area_in += m.mesh.FaceAreaNormal(f).norm();
  for (size_t f = 0; f < r.mesh.NumFaces(); ++f) area_out += r.mesh.FaceAreaNormal(f).norm();
  EXPECT_NEAR(area_in, area_out, 1e-5);
  // Every output corner is an input vertex with its input UV (float precision).
  for (size_t f = 0; f < r.mesh.NumFaces(); ++f)
    for (size_t i = 0; i < 3; ++i) {
      const Eigen::Vector3d p = r.mesh.vertices[r.mesh.Face(f)[i]];
      const Eigen::Vector2d uv = r.mesh.texcoords[r.mesh.FaceTexcoords(f)[i]];
      bool found = false;
      for (size_t g = 0; g < m.mesh.NumFaces() && !found; ++g)
        for (size_t k = 0; k < m.mesh.FaceSize(g); ++k)
          found |= (m.mesh.vertices[m.mesh.Face(g)[k]] - p).norm() < 1e-6 &&
                   (m.mesh.texcoords[m.mesh.FaceTexcoords(g)[k]] - uv).norm() < 1e-6 &&
                   m.mesh.face_material[g] == r.mesh.face_material[f];
      EXPECT_TRUE(found) << "face " << f << " corner " << i;
    }
}

// An atlas page that cannot be encoded is an error naming the file it was for, and no file is
// written.
TEST(GlbWriterTest, AnAtlasThatCannotBeEncodedNamesTheFile) {
  TempDir tmp;
  TexturedModel m = MakeModel(Eigen::Vector3d(0, 0, 0));
  m.atlases.back() = cv::Mat();
  try {
    WriteGlb(tmp / "model.glb", m);
    ADD_FAILURE() << "an empty atlas was encoded";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), tmp / "model.glb");
    EXPECT_NE(e.message().find("atlas " + std::to_string(m.atlases.size() - 1)), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "model.glb"));
}

// Each atlas page encoded once serves both files: the PNG beside the OBJ and the image in the
// GLB are the same bytes, and they decode to the page.
TEST(GlbWriterTest, ObjAndGlbShareTheEncodedAtlases) {
  TempDir tmp;
  const TexturedModel m = MakeModel(Eigen::Vector3d(0, 0, 0));
  const EncodedAtlases png = EncodeAtlases(m, "model.glb");
  ASSERT_EQ(png.size(), m.atlases.size());
  WriteTexturedObj(tmp.path(), "model", m, &png);
  WriteGlb(tmp / "model.glb", m, &png);
  tinygltf::Model g;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&g, &err, &warn, (tmp / "model.glb").string())) << err;
  ASSERT_EQ(g.images.size(), m.atlases.size());
  for (size_t k = 0; k < png.size(); ++k) {
    const std::string file = test::ReadText(tmp / ("model_atlas_" + std::to_string(k) + ".png"));
    EXPECT_EQ(file, std::string(png[k].begin(), png[k].end())) << k;
    const tinygltf::BufferView& view = g.bufferViews.at(g.images[k].bufferView);
    const auto& bytes = g.buffers.at(view.buffer).data;
    EXPECT_EQ(std::string(bytes.begin() + view.byteOffset,
                          bytes.begin() + view.byteOffset + view.byteLength),
              file)
        << k;
    cv::Mat decoded = cv::imdecode(png[k], cv::IMREAD_COLOR), diff;
    cv::absdiff(decoded, m.atlases[k], diff);
    EXPECT_EQ(cv::sum(diff), cv::Scalar(0, 0, 0, 0)) << k;
  }
}

// The rotation of the scene's root node, as a viewer applies it (glTF: x, y, z, w).
Eigen::Quaterniond SceneRootRotation(const fs::path& glb) {
  tinygltf::Model g;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&g, &err, &warn, glb.string())) << err;
  EXPECT_EQ(g.scenes.at(0).nodes.size(), 1u);
  const tinygltf::Node& root = g.nodes.at(g.scenes.at(0).nodes.at(0));
  if (root.rotation.size() != 4) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(root.rotation[3], root.rotation[0], root.rotation[1], root.rotation[2]);
}

TEST(GlbWriterTest, RootNodeTurnsTheScenesUpIntoGltfsY) {
  TempDir tmp;
  for (const Eigen::Vector3d& up :
       {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, 1, 0),
        Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0.3, -0.2, 0.9).normalized()}) {
    TexturedModel m = MakeModel(Eigen::Vector3d(512345, 5412345, 100));
    m.up = up;
    WriteGlb(tmp / "model.glb", m);
    const Eigen::Quaterniond q = SceneRootRotation(tmp / "model.glb");
    EXPECT_NEAR(q.norm(), 1, 1e-12);
    EXPECT_LT((q * up - Eigen::Vector3d::UnitY()).norm(), 1e-9) << up.transpose();
    // Read back in the scene's frame, with its up.
    const TexturedModel r = ReadGlb(tmp / "model.glb");
    EXPECT_EQ(r.origin, m.origin);
    EXPECT_LT((r.up - up).norm(), 1e-9) << up.transpose();
    double extent_z = 0;
    for (const Eigen::Vector3d& v : r.mesh.vertices) extent_z = std::max(extent_z, v.z());
    EXPECT_NEAR(extent_z, 1, 1e-6);  // vertices not rotated
  }
  // No up known: no rotation.
  WriteGlb(tmp / "model.glb", MakeModel(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(SceneRootRotation(tmp / "model.glb").isApprox(Eigen::Quaterniond::Identity()));
  EXPECT_TRUE(ReadGlb(tmp / "model.glb").up.isZero());
}

TEST(GlbWriterTest, UvOriginIsTopLeftAsGltfRequires) {
  // Read the raw TEXCOORD_0 with tinygltf: glTF's (0,0) is the image's top-left pixel.
  TempDir tmp;
  WriteGlb(tmp / "m.glb", MakeModel(Eigen::Vector3d::Zero()));
  tinygltf::Model g;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&g, &err, &warn, (tmp / "m.glb").string())) << err;
  const auto& prim = g.meshes[0].primitives[0];
  ASSERT_EQ(prim.material, 0);
  const auto& acc = g.accessors[prim.attributes.at("TEXCOORD_0")];
  const auto& view = g.bufferViews[acc.bufferView];
  const float* uv = reinterpret_cast<const float*>(g.buffers[0].data.data() + view.byteOffset);
  const auto& image = g.images[0];
  // First corner of the pentagon: red in the decoded image at (u*W, v*H).
  const int x = int(uv[0] * image.width), y = int(uv[1] * image.height);
  const unsigned char* px = &image.image[(y * image.width + x) * image.component];
  EXPECT_EQ(px[0], 255);  // R
  EXPECT_EQ(px[2], 0);    // B
  EXPECT_TRUE(g.nodes[0].translation.empty());
}

TEST(GlbWriterTest, PassesKhronosValidator) {
  const fs::path module = fs::path(TWINTEX_SOURCE_DIR) / "build/tools/node_modules/gltf-validator";
  if (std::system("command -v node >/dev/null 2>&1") != 0 || !fs::exists(module))
    GTEST_SKIP() << "node or gltf-validator not installed (scripts/install-deps.sh installs both)";
  TempDir tmp;
  TexturedModel m = MakeModel(Eigen::Vector3d(512345, 5412345, 100));
  m.up = Eigen::Vector3d(0, 0, -1);  // with the root node's rotation
  WriteGlb(tmp / "m.glb", m);
  const std::string cmd = "node " +
                          (fs::path(TWINTEX_SOURCE_DIR) / "tests/tools/validate_gltf.js").string() +
                          " " + module.string() + " " + (tmp / "m.glb").string() + " > " +
                          (tmp / "report.json").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << test::ReadText(tmp / "report.json");
  EXPECT_NE(test::ReadText(tmp / "report.json").find("\"numErrors\":0"), std::string::npos)
      << test::ReadText(tmp / "report.json");
}

}  // namespace
}  // namespace twintex
