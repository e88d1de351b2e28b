// Procedural texture synthesis: value noise and the surface patterns of the
// indoor generator, all periodic over the texture so surfaces tile seamlessly
// (posters excepted).
#include "procedural_textures.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "simslam/core/error.h"

namespace simslam::procedural {
namespace {

using Rgb = Eigen::Vector3f;

// Contrast of each texture set; "plain" keeps a trace of structure so depth
// edges still show, but almost no texture for feature trackers.
constexpr float kPlainContrast = 0.08f;
constexpr float kMixedContrast = 1.0f;
constexpr float kRichContrast = 1.6f;

// Fractional part, also of negatives; avoids a libm floor call in the noise
// inner loop. Valid for |x| < 2^31.
float Frac(float x) {
  const float f = x - static_cast<float>(static_cast<int>(x));
  return f < 0.f ? f + 1.f : f;
}
float SmoothStep(float t) { return t * t * (3.f - 2.f * t); }

// The texture being synthesised, in float sRGB [0, 1], row-major.
class Canvas {
 public:
  explicit Canvas(int resolution)
      : resolution_(resolution), pixels_(static_cast<size_t>(resolution) * resolution, Rgb::Zero()) {}
  int resolution() const { return resolution_; }
  Rgb& at(int x, int y) { return pixels_[static_cast<size_t>(y) * resolution_ + x]; }
  // Calls f(u, v) at every pixel centre and stores the colour it returns.
  template <typename F>
  void Fill(F f) {
    for (int y = 0; y < resolution_; ++y) {
      for (int x = 0; x < resolution_; ++x) at(x, y) = f((x + 0.5f) / resolution_, (y + 0.5f) / resolution_);
    }
  }
  ImageRgb8 ToImage(float contrast) const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Rgb& p : pixels_) sum += p.cast<double>();
    const Rgb mean = (sum / static_cast<double>(pixels_.size())).cast<float>();
    ImageRgb8 image(resolution_, resolution_, 3);
    for (size_t i = 0; i < pixels_.size(); ++i) {
      const Rgb p = mean + contrast * (pixels_[i] - mean);
      for (int c = 0; c < 3; ++c) {
        image.data[i * 3 + c] = static_cast<uint8_t>(std::lround(std::clamp(p[c], 0.f, 1.f) * 255.f));
      }
    }
    return image;
  }

 private:
  int resolution_;
  std::vector<Rgb> pixels_;
};

Rgb Hsv(float h, float s, float v) {
  const float c = v * s;
  const float hp = Frac(h) * 6.f;
  const float x = c * (1.f - std::abs(std::fmod(hp, 2.f) - 1.f));
  Rgb rgb;
  if (hp < 1.f) {
    rgb = {c, x, 0.f};
  } else if (hp < 2.f) {
    rgb = {x, c, 0.f};
  } else if (hp < 3.f) {
    rgb = {0.f, c, x};
  } else if (hp < 4.f) {
    rgb = {0.f, x, c};
  } else if (hp < 5.f) {
    rgb = {x, 0.f, c};
  } else {
    rgb = {c, 0.f, x};
  }
  return rgb + Rgb::Constant(v - c);
}

Rgb Pick(const std::vector<Rgb>& palette, Rng* rng) {
  return palette[static_cast<size_t>(rng->UniformInt(0, static_cast<int64_t>(palette.size()) - 1))];
}

// Per-pixel grain, tileable because it is independent per pixel. The sum of
// two uniforms (triangular, variance 1/6) is as good as a normal here and
// several times cheaper.
std::vector<float> Speckle(int resolution, float stddev, Rng* rng) {
  const double scale = stddev * std::sqrt(6.0);
  std::vector<float> speckle(static_cast<size_t>(resolution) * resolution);
  for (float& s : speckle) s = static_cast<float>(scale * (rng->Uniform() + rng->Uniform() - 1.0));
  return speckle;
}

