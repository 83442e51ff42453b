#include "twintex/synth/world.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

#include "twintex/synth/procedural_texture.h"
#include "twintex/synth/random.h"

namespace twintex::synth {
namespace {

using Vec3 = Eigen::Vector3d;

// Shared small materials of one world.
struct Materials {
  int glass, door, reveal, slab, metal, bark, leaves, car_glass;
  std::vector<int> car_paint;
};

Materials AddMaterials(ModelBuilder* b, uint32_t seed) {
  Materials m;
  m.glass = b->AddMaterial(PaintMaterial(Material::kGlass, {96, 128}, seed + 1));
  m.door = b->AddMaterial(PaintMaterial(Material::kDoor, {96, 160}, seed + 2));
  m.reveal = b->AddMaterial(PaintMaterial(Material::kReveal, {32, 32}, seed + 3));
  m.slab = b->AddMaterial(PaintMaterial(Material::kSlab, {64, 64}, seed + 4));
  m.metal = b->AddMaterial(PaintMaterial(Material::kMetal, {32, 32}, seed + 5));
  m.bark = b->AddMaterial(PaintMaterial(Material::kBark, {32, 64}, seed + 6));
  m.leaves = b->AddMaterial(PaintMaterial(Material::kLeaves, {64, 64}, seed + 7));
  m.car_glass = b->AddMaterial(PaintMaterial(Material::kCarGlass, {32, 32}, seed + 8));
  const cv::Vec3f paints[] = {
      {40, 40, 180}, {160, 90, 30}, {220, 220, 225}, {30, 30, 32}, {60, 150, 60}};
  for (int i = 0; i < 5; ++i)
    m.car_paint.push_back(
        b->AddMaterial(PaintMaterial(Material::kCarPaint, {32, 32}, seed + 9 + i, paints[i])));
  return m;
}

// Proxy polygons, welded at the end.
struct ProxyBuilder {
  PolygonMesh mesh;
  void Add(const std::vector<Vec3>& corners, const std::string& name) {
    std::vector<uint32_t> ids;
    for (const Vec3& c : corners) {
      ids.push_back(static_cast<uint32_t>(mesh.vertices.size()));
      mesh.vertices.push_back(c);
    }
    mesh.group_names.push_back(name);
    mesh.AddFace(ids, {}, static_cast<int32_t>(mesh.group_names.size() - 1));
  }
  // Merges vertices closer than 1e-6 (shared corners, as a modeler's mesh has them).
  void Weld() {
    std::map<std::array<long long, 3>, uint32_t> index;
    std::vector<Vec3> vertices;
    std::vector<uint32_t> remap(mesh.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Vec3& v = mesh.vertices[i];
      const std::array<long long, 3> key = {std::llround(v.x() * 1e6), std::llround(v.y() * 1e6),
                                            std::llround(v.z() * 1e6)};
      auto [it, inserted] = index.emplace(key, static_cast<uint32_t>(vertices.size()));
      if (inserted) vertices.push_back(v);
      remap[i] = it->second;
    }
    for (uint32_t& id : mesh.face_vertices) id = remap[id];
    mesh.vertices = std::move(vertices);
  }
};

// A wall: bottom-left corner `o`, direction `x` (unit, horizontal), up +z, outward normal
// n = x cross z. The true geometry gets recessed openings and optional balconies.
void AddWall(ModelBuilder* b, const Materials& mat, const Vec3& o, const Vec3& x, double width,
             double height, int floors, bool door, bool balconies, const WorldOptions& opt,
             std::mt19937& rng) {
  const Vec3 z = Vec3::UnitZ();
  const Vec3 n = x.cross(z);
  const FacadeLayout layout = MakeFacadeLayout(width, height, floors, door, rng);
  const int facade =
      b->AddMaterial(PaintFacade(layout, opt.facade_texel, static_cast<uint32_t>(rng())));
  auto P = [&](double s, double h, double depth = 0) {
    return Vec3(o + s * x + h * z - depth * n);
  };
  auto uv = [&](double s, double h) { return Eigen::Vector2d(s / width, h / height); };
  // Wall cells between the openings: a grid over all opening edges.
  std::vector<double> xs = {0, width}, ys = {0, height};
  for (const Opening& op : layout.openings) {
    xs.insert(xs.end(), {op.x0, op.x1});
    ys.insert(ys.end(), {op.y0, op.y1});
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  auto in_opening = [&](double s, double h) {
    for (const Opening& op : layout.openings)
      if (s > op.x0 && s < op.x1 && h > op.y0 && h < op.y1) return true;
    return false;
  };
  for (size_t j = 0; j + 1 < ys.size(); ++j) {
    // Runs of consecutive solid cells in this row become one quad.
    size_t i = 0;
    while (i + 1 < xs.size()) {
      const double hm = 0.5 * (ys[j] + ys[j + 1]);
      if (in_opening(0.5 * (xs[i] + xs[i + 1]), hm)) {
        ++i;
        continue;
      }
      size_t k = i + 1;
      while (k + 1 < xs.size() && !in_opening(0.5 * (xs[k] + xs[k + 1]), hm)) ++k;
      const double s0 = xs[i], s1 = xs[k], h0 = ys[j], h1 = ys[j + 1];
      b->AddPolygon({P(s0, h0), P(s1, h0), P(s1, h1), P(s0, h1)},
                    {uv(s0, h0), uv(s1, h0), uv(s1, h1), uv(s0, h1)}, facade);
      i = k;
    }
  }
  for (const Opening& op : layout.openings) {
    const double d = op.depth;
    // Reveals (facing into the opening) and the recessed back face.
    b->AddQuad(P(op.x0, op.y0), P(op.x0, op.y0, d), P(op.x0, op.y1, d), P(op.x0, op.y1),
               mat.reveal);
    b->AddQuad(P(op.x1, op.y0, d), P(op.x1, op.y0), P(op.x1, op.y1), P(op.x1, op.y1, d),
               mat.reveal);
    b->AddQuad(P(op.x0, op.y1), P(op.x0, op.y1, d), P(op.x1, op.y1, d), P(op.x1, op.y1),
               mat.reveal);
    if (op.y0 > 0)
      b->AddQuad(P(op.x0, op.y0, d), P(op.x0, op.y0), P(op.x1, op.y0), P(op.x1, op.y0, d),
                 mat.reveal);
    b->AddQuad(P(op.x0, op.y0, d), P(op.x1, op.y0, d), P(op.x1, op.y1, d), P(op.x0, op.y1, d),
               op.kind == Opening::kDoor ? mat.door : mat.glass);
    // Balconies on some upper-floor windows: slab and parapet, in front of the wall.
    const double floor_h = height / floors;
    if (balconies && op.kind == Opening::kWindow && op.y0 > floor_h && rng() % 4 == 0) {
      const double floor_y = std::floor(op.y0 / floor_h) * floor_h;
      const double bw = (op.x1 - op.x0) + 0.8, depth = Uniform(rng, 0.8, 1.3);
      Eigen::Matrix3d axes;
      axes << x, n, z;
      const double cx = 0.5 * (op.x0 + op.x1);
      b->AddBox(P(cx, floor_y + 0.08) + n * (depth / 2), {bw / 2, depth / 2, 0.08}, axes, mat.slab);
      b->AddBox(P(cx, floor_y + 0.6) + n * (depth - 0.02), {bw / 2, 0.02, 0.45}, axes, mat.metal);
      b->AddBox(P(cx - bw / 2 + 0.02, floor_y + 0.6) + n * (depth / 2), {0.02, depth / 2, 0.45},
                axes, mat.metal);
      b->AddBox(P(cx + bw / 2 - 0.02, floor_y + 0.6) + n * (depth / 2), {0.02, depth / 2, 0.45},
                axes, mat.metal);
    }
  }
}

// A plain textured polygon whose texture is baked at `texel` (roofs, gables, ground).
void AddPlainPolygon(ModelBuilder* b, const std::vector<Vec3>& corners, Material material,
                     double texel, uint32_t seed, int max_size = 4096) {
  const Vec3 n = ((corners[1] - corners[0]).cross(corners[2] - corners[0])).normalized();
  Vec3 u = (corners[1] - corners[0]).normalized();
  const Vec3 v = n.cross(u);
  double u0 = 1e30, u1 = -1e30, v0 = 1e30, v1 = -1e30;
  for (const Vec3& c : corners) {
    u0 = std::min(u0, c.dot(u));
    u1 = std::max(u1, c.dot(u));
    v0 = std::min(v0, c.dot(v));
    v1 = std::max(v1, c.dot(v));
  }
  const int w = std::clamp(static_cast<int>((u1 - u0) / texel), 8, max_size);
  const int h = std::clamp(static_cast<int>((v1 - v0) / texel), 8, max_size);
  const int m = b->AddMaterial(PaintMaterial(material, {w, h}, seed));
  std::vector<Eigen::Vector2d> uvs;
  for (const Vec3& c : corners)
    uvs.emplace_back((c.dot(u) - u0) / (u1 - u0), (c.dot(v) - v0) / (v1 - v0));
  b->AddPolygon(corners, uvs, m);
}

void AddTree(ModelBuilder* b, const Materials& mat, const Vec3& base, std::mt19937& rng) {
  const double trunk = Uniform(rng, 2.5, 4.0), radius = Uniform(rng, 1.8, 2.8);
  b->AddBox(base + Vec3(0, 0, trunk / 2), {0.15, 0.15, trunk / 2}, Eigen::Matrix3d::Identity(),
            mat.bark);
  const Vec3 centre = base + Vec3(0, 0, trunk + radius * 0.8);
  for (int i = 0; i < 90; ++i) {
    // Random leaf cards inside an ellipsoid: a noisy, see-through silhouette.
    Vec3 p;
    do p = Vec3(Uniform(rng, -1, 1), Uniform(rng, -1, 1), Uniform(rng, -1, 1));
    while (p.squaredNorm() > 1);
    p = centre + Vec3(p.x() * radius, p.y() * radius, p.z() * radius * 0.85);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(
            Uniform(rng, 0, 2 * M_PI),
            Vec3(Uniform(rng, -1, 1), Uniform(rng, -1, 1), Uniform(rng, -1, 1)).normalized())
            .toRotationMatrix();
    const double s = Uniform(rng, 0.4, 0.8);
    const Vec3 a = R.col(0) * s, c = R.col(1) * s;
    b->AddQuad(p - a - c, p + a - c, p + a + c, p - a + c, mat.leaves);
  }
}

void AddCar(ModelBuilder* b, const Materials& mat, const Vec3& centre, double heading, int paint) {
  Eigen::Matrix3d axes = Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix();
  b->AddBox(centre + Vec3(0, 0, 0.7), {2.1, 0.9, 0.4}, axes, paint);
  b->AddBox(centre + axes * Vec3(-0.2, 0, 0) + Vec3(0, 0, 1.37), {1.1, 0.8, 0.27}, axes,
            mat.car_glass);
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      b->AddBox(centre + axes * Vec3(sx * 1.35, sy * 0.8, 0) + Vec3(0, 0, 0.32), {0.32, 0.12, 0.32},
                axes, mat.metal);
}

void AddLamp(ModelBuilder* b, const Materials& mat, const Vec3& base) {
  b->AddBox(base + Vec3(0, 0, 2.5), {0.07, 0.07, 2.5}, Eigen::Matrix3d::Identity(), mat.metal);
  b->AddBox(base + Vec3(0, 0, 5.05), {0.25, 0.25, 0.1}, Eigen::Matrix3d::Identity(), mat.metal);
}

// Adds one building's truth and proxy; returns its footprint polygon (CCW, z = 0).
std::vector<Vec3> AddBuilding(ModelBuilder* truth, ProxyBuilder* proxy, const Materials& mat,
                              const BuildingSpec& s, const WorldOptions& opt, std::mt19937& rng,
                              int index) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(s.heading, Vec3::UnitZ()).toRotationMatrix();
  auto W = [&](double x, double y, double z) {
    return Vec3(R * Vec3(x, y, z) + Vec3(s.position.x(), s.position.y(), 0));
  };
  const double H = s.floors * s.floor_height;
  std::vector<Eigen::Vector2d> fp = {{0, 0}, {s.width, 0}, {s.width, s.depth}, {0, s.depth}};
  if (s.l_shape)
    fp = {{0, 0},
          {s.width, 0},
          {s.width, s.depth},
          {s.wing_width, s.depth},
          {s.wing_width, s.depth + s.wing_depth},
          {0, s.depth + s.wing_depth}};
  const std::string prefix = "b" + std::to_string(index) + "_";
  const int setback_floors =
      s.setback && !s.l_shape && !s.gabled && s.floors >= 3 ? s.floors / 3 : 0;
  const double setback = 2.5, H_low = (s.floors - setback_floors) * s.floor_height;
  const double gable_rise = s.gabled ? 0.45 * s.depth : 0;
  // Walls.
  for (size_t i = 0; i < fp.size(); ++i) {
    const Eigen::Vector2d a = fp[i], c = fp[(i + 1) % fp.size()];
    const double len = (c - a).norm();
    const Vec3 o = W(a.x(), a.y(), 0), x = R * Vec3((c - a).x(), (c - a).y(), 0) / len;
    const bool front = i == 0;
    const bool side = !s.l_shape && (i == 1 || i == 3);
    if (setback_floors && front) {
      AddWall(truth, mat, o, x, len, H_low, s.floors - setback_floors, true, s.balconies, opt, rng);
      AddWall(truth, mat, W(a.x(), a.y() + setback, H_low), x, len, H - H_low, setback_floors,
              false, false, opt, rng);
      proxy->Add({o, o + len * x, o + len * x + H_low * Vec3::UnitZ(), o + H_low * Vec3::UnitZ()},
                 prefix + "wall_front_low");
      const Vec3 o2 = W(a.x(), a.y() + setback, H_low);
      proxy->Add({o2, o2 + len * x, o2 + len * x + (H - H_low) * Vec3::UnitZ(),
                  o2 + (H - H_low) * Vec3::UnitZ()},
                 prefix + "wall_front_high");
      continue;
    }
    if (setback_floors && side) {
      // Lower part full depth, upper part set back: one L-shaped planar proxy polygon.
      const bool right = i == 1;
      const double lo = right ? setback : 0;  // along-wall start of the upper part
      AddWall(truth, mat, o, x, len, H_low, s.floors - setback_floors, false, s.balconies, opt,
              rng);
      AddWall(truth, mat, o + lo * x + H_low * Vec3::UnitZ(), x, len - setback, H - H_low,
              setback_floors, false, false, opt, rng);
      const Vec3 z = Vec3::UnitZ();
      if (right)
        proxy->Add({o, o + len * x, o + len * x + H * z, o + setback * x + H * z,
                    o + setback * x + H_low * z, o + H_low * z},
                   prefix + "wall_" + std::to_string(i));
      else
        proxy->Add({o, o + len * x, o + len * x + H_low * z, o + (len - setback) * x + H_low * z,
                    o + (len - setback) * x + H * z, o + H * z},
                   prefix + "wall_" + std::to_string(i));
      continue;
    }
    AddWall(truth, mat, o, x, len, H, s.floors, front, s.balconies, opt, rng);
    if (s.gabled && side) {
      // Gable end: the wall rises to the ridge (a pentagon in the proxy).
      const Vec3 z = Vec3::UnitZ();
      AddPlainPolygon(truth,
                      {o + H * z, o + len * x + H * z, o + 0.5 * len * x + (H + gable_rise) * z},
                      Material::kSlab, 0.05, static_cast<uint32_t>(rng()));
      proxy->Add({o, o + len * x, o + len * x + H * z, o + 0.5 * len * x + (H + gable_rise) * z,
                  o + H * z},
                 prefix + "wall_" + std::to_string(i));
    } else {
      proxy->Add({o, o + len * x, o + len * x + H * Vec3::UnitZ(), o + H * Vec3::UnitZ()},
                 prefix + "wall_" + std::to_string(i));
    }
  }
  // Roofs.
  if (s.gabled) {
    const Vec3 r0 = W(0, s.depth / 2, H + gable_rise), r1 = W(s.width, s.depth / 2, H + gable_rise);
    const std::vector<Vec3> front = {W(0, 0, H), W(s.width, 0, H), r1, r0};
    const std::vector<Vec3> back = {W(s.width, s.depth, H), W(0, s.depth, H), r0, r1};
    AddPlainPolygon(truth, front, Material::kTileRoof, 0.04, static_cast<uint32_t>(rng()));
    AddPlainPolygon(truth, back, Material::kTileRoof, 0.04, static_cast<uint32_t>(rng()));
    proxy->Add(front, prefix + "roof_front");
    proxy->Add(back, prefix + "roof_back");
  } else if (setback_floors) {
    const std::vector<Vec3> low = {W(0, 0, H_low), W(s.width, 0, H_low), W(s.width, setback, H_low),
                                   W(0, setback, H_low)};
    const std::vector<Vec3> high = {W(0, setback, H), W(s.width, setback, H),
                                    W(s.width, s.depth, H), W(0, s.depth, H)};
    AddPlainPolygon(truth, low, Material::kFlatRoof, 0.04, static_cast<uint32_t>(rng()));
    AddPlainPolygon(truth, high, Material::kFlatRoof, 0.04, static_cast<uint32_t>(rng()));
    proxy->Add(low, prefix + "roof_low");
    proxy->Add(high, prefix + "roof");
  } else {
    std::vector<Vec3> roof;
    for (const auto& p : fp) roof.push_back(W(p.x(), p.y(), H));
    AddPlainPolygon(truth, roof, Material::kFlatRoof, 0.04, static_cast<uint32_t>(rng()));
    proxy->Add(roof, prefix + "roof");
  }
  // A portico in front of the door side: slab on two columns (not in the proxy).
  if (s.portico) {
    Eigen::Matrix3d axes = R;
    const double cx = s.width * 0.5, depth = 1.8, h = s.floor_height * 0.95;
    truth->AddBox(W(cx, -depth / 2, h), {1.8, depth / 2, 0.12}, axes, mat.slab);
    for (int sx : {-1, 1})
      truth->AddBox(W(cx + sx * 1.6, -depth + 0.15, h / 2), {0.12, 0.12, h / 2}, axes, mat.slab);
  }
  std::vector<Vec3> footprint;
  for (const auto& p : fp) footprint.push_back(W(p.x(), p.y(), 0));
  return footprint;
}

}  // namespace

World MakeWorld(const std::vector<BuildingSpec>& specs, const WorldOptions& opt) {
  World w;
  std::mt19937 rng(opt.seed);
  const Materials mat = AddMaterials(&w.buildings, opt.seed * 7919u);
  ProxyBuilder proxy;
  std::vector<std::vector<Vec3>> footprints;
  for (size_t i = 0; i < specs.size(); ++i)
    footprints.push_back(
        AddBuilding(&w.buildings, &proxy, mat, specs[i], opt, rng, static_cast<int>(i)));
  for (const auto& f : footprints)
    for (const Vec3& p : f) w.building_bounds.Extend(p);
  for (const auto& s : specs)
    w.building_bounds.Extend(Vec3(s.position.x(), s.position.y(),
                                  s.floors * s.floor_height + (s.gabled ? 0.45 * s.depth : 0)));
  // Ground: one plane of the proxy.
  const Vec3 c = w.building_bounds.Center();
  const double g = opt.ground_half_size;
  const std::vector<Vec3> ground = {Vec3(c.x() - g, c.y() - g, 0), Vec3(c.x() + g, c.y() - g, 0),
                                    Vec3(c.x() + g, c.y() + g, 0), Vec3(c.x() - g, c.y() + g, 0)};
  AddPlainPolygon(&w.buildings, ground, Material::kGround, std::max(0.05, 2 * g / 4096), rng());
  proxy.Add(ground, "ground");
  proxy.Weld();
  w.proxy = std::move(proxy.mesh);

  // Occluders in front of the front walls (the streets), clear of every footprint.
  const Materials occ = AddMaterials(&w.occluders, opt.seed * 104729u);
  auto inside_any = [&](const Vec3& p, double margin) {
    for (const auto& f : footprints) {
      BoundingBox b;
      for (const Vec3& q : f) b.Extend(q);
      if (p.x() > b.min.x() - margin && p.x() < b.max.x() + margin && p.y() > b.min.y() - margin &&
          p.y() < b.max.y() + margin)
        return true;
    }
    return false;
  };
  for (size_t i = 0; i < specs.size(); ++i) {
    const Vec3 a = footprints[i][0], b = footprints[i][1];
    const Vec3 x = (b - a).normalized(), n = x.cross(Vec3::UnitZ());
    if (!opt.occluders || !specs[i].street_front) continue;
    const double len = (b - a).norm();
    for (double s = 2.0; s < len - 1.0; s += Uniform(rng, 5, 9)) {
      const Vec3 p = a + s * x + n * Uniform(rng, 3.0, 5.0);
      if (inside_any(p, 2.5)) continue;
      const int kind = static_cast<int>(rng() % 3);
      if (kind == 0)
        AddTree(&w.occluders, occ, p, rng);
      else if (kind == 1)
        AddCar(&w.occluders, occ, p + n * 2.5, std::atan2(x.y(), x.x()),
               occ.car_paint[rng() % occ.car_paint.size()]);
      else
        AddLamp(&w.occluders, occ, p);
    }
  }
  // The moving car drives along the first building's street.
  const Materials car_mat = AddMaterials(&w.moving_car.model, opt.seed * 1299709u);
  if (opt.occluders) AddCar(&w.moving_car.model, car_mat, Vec3::Zero(), 0, car_mat.car_paint[0]);
  const Vec3 a = footprints[0][0], b = footprints[0][1];
  const Vec3 x = (b - a).normalized(), n = x.cross(Vec3::UnitZ());
  const Vec3 start = a - 8 * x + n * 9.0;
  w.moving_car.start = start.head<2>();
  w.moving_car.direction = x.head<2>();
  w.moving_car.path_length = (b - a).norm() + 16;
  return w;
}

ModelBuilder PlaceMovingCar(const MovingCar& car, double s) {
  ModelBuilder placed = car.model;
  const Eigen::Vector2d p = car.start + s * car.path_length * car.direction;
  const double heading = std::atan2(car.direction.y(), car.direction.x());
  const Eigen::Matrix3d R = Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix();
  for (auto& v : placed.model().mesh.vertices) v = R * v + Vec3(p.x(), p.y(), 0);
  return placed;
}

std::vector<BuildingSpec> OneWallSpec() {
  BuildingSpec s;
  s.width = 18;
  s.depth = 10;
  s.floors = 4;
  s.balconies = true;
  s.portico = false;
  return {s};
}

namespace {

// One building of three parts on a lot: a main block (flat with a setback, gabled, or
// L-shaped), a wing on its right, and an annex behind a 4 m courtyard. `fixed` gives the
// building preset's layout; otherwise the parts vary.
std::vector<BuildingSpec> CompositeBuilding(const Eigen::Vector2d& origin, double heading,
                                            bool fixed, std::mt19937& rng) {
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(heading).toRotationMatrix();
  BuildingSpec main;
  main.heading = heading;
  main.position = origin;
  main.width = fixed ? 20 : Uniform(rng, 14, 20);
  main.depth = fixed ? 12 : Uniform(rng, 10, 13);
  main.floors = fixed ? 5 : 3 + static_cast<int>(rng() % 4);
  const int kind = fixed ? 0 : static_cast<int>(rng() % 3);
  main.setback = kind == 0;
  main.gabled = kind == 1;
  main.l_shape = kind == 2;
  main.wing_width = main.width * 0.45;
  main.wing_depth = 4;
  main.portico = fixed || rng() % 3 == 0;
  BuildingSpec wing;
  wing.heading = heading;
  wing.width = fixed ? 9 : Uniform(rng, 7, 10);
  wing.depth = fixed ? 8 : Uniform(rng, 7, 9);
  wing.floors = fixed ? 3 : std::max(2, main.floors - 1 - static_cast<int>(rng() % 2));
  wing.gabled = fixed || rng() % 2 == 0;
  wing.position = origin + R * Eigen::Vector2d(main.width, 2.0);
  BuildingSpec annex;
  annex.heading = heading;
  annex.l_shape = fixed || rng() % 2 == 0;
  annex.width = fixed ? 14 : Uniform(rng, 10, main.width);
  annex.depth = fixed ? 7 : Uniform(rng, 6, 8);
  annex.wing_width = annex.width * 0.45;
  annex.wing_depth = fixed ? 6 : Uniform(rng, 4, 6);
  annex.floors = fixed ? 3 : 2 + static_cast<int>(rng() % 2);
  annex.setback = !annex.l_shape && annex.floors >= 3;
  const double main_depth = main.depth + (main.l_shape ? main.wing_depth : 0);
  annex.position = origin + R * Eigen::Vector2d(2.0, main_depth + 4.0);
  annex.street_front = false;
  return {main, wing, annex};
}

}  // namespace

std::vector<BuildingSpec> OneBuildingSpec(std::mt19937& rng) {
  return CompositeBuilding(Eigen::Vector2d::Zero(), Uniform(rng, -0.3, 0.3), /*fixed=*/true, rng);
}

std::vector<BuildingSpec> BlockSpecs(int count, std::mt19937& rng) {
  // `count` buildings of three parts each, in two rows facing each other across a 30 m street
  // (fronts at y = 0 and y = 30), 34 m apart along the street.
  std::vector<BuildingSpec> specs;
  const int per_row = (count + 1) / 2;
  for (int i = 0; i < count; ++i) {
    const int row = i / per_row, col = i % per_row;
    const double x = col * 34.0;
    const auto parts = row == 0 ? CompositeBuilding({x + 30.0, 0.0}, M_PI, false, rng)
                                : CompositeBuilding({x, 30.0}, 0.0, false, rng);
    specs.insert(specs.end(), parts.begin(), parts.end());
  }
  return specs;
}

}  // namespace twintex::synth
