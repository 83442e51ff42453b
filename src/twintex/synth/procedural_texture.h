// Procedural textures of the synthetic scenes: facades with strong structure (window grids with
// frames and sills, doors, cornices, pilasters, brick/stone/plaster bases with noise, not every
// window alike) and the materials of roofs, ground, glass, trees and cars.
#pragma once

#include <opencv2/core.hpp>
#include <random>
#include <vector>

namespace twintex::synth {

// An opening in a wall, in wall coordinates (metres; x along the wall, y up from its bottom).
struct Opening {
  enum Kind { kWindow, kDoor };
  double x0, y0, x1, y1;
  Kind kind = kWindow;
  double depth = 0.15;  // recess depth of the true geometry (5-30 cm)
};

struct FacadeLayout {
  double width = 0, height = 0;  // metres
  std::vector<Opening> openings;
  std::vector<double> cornices;   // heights of cornice bands
  std::vector<double> pilasters;  // x centres of pilasters
  double base_height = 0.8;
  int base_kind = 0;                 // 0 brick, 1 stone, 2 plaster
  cv::Vec3f plaster{200, 210, 220};  // BGR
  cv::Vec3f trim{235, 240, 242};
  cv::Vec3f base{70, 80, 140};
};

// A facade of `floors` floors with window bays of varying width; a door on the ground floor if
// `door`. Deterministic in `rng`.
FacadeLayout MakeFacadeLayout(double width, double height, int floors, bool door,
                              std::mt19937& rng);

// Paints the layout at `texel_size` metres per texel. Row 0 is the top of the wall.
cv::Mat PaintFacade(const FacadeLayout& layout, double texel_size, uint32_t seed);

enum class Material {
  kGlass,
  kDoor,
  kReveal,
  kFlatRoof,
  kTileRoof,
  kGround,
  kBark,
  kLeaves,
  kCarPaint,
  kCarGlass,
  kMetal,
  kSlab
};
// A texture of `size` texels; `tint` is the base colour of car paint.
cv::Mat PaintMaterial(Material material, cv::Size size, uint32_t seed, cv::Vec3f tint = {1, 1, 1});

// Smooth value noise in [-1, 1] of the given size with features about `scale` texels wide.
cv::Mat ValueNoise(cv::Size size, double scale, uint32_t seed);

}  // namespace twintex::synth
