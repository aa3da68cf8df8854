#include "models/noise_texture.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace vorbench::models {
namespace {

// One octave: random lattice values every `cell` pixels, smoothstep-interpolated.
struct Lattice {
  int cell = 1, nx = 0, ny = 0;
  std::vector<double> values;

  Lattice(int cell_px, int width, int height, std::mt19937_64* rng) : cell(cell_px) {
    nx = width / cell + 2;
    ny = height / cell + 2;
    values.resize(static_cast<std::size_t>(nx) * ny);
    // Uniform in [0, 1) from the top 53 bits: portable, unlike std::uniform_real_distribution.
    for (auto& v : values) v = static_cast<double>((*rng)() >> 11) * 0x1.0p-53;
  }

  double at(int x, int y) const {
    const int ix = x / cell, iy = y / cell;
    const double fx = static_cast<double>(x % cell) / cell;
    const double fy = static_cast<double>(y % cell) / cell;
    const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
    auto v = [&](int i, int j) { return values[static_cast<std::size_t>(j) * nx + i]; };
    const double top = v(ix, iy) + sx * (v(ix + 1, iy) - v(ix, iy));
    const double bottom = v(ix, iy + 1) + sx * (v(ix + 1, iy + 1) - v(ix, iy + 1));
    return top + sy * (bottom - top);
  }
};

}  // namespace

std::vector<std::uint8_t> make_noise_texture(const NoiseTextureOptions& o) {
  if (o.width_px <= 0 || o.height_px <= 0 || o.finest_cell_px < 1 ||
      o.coarsest_cell_px < o.finest_cell_px || !(o.contrast >= 0.0 && o.contrast <= 1.0)) {
    throw std::invalid_argument(
        "noise texture: need width, height > 0 and 1 <= finest_cell_px <= "
        "coarsest_cell_px, 0 <= contrast <= 1 (got " +
        std::to_string(o.finest_cell_px) + ", " + std::to_string(o.coarsest_cell_px) + ", " +
        std::to_string(o.contrast) + ")");
  }
  std::mt19937_64 rng(o.seed);
  // Four fields: a shared luminance and three per-channel tints, each a sum of octaves with
  // amplitude proportional to the cell size (1/f noise), so detail exists at every scale.
  std::vector<std::vector<Lattice>> fields(4);
  std::vector<double> weights;
  for (int cell = o.coarsest_cell_px; cell >= o.finest_cell_px; cell /= 2) {
    weights.push_back(std::sqrt(static_cast<double>(cell)));
  }
  for (auto& field : fields) {
    for (int cell = o.coarsest_cell_px; cell >= o.finest_cell_px; cell /= 2) {
      field.emplace_back(cell, o.width_px, o.height_px, &rng);
    }
  }
  double weight_sum = 0;
  for (double w : weights) weight_sum += w;

  std::vector<double> channels(static_cast<std::size_t>(o.width_px) * o.height_px * 4);
  for (int y = 0; y < o.height_px; ++y) {
    for (int x = 0; x < o.width_px; ++x) {
      for (int f = 0; f < 4; ++f) {
        double sum = 0;
        for (std::size_t k = 0; k < weights.size(); ++k) sum += weights[k] * fields[f][k].at(x, y);
        channels[(static_cast<std::size_t>(y) * o.width_px + x) * 4 + f] = sum / weight_sum;
      }
    }
  }
  // Stretch the luminance to full contrast around its mean (sums of uniforms bunch up at 0.5).
  double mean = 0, var = 0;
  const std::size_t n = static_cast<std::size_t>(o.width_px) * o.height_px;
  for (std::size_t i = 0; i < n; ++i) mean += channels[i * 4];
  mean /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) var += (channels[i * 4] - mean) * (channels[i * 4] - mean);
  const double sd = std::sqrt(var / static_cast<double>(n));
  std::vector<std::uint8_t> rgb(n * 3);
  for (std::size_t i = 0; i < n; ++i) {
    // (0.2 * contrast) is exactly 0.2 at contrast 1: the default texture keeps its bytes.
    const double lum = 0.5 + (0.2 * o.contrast) * (channels[i * 4] - mean) / std::max(sd, 1e-12);
    for (int c = 0; c < 3; ++c) {
      const double tint =
          (0.15 * o.contrast) * (channels[i * 4 + 1 + c] - 0.5) / std::max(sd, 1e-12) * 0.5;
      const double v = std::clamp(lum + tint, 0.0, 1.0);
      rgb[i * 3 + c] = static_cast<std::uint8_t>(std::lround(v * 255.0));
    }
  }
  return rgb;
}

const std::vector<TextureKind>& texture_kinds() {
  // Cells are texels of the 1200 x 800 texture on the 3 x 2 m front plane (2.5 mm each); an eye
  // pixel at 320x240, fovy 50 covers ~3.6 mm at 1 m.
  static const std::vector<TextureKind> kKinds = {
      {"noise", "full-contrast 1/f noise, blobs of 64 to 2 texels (the default)", 64, 2, 1.0},
      {"coarse", "quarter-contrast noise of large blobs only, 256 to 16 texels", 256, 16, 0.25},
      {"faint", "2 % of the default's contrast: about one grey level, near uniform", 64, 2, 0.02},
      {"uniform", "flat mid grey: nothing for the flow to track", 64, 2, 0.0},
  };
  return kKinds;
}

const TextureKind& find_texture_kind(const std::string& name) {
  std::string names;
  for (const TextureKind& k : texture_kinds()) {
    if (name == k.name) return k;
    names += std::string(names.empty() ? "" : ", ") + k.name;
  }
  throw std::invalid_argument("unknown texture kind '" + name + "': choose one of " + names);
}

NoiseTextureOptions with_texture_kind(NoiseTextureOptions options, const TextureKind& kind) {
  options.coarsest_cell_px = kind.coarsest_cell_px;
  options.finest_cell_px = kind.finest_cell_px;
  options.contrast = kind.contrast;
  return options;
}

}  // namespace vorbench::models