void WoodPlanks(Canvas* canvas, Rng* rng) {
  const int res = canvas->resolution();
  const Rgb base =
      Pick({{0.62f, 0.45f, 0.28f}, {0.42f, 0.28f, 0.17f}, {0.78f, 0.64f, 0.46f}, {0.55f, 0.35f, 0.22f}}, rng);
  // Ten rows of 0.2 m boards over the 2 m tile; 1 to 3 boards per row with
  // staggered ends, each with its own tone and grain offset.
  constexpr int kRows = 10;
  struct Row {
    int boards;
    float offset;
    std::vector<float> tone, shift;
  };
  std::vector<Row> rows(kRows);
  for (Row& row : rows) {
    row.boards = static_cast<int>(rng->UniformInt(1, 3));
    row.offset = static_cast<float>(rng->Uniform());
    for (int j = 0; j < row.boards; ++j) {
      row.tone.push_back(static_cast<float>(rng->Normal(0.0, 0.08)));
      row.shift.push_back(static_cast<float>(rng->Uniform()));
    }
  }
  const Fbm grain(4, 64, 4, rng);
  const Fbm blotch(3, 3, 3, rng);
  const std::vector<float> speckle = Speckle(res, 0.02f, rng);
  const float gap_px = 0.6f;
  for (int y = 0; y < res; ++y) {
    for (int x = 0; x < res; ++x) {
      const float u = (x + 0.5f) / res, v = (y + 0.5f) / res;
      const int r = std::min(kRows - 1, static_cast<int>(v * kRows));
      const Row& row = rows[static_cast<size_t>(r)];
      const float fv = v * kRows - r;
      const float along = Frac(u - row.offset) * row.boards;
      const int j = std::min(row.boards - 1, static_cast<int>(along));
      const float fu = along - j;
      const bool gap =
          std::min(fv, 1.f - fv) * res / kRows < gap_px || std::min(fu, 1.f - fu) * res / row.boards < gap_px;
      if (gap) {
        canvas->at(x, y) = base * 0.35f;
        continue;
      }
      const float g = grain(u + row.shift[static_cast<size_t>(j)], v);
      const float rings = 0.5f + 0.5f * std::sin(2.f * std::numbers::pi_v<float> * (fv * 3.f + 6.f * g));
      const float shade = (1.f + row.tone[static_cast<size_t>(j)]) * (0.75f + 0.45f * g) *
                          (0.88f + 0.12f * rings) * (0.9f + 0.2f * blotch(u, v));
      canvas->at(x, y) = base * shade + Rgb::Constant(speckle[static_cast<size_t>(y) * res + x]);
    }
  }
}

void Tiles(Canvas* canvas, Rng* rng) {
  const int res = canvas->resolution();
  const Rgb a =
      Pick({{0.92f, 0.92f, 0.9f}, {0.85f, 0.82f, 0.75f}, {0.7f, 0.72f, 0.74f}, {0.62f, 0.74f, 0.8f}}, rng);
  const Rgb b = Pick({{0.25f, 0.25f, 0.28f}, {0.55f, 0.4f, 0.3f}, {0.8f, 0.8f, 0.78f}}, rng);
  const bool checker = rng->Bernoulli(0.35);
  constexpr int kTiles = 4;  // 0.3 m tiles over the 1.2 m repeat
  std::vector<float> jitter(kTiles * kTiles);
  for (float& j : jitter) j = static_cast<float>(rng->Normal(0.0, 0.04));
  const Fbm cloud(4, 4, 4, rng);
  const std::vector<float> speckle = Speckle(res, 0.015f, rng);
  const float grout_px = std::max(1.f, res / 110.f);
  const Rgb grout(0.45f, 0.44f, 0.42f);
  for (int y = 0; y < res; ++y) {
    for (int x = 0; x < res; ++x) {
      const float u = (x + 0.5f) / res, v = (y + 0.5f) / res;
      const int i = std::min(kTiles - 1, static_cast<int>(u * kTiles));
      const int j = std::min(kTiles - 1, static_cast<int>(v * kTiles));
      const float fu = u * kTiles - i, fv = v * kTiles - j;
      if (std::min({fu, 1.f - fu, fv, 1.f - fv}) * res / kTiles < grout_px) {
        canvas->at(x, y) = grout;
        continue;
      }
      const Rgb tile = checker && (i + j) % 2 ? b : a;
      const float shade = 1.f + jitter[static_cast<size_t>(j * kTiles + i)] + 0.12f * (cloud(u, v) - 0.5f);
      canvas->at(x, y) = tile * shade + Rgb::Constant(speckle[static_cast<size_t>(y) * res + x]);
    }
  }
}

