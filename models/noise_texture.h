// The target's texture: smooth multi-octave value noise, seeded, so that optical flow finds
// texture at every scale (a checkerboard would break dense flow and starve feature trackers).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vorbench::models {

struct NoiseTextureOptions {
  int width_px = 1200;
  int height_px = 800;
  std::uint64_t seed = 1;
  int coarsest_cell_px = 64;  // the largest blobs
  int finest_cell_px = 2;     // the smallest detail
  // Scales the luminance and tint deviations from mid grey: 1 is the default full-contrast
  // noise, 0 a uniform mid grey (a surface the optical flow cannot track).
  double contrast = 1.0;
};

// A named variant of the target's texture, for measuring the flow against the texture it sees
// (`vorbench flowcheck --sensor --texture KIND`).
struct TextureKind {
  const char* name;
  const char* description;
  int coarsest_cell_px, finest_cell_px;
  double contrast;
};
// noise (the default), coarse, faint, uniform; default first.
const std::vector<TextureKind>& texture_kinds();
// The kind named `name`; throws std::invalid_argument naming the choices.
const TextureKind& find_texture_kind(const std::string& name);
// `options` with the kind's cells and contrast.
NoiseTextureOptions with_texture_kind(NoiseTextureOptions options, const TextureKind& kind);

// RGB rows top to bottom. Same options, same bytes on every platform (only integer arithmetic
// of std::mt19937_64 and IEEE double operations).
std::vector<std::uint8_t> make_noise_texture(const NoiseTextureOptions& options);

}  // namespace vorbench::models
