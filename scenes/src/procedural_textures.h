// Procedural textures for the indoor generator: tileable value noise and fbm,
// and the surface patterns (planks, tiles, brick, plaster, fabric, ...) built
// from them, so that every surface offers features to visual odometry.
#pragma once

#include <string>
#include <vector>

#include "simslam/core/image.h"
#include "simslam/core/rng.h"

namespace simslam::procedural {

enum class TextureKind {
  kWoodPlanks,  // floor boards in staggered rows
  kTiles,       // square ceramic tiles with grout
  kBrick,       // running-bond brick with mortar
  kPlaster,     // near-white wall or ceiling plaster (tinted by the material)
  kWallpaper,   // striped wallpaper (tinted)
  kFabric,      // woven cloth (tinted)
  kCarpet,      // short-pile carpet (tinted)
  kWoodGrain,   // one board of furniture wood
  kCardboard,   // boxes
  kPoster,      // a picture of random shapes; not tileable, used once per picture
};
const char* TextureKindName(TextureKind kind);

// Metres covered by one repeat of the texture, so planks, bricks and tiles
// come out at their real size when uv = metres / TileMetres.
float TileMetres(TextureKind kind);

// Scale of the deviations from each texture's mean colour: "plain" is almost
// uniform (a low-texture stress test), "rich" is stronger than "mixed".
// Returns a negative value for an unknown set name.
float TextureContrast(const std::string& texture_set);

// Tileable 2D value noise on a px x py lattice over the unit square, values
// in [0, 1]; periodic in u and v with period 1.
class TileableNoise {
 public:
  TileableNoise(int px, int py, Rng* rng);
  float operator()(float u, float v) const;

 private:
  int px_, py_;
  std::vector<float> lattice_;
};

// Fractal sum of `octaves` TileableNoise layers, lattice doubling and
// amplitude halving per octave; normalised to [0, 1].
class Fbm {
 public:
  Fbm(int px, int py, int octaves, Rng* rng);
  float operator()(float u, float v) const;

 private:
  std::vector<TileableNoise> layers_;
  float norm_ = 1.f;
};

// A square `resolution` x `resolution` sRGB texture of `kind`, its random
// choices from `rng`, with deviations from the mean colour scaled by
// `contrast` (see TextureContrast).
ImageRgb8 MakeTexture(TextureKind kind, int resolution, float contrast, Rng rng);

}  // namespace simslam::procedural