void Brick(Canvas* canvas, Rng* rng) {
  const int res = canvas->resolution();
  const Rgb base =
      Pick({{0.62f, 0.3f, 0.22f}, {0.7f, 0.45f, 0.32f}, {0.5f, 0.26f, 0.2f}, {0.78f, 0.68f, 0.55f}}, rng);
  constexpr int kCourses = 14;   // 71 mm courses over the 1 m repeat
  constexpr int kPerCourse = 4;  // 250 mm bricks
  std::vector<Rgb> brick(kCourses * kPerCourse);
  for (Rgb& c : brick) {
    const float value = static_cast<float>(rng->Normal(1.0, 0.1));
    c = base.cwiseProduct(Rgb(value, value * static_cast<float>(rng->Normal(1.0, 0.04)), value));
  }
  const Fbm surface(8, 8, 4, rng);
  const std::vector<float> speckle = Speckle(res, 0.04f, rng);
  const float mortar_px = std::max(1.f, res / 100.f);
  const Rgb mortar(0.72f, 0.7f, 0.66f);
  for (int y = 0; y < res; ++y) {
    for (int x = 0; x < res; ++x) {
      const float u = (x + 0.5f) / res, v = (y + 0.5f) / res;
      const int course = std::min(kCourses - 1, static_cast<int>(v * kCourses));
      const float fv = v * kCourses - course;
      const float along = Frac(u + (course % 2 ? 0.5f / kPerCourse : 0.f)) * kPerCourse;
      const int i = std::min(kPerCourse - 1, static_cast<int>(along));
      const float fu = along - i;
      const float s = speckle[static_cast<size_t>(y) * res + x];
      if (std::min(fv, 1.f - fv) * res / kCourses < mortar_px * 0.5f ||
          std::min(fu, 1.f - fu) * res / kPerCourse < mortar_px * 0.5f) {
        canvas->at(x, y) = mortar + Rgb::Constant(s * 0.5f);
        continue;
      }
      canvas->at(x, y) = brick[static_cast<size_t>(course * kPerCourse + i)] * (0.8f + 0.4f * surface(u, v)) +
                         Rgb::Constant(s);
    }
  }
}

void Plaster(Canvas* canvas, Rng* rng) {
  const int res = canvas->resolution();
  const Fbm cloud(4, 4, 5, rng);
  const Fbm fine(32, 32, 2, rng);
  const std::vector<float> speckle = Speckle(res, 0.025f, rng);
  for (int y = 0; y < res; ++y) {
    for (int x = 0; x < res; ++x) {
      const float u = (x + 0.5f) / res, v = (y + 0.5f) / res;
      const float value = 0.8f + 0.2f * (cloud(u, v) - 0.5f) + 0.08f * (fine(u, v) - 0.5f) +
                          speckle[static_cast<size_t>(y) * res + x];
      canvas->at(x, y) = Rgb::Constant(value);
    }
  }
}

