// The synthetic world: procedural buildings (boxes with setbacks and L-shapes, flat and gabled
// roofs, recessed windows, balconies, porticos), occluders the proxy lacks (trees, cars, lamp
// posts, one moving car), the ground, and the abstracted proxy a modeler would make of it.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "twintex/core/mesh.h"
#include "twintex/synth/model_builder.h"

namespace twintex::synth {

struct BuildingSpec {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // footprint corner (metres)
  double heading = 0;                                  // radians about +z
  double width = 16, depth = 10;                       // main rectangle
  bool l_shape = false;
  double wing_width = 8, wing_depth = 6;  // L wing on the back-left
  int floors = 4;
  double floor_height = 3.0;
  bool gabled = false;   // rectangular footprints only
  bool setback = false;  // top floors set back from the front (flat roofs, rectangular only)
  bool balconies = true;
  bool portico = false;
  bool street_front = true;  // its front wall faces the street (views, occluders)
};

struct WorldOptions {
  double facade_texel = 0.02;  // metres per texel of the true facade textures
  bool occluders = true;
  double ground_half_size = 60;
  uint32_t seed = 1;
};

struct MovingCar {
  ModelBuilder model;                // in its local frame (centre of the footprint at the origin)
  Eigen::Vector2d start, direction;  // path on the ground
  double path_length = 0;
};

struct World {
  ModelBuilder buildings;  // buildings with all their detail, and the ground
  ModelBuilder occluders;  // static trees, cars, lamp posts
  MovingCar moving_car;
  PolygonMesh proxy;  // one polygon per plane; group names = plane names
  BoundingBox building_bounds;
};

World MakeWorld(const std::vector<BuildingSpec>& buildings, const WorldOptions& options);

// The moving car's model at path parameter s in [0, 1] (world frame).
ModelBuilder PlaceMovingCar(const MovingCar& car, double s);

// Random building specs for the presets (deterministic in `rng`).
std::vector<BuildingSpec> OneWallSpec();
std::vector<BuildingSpec> OneBuildingSpec(std::mt19937& rng);
std::vector<BuildingSpec> BlockSpecs(int count, std::mt19937& rng);

}  // namespace twintex::synth
