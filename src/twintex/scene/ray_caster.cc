#include "twintex/scene/ray_caster.h"

#include <embree3/rtcore.h>

#include <limits>
#include <stdexcept>

#include "twintex/core/triangulate.h"

namespace twintex {

namespace {

// A ray from o along d over (t_min, t_max), every geometry's mask.
RTCRay MakeRay(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min, float t_max) {
  RTCRay ray;
  ray.org_x = o.x();
  ray.org_y = o.y();
  ray.org_z = o.z();
  ray.dir_x = d.x();
  ray.dir_y = d.y();
  ray.dir_z = d.z();
  ray.tnear = t_min;
  ray.tfar = t_max;
  ray.mask = 0xFFFFFFFF;
  ray.flags = 0;
  ray.time = 0;
  ray.id = 0;
  return ray;
}

// rtcOccluded sets tfar to -inf when the ray hits something.
bool Hit(const RTCRay& ray) { return ray.tfar == -std::numeric_limits<float>::infinity(); }

}  // namespace

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
};

RayCaster::RayCaster(const PolygonMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("threads=0");
  if (!impl_->device) throw std::runtime_error("Embree: cannot create device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  std::vector<std::array<uint32_t, 3>> tris;
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    const auto face = mesh.Face(f);
    std::vector<Eigen::Vector3d> corners;
    for (uint32_t v : face) corners.push_back(mesh.vertices[v]);
    for (const auto& t : TriangulatePolygon(corners)) {
      tris.push_back({face[t[0]], face[t[1]], face[t[2]]});
      triangles_.push_back({static_cast<int32_t>(f), t});
    }
  }
  if (!tris.empty()) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            mesh.vertices.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
      for (int a = 0; a < 3; ++a) vb[3 * i + a] = static_cast<float>(mesh.vertices[i][a]);
    unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), tris.size()));
    for (size_t i = 0; i < tris.size(); ++i)
      for (int a = 0; a < 3; ++a) ib[3 * i + a] = tris[i][a];
    rtcCommitGeometry(geom);
    rtcAttachGeometry(impl_->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(impl_->scene);
}

RayCaster::~RayCaster() {
  rtcReleaseScene(impl_->scene);
  rtcReleaseDevice(impl_->device);
}

RayCastHit RayCaster::Intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min,
                                float t_max) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray = MakeRay(o, d, t_min, t_max);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  RayCastHit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.hit = true;
  hit.distance = rh.ray.tfar;
  hit.triangle = rh.hit.primID;
  hit.b1 = rh.hit.u;
  hit.b2 = rh.hit.v;
  return hit;
}

bool RayCaster::Occluded(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min,
                         float t_max) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = MakeRay(o, d, t_min, t_max);
  rtcOccluded1(impl_->scene, &context, &ray);
  return Hit(ray);
}

void RayCaster::Occluded(const Eigen::Vector3f& o, std::span<const Eigen::Vector3f> directions,
                         float t_min, std::span<const float> t_max,
                         std::vector<uint8_t>* occluded) const {
  const size_t n = directions.size();
  occluded->assign(n, 0);
  if (n == 0) return;
  std::vector<RTCRay> rays(n);
  for (size_t i = 0; i < n; ++i) {
    rays[i] = MakeRay(o, directions[i], t_min, t_max[i]);
    rays[i].id = static_cast<unsigned>(i);
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded1M(impl_->scene, &context, rays.data(), static_cast<unsigned>(n), sizeof(RTCRay));
  for (size_t i = 0; i < n; ++i) (*occluded)[i] = Hit(rays[i]);
}

float RayCaster::FirstHit(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min,
                          float t_max, int32_t* face) const {
  const RayCastHit hit = Intersect(o, d, t_min, t_max);
  if (hit.hit && face) *face = triangles_[hit.triangle].face;
  return hit.distance;
}

}  // namespace twintex