void Wallpaper(Canvas* canvas, Rng* rng) {
  const int res = canvas->resolution();
  const int stripes = static_cast<int>(rng->UniformInt(3, 6)) * 2;  // even, so the repeat is seamless
  const float dark = static_cast<float>(rng->Uniform(0.6, 0.75));
  const Fbm cloud(4, 4, 3, rng);
  const std::vector<float> speckle = Speckle(res, 0.02f, rng);
  for (int y = 0; y < res; ++y) {
    for (int x = 0; x < res; ++x) {
      const float u = (x + 0.5f) / res, v = (y + 0.5f) / res;
      const int s = std::min(stripes - 1, static_cast<int>(u * stripes));
      const float fu = u * stripes - s;
      float value = s % 2 ? dark : 0.88f;
      // A column of dots down every light stripe, as printed motifs.
      if (s % 2 == 0) {
        const float fv = Frac(v * stripes);
        const float du = fu - 0.5f, dv = fv - 0.5f;
        if (du * du + dv * dv < 0.04f) value = dark - 0.1f;
      }
      if (std::min(fu, 1.f - fu) * res / stripes < 0.8f) value -= 0.15f;
      canvas->at(x, y) =
          Rgb::Constant(value + 0.08f * (cloud(u, v) - 0.5f) + speckle[static_cast<size_t>(y) * res + x]);
    }
  }
}

void Fabric(Canvas* canvas, Rng* rng) {
  const int res = canvas->resolution();
  const int threads = std::max(8, res / 4);
  std::vector<float> warp(static_cast<size_t>(threads)), weft(static_cast<size_t>(threads));
  for (float& t : warp) t = static_cast<float>(rng->Normal(0.0, 0.05));
  for (float& t : weft) t = static_cast<float>(rng->Normal(0.0, 0.05));
  const Fbm mottle(4, 4, 4, rng);
  for (int y = 0; y < res; ++y) {
    for (int x = 0; x < res; ++x) {
      const float u = (x + 0.5f) / res, v = (y + 0.5f) / res;
      const int i = std::min(threads - 1, static_cast<int>(u * threads));
      const int j = std::min(threads - 1, static_cast<int>(v * threads));
      const float fu = u * threads - i, fv = v * threads - j;
      // Plain weave: the warp thread is on top where i + j is even.
      const bool warp_on_top = (i + j) % 2 == 0;
      const float profile = std::sin(std::numbers::pi_v<float> * (warp_on_top ? fu : fv));
      const float thread = warp_on_top ? warp[static_cast<size_t>(i)] : weft[static_cast<size_t>(j)];
      const float value = 0.55f + 0.3f * profile + thread + 0.2f * (mottle(u, v) - 0.5f);
      canvas->at(x, y) = Rgb::Constant(value);
    }
  }
}

void Carpet(Canvas* canvas, Rng* rng) {
  const int res = canvas->resolution();
  const Fbm mottle(4, 4, 4, rng);
  const TileableNoise tufts(std::max(8, res / 3), std::max(8, res / 3), rng);
  const std::vector<float> speckle = Speckle(res, 0.07f, rng);
  for (int y = 0; y < res; ++y) {
    for (int x = 0; x < res; ++x) {
      const float u = (x + 0.5f) / res, v = (y + 0.5f) / res;
      const float value = 0.65f + 0.25f * (mottle(u, v) - 0.5f) + 0.15f * (tufts(u, v) - 0.5f) +
                          speckle[static_cast<size_t>(y) * res + x];
      canvas->at(x, y) = Rgb::Constant(value);
    }
  }
}

void WoodGrain(Canvas* canvas, Rng* rng) {
  const Rgb base =
      Pick({{0.66f, 0.48f, 0.3f}, {0.38f, 0.24f, 0.15f}, {0.82f, 0.7f, 0.52f}, {0.5f, 0.32f, 0.2f}}, rng);
  const float rings = static_cast<float>(rng->UniformInt(8, 16));
  const Fbm warp(2, 8, 4, rng);
  const Fbm streak(4, 96, 3, rng);
  canvas->Fill([&](float u, float v) {
    const float ring =
        0.5f + 0.5f * std::sin(2.f * std::numbers::pi_v<float> * (v * rings + 3.f * warp(u, v)));
    return Rgb(base * ((0.72f + 0.28f * ring) * (0.85f + 0.3f * streak(u, v))));
  });
}

void Cardboard(Canvas* canvas, Rng* rng) {
  const Rgb base(0.62f, 0.46f, 0.3f);
  const Fbm cloud(4, 4, 4, rng);
  const Fbm fibre(64, 4, 2, rng);
  const float tape_lo = static_cast<float>(rng->Uniform(0.3, 0.5));
  const float tape_hi = tape_lo + static_cast<float>(rng->Uniform(0.08, 0.15));
  canvas->Fill([&](float u, float v) {
    const Rgb c = base * (0.85f + 0.3f * cloud(u, v) + 0.1f * (fibre(u, v) - 0.5f));
    return v > tape_lo && v < tape_hi ? Rgb(c * 1.25f + Rgb::Constant(0.05f)) : c;
  });
}

// Random flat shapes on a coloured background, framed: gives pictures strong
// corners and blobs, as printed posters and paintings have.
void Poster(Canvas* canvas, Rng* rng) {
  const float hue = static_cast<float>(rng->Uniform());
  const Rgb background =
      Hsv(hue, static_cast<float>(rng->Uniform(0.1, 0.5)), static_cast<float>(rng->Uniform(0.5, 0.95)));
  struct Shape {
    int kind;  // 0 rectangle, 1 disc, 2 stripe, 3 triangle
    float cx, cy, rx, ry, cos_a, sin_a;
    Rgb color;
  };
  std::vector<Shape> shapes(static_cast<size_t>(rng->UniformInt(6, 14)));
  for (Shape& s : shapes) {
    s.kind = static_cast<int>(rng->UniformInt(0, 3));
    s.cx = static_cast<float>(rng->Uniform(0.1, 0.9));
    s.cy = static_cast<float>(rng->Uniform(0.1, 0.9));
    s.rx = static_cast<float>(rng->Uniform(0.04, 0.25));
    s.ry = static_cast<float>(rng->Uniform(0.04, 0.25));
    const double angle = rng->Uniform(0.0, std::numbers::pi);
    s.cos_a = static_cast<float>(std::cos(angle));
    s.sin_a = static_cast<float>(std::sin(angle));
    s.color = Hsv(hue + static_cast<float>(rng->Uniform(-0.3, 0.3)) + (rng->Bernoulli(0.3) ? 0.5f : 0.f),
                  static_cast<float>(rng->Uniform(0.3, 1.0)), static_cast<float>(rng->Uniform(0.15, 1.0)));
  }
  const Fbm paper(4, 4, 3, rng);
  constexpr float kFrame = 0.04f;
  const Rgb frame = Rgb::Constant(static_cast<float>(rng->Uniform(0.05, 0.9)));
  canvas->Fill([&](float u, float v) {
    if (std::min({u, 1.f - u, v, 1.f - v}) < kFrame) return frame;
    Rgb c = background;
    for (const Shape& s : shapes) {
      const float dx = u - s.cx, dy = v - s.cy;
      const float lx = s.cos_a * dx + s.sin_a * dy, ly = -s.sin_a * dx + s.cos_a * dy;
      bool inside = false;
      switch (s.kind) {
        case 0:
          inside = std::abs(lx) < s.rx && std::abs(ly) < s.ry;
          break;
        case 1:
          inside = (dx * dx) / (s.rx * s.rx) + (dy * dy) / (s.rx * s.rx) < 1.f;
          break;
        case 2:
          inside = std::abs(ly) < 0.2f * s.ry;
          break;
        default:
          inside = ly > -s.ry && std::abs(lx) < s.rx * (s.ry - ly) / (2.f * s.ry);
          break;
      }
      if (inside) c = s.color;
    }
    return Rgb(c * (0.94f + 0.12f * paper(u, v)));
  });
}

}  // namespace

const char* TextureKindName(TextureKind kind) {
  switch (kind) {
    case TextureKind::kWoodPlanks:
      return "wood_planks";
    case TextureKind::kTiles:
      return "tiles";
    case TextureKind::kBrick:
      return "brick";
    case TextureKind::kPlaster:
      return "plaster";
    case TextureKind::kWallpaper:
      return "wallpaper";
    case TextureKind::kFabric:
      return "fabric";
    case TextureKind::kCarpet:
      return "carpet";
    case TextureKind::kWoodGrain:
      return "wood_grain";
    case TextureKind::kCardboard:
      return "cardboard";
    case TextureKind::kPoster:
      return "poster";
  }
  return "unknown";
}

float TileMetres(TextureKind kind) {
  switch (kind) {
    case TextureKind::kWoodPlanks:
      return 2.0f;
    case TextureKind::kTiles:
      return 1.2f;
    case TextureKind::kBrick:
    case TextureKind::kPlaster:
    case TextureKind::kCarpet:
    case TextureKind::kWoodGrain:
      return 1.0f;
    case TextureKind::kWallpaper:
    case TextureKind::kFabric:
    case TextureKind::kCardboard:
      return 0.5f;
    case TextureKind::kPoster:
      return 1.0f;  // unused: posters are mapped once over the picture
  }
  return 1.0f;
}

float TextureContrast(const std::string& texture_set) {
  if (texture_set == "plain") return kPlainContrast;
  if (texture_set == "mixed") return kMixedContrast;
  if (texture_set == "rich") return kRichContrast;
  return -1.f;
}

TileableNoise::TileableNoise(int px, int py, Rng* rng)
    : px_(px), py_(py), lattice_(static_cast<size_t>(px) * py) {
  SIMSLAM_CHECK(px > 0 && py > 0);
  for (float& value : lattice_) value = static_cast<float>(rng->Uniform());
}

float TileableNoise::operator()(float u, float v) const {
  // Reduce to [0, 1) first so the lattice index needs no integer division
  // (this lookup is most of the texture synthesis time).
  const float x = Frac(u) * px_, y = Frac(v) * py_;
  const int x0 = std::min(static_cast<int>(x), px_ - 1), y0 = std::min(static_cast<int>(y), py_ - 1);
  const int x1 = x0 + 1 == px_ ? 0 : x0 + 1, y1 = y0 + 1 == py_ ? 0 : y0 + 1;
  const float tx = SmoothStep(x - x0), ty = SmoothStep(y - y0);
  auto at = [&](int i, int j) { return lattice_[static_cast<size_t>(j) * px_ + i]; };
  const float top = at(x0, y0) + tx * (at(x1, y0) - at(x0, y0));
  const float bottom = at(x0, y1) + tx * (at(x1, y1) - at(x0, y1));
  return top + ty * (bottom - top);
}

Fbm::Fbm(int px, int py, int octaves, Rng* rng) {
  float amplitude = 1.f, sum = 0.f;
  for (int k = 0; k < octaves; ++k) {
    layers_.emplace_back(px << k, py << k, rng);
    sum += amplitude;
    amplitude *= 0.5f;
  }
  norm_ = 1.f / sum;
}

float Fbm::operator()(float u, float v) const {
  float amplitude = 1.f, value = 0.f;
  for (const TileableNoise& layer : layers_) {
    value += amplitude * layer(u, v);
    amplitude *= 0.5f;
  }
  return value * norm_;
}

ImageRgb8 MakeTexture(TextureKind kind, int resolution, float contrast, Rng rng) {
  SIMSLAM_CHECK(resolution > 0);
  Canvas canvas(resolution);
  switch (kind) {
    case TextureKind::kWoodPlanks:
      WoodPlanks(&canvas, &rng);
      break;
    case TextureKind::kTiles:
      Tiles(&canvas, &rng);
      break;
    case TextureKind::kBrick:
      Brick(&canvas, &rng);
      break;
    case TextureKind::kPlaster:
      Plaster(&canvas, &rng);
      break;
    case TextureKind::kWallpaper:
      Wallpaper(&canvas, &rng);
      break;
    case TextureKind::kFabric:
      Fabric(&canvas, &rng);
      break;
    case TextureKind::kCarpet:
      Carpet(&canvas, &rng);
      break;
    case TextureKind::kWoodGrain:
      WoodGrain(&canvas, &rng);
      break;
    case TextureKind::kCardboard:
      Cardboard(&canvas, &rng);
      break;
    case TextureKind::kPoster:
      Poster(&canvas, &rng);
      break;
  }
  return canvas.ToImage(contrast);
}

}  // namespace simslam::procedural
