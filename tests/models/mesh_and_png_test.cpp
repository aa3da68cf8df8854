// Generated meshes are closed and outward-wound with the analytic volume; the PNG encoder's
// output decodes (by the independent reader in stored_png_reader.h) to the pixels it was given; the
// noise texture is reproducible and textured.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "models/mesh_generator.h"
#include "models/noise_texture.h"
#include "models/png_writer.h"
#include "tests/models/stored_png_reader.h"

namespace vorbench::models {
namespace {

// Every edge used once in each direction: the surface is closed and consistently wound.
bool closed_and_consistent(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [edge, count] : directed) {
    if (count != 1) return false;
    auto reverse = directed.find({edge.second, edge.first});
    if (reverse == directed.end() || reverse->second != 1) return false;
  }
  return true;
}

// Divergence theorem: positive for outward normals.
double signed_volume(const TriangleMesh& mesh) {
  double v = 0;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices_m[t[0]];
    const auto& b = mesh.vertices_m[t[1]];
    const auto& c = mesh.vertices_m[t[2]];
    v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
          a[2] * (b[0] * c[1] - b[1] * c[0])) /
         6.0;
  }
  return v;
}

TEST(Meshes, ClosedOutwardAndOfTheRightVolume) {
  constexpr double pi = std::numbers::pi;
  const TriangleMesh ellipsoid = make_ellipsoid(0.048, 0.075, 0.08, 32, 64);
  EXPECT_TRUE(closed_and_consistent(ellipsoid));
  EXPECT_NEAR(signed_volume(ellipsoid), 4.0 / 3.0 * pi * 0.048 * 0.075 * 0.08,
              0.01 * 4.0 / 3.0 * pi * 0.048 * 0.075 * 0.08);

  const TriangleMesh cylinder = make_cylinder(0.02, 0.05, 64);
  EXPECT_TRUE(closed_and_consistent(cylinder));
  EXPECT_NEAR(signed_volume(cylinder), pi * 0.02 * 0.02 * 0.05, 0.005 * pi * 0.02 * 0.02 * 0.05);
  const TriangleMesh axle = rotate_z_to_y(cylinder);
  EXPECT_TRUE(closed_and_consistent(axle));
  EXPECT_NEAR(signed_volume(axle), signed_volume(cylinder), 1e-12);
  for (const auto& v : axle.vertices_m) EXPECT_LE(std::fabs(v[1]), 0.025 + 1e-12);

  const double r1 = 0.016, r2 = 0.0162, theta = 32.0 * pi / 180.0;
  const TriangleMesh iris = make_spherical_cap_shell(r1, r2, 32.0, 16, 96);
  EXPECT_TRUE(closed_and_consistent(iris));
  const double shell = 2.0 * pi / 3.0 * (r2 * r2 * r2 - r1 * r1 * r1) * (1.0 - std::cos(theta));
  EXPECT_NEAR(signed_volume(iris), shell, 0.02 * shell);
  for (const auto& v : iris.vertices_m) EXPECT_GE(v[2], r1 * std::cos(theta) - 1e-12);
}

TEST(Png, DecodesToThePixelsGiven) {
  // Large enough for several stored blocks (65535 bytes each).
  const int w = 173, h = 211;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  std::mt19937 rng(7);
  for (auto& c : rgb) c = static_cast<std::uint8_t>(rng());
  int dw = 0, dh = 0;
  EXPECT_EQ(test::read_stored_png(encode_png_rgb(w, h, rgb), &dw, &dh), rgb);
  EXPECT_EQ(dw, w);
  EXPECT_EQ(dh, h);
  EXPECT_THROW(encode_png_rgb(w, h, std::vector<std::uint8_t>(10)), std::invalid_argument);
}

TEST(NoiseTexture, SeededTexturedAndReproducible) {
  NoiseTextureOptions o;
  o.width_px = 300;
  o.height_px = 200;
  const auto a = make_noise_texture(o);
  EXPECT_EQ(a, make_noise_texture(o));
  o.seed = 2;
  EXPECT_NE(a, make_noise_texture(o));
  // Contrast at every scale: neighbouring pixels differ, and so do distant blobs.
  double mean = 0, var = 0, neighbour = 0;
  const std::size_t n = a.size() / 3;
  for (std::size_t i = 0; i < n; ++i) mean += a[3 * i];
  mean /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) var += (a[3 * i] - mean) * (a[3 * i] - mean);
  for (std::size_t i = 0; i + 1 < n; ++i) neighbour += std::abs(a[3 * i] - a[3 * i + 3]);
  EXPECT_GT(std::sqrt(var / static_cast<double>(n)), 25.0);
  EXPECT_GT(neighbour / static_cast<double>(n), 1.0);
}

// The texture kinds: the default kind is the default texture, byte for byte; the contrast scales
// the luminance's spread (sd ~ 51 grey levels at contrast 1: 0.2 x 255), and 0 is flat grey.
TEST(NoiseTexture, KindsScaleTheContrastAndTheDefaultKeepsItsBytes) {
  NoiseTextureOptions o;
  o.width_px = 300;
  o.height_px = 200;
  auto sd_of = [](const std::vector<std::uint8_t>& rgb) {
    double mean = 0, var = 0;
    const std::size_t n = rgb.size() / 3;
    for (std::size_t i = 0; i < n; ++i) mean += rgb[3 * i];
    mean /= static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) var += (rgb[3 * i] - mean) * (rgb[3 * i] - mean);
    return std::sqrt(var / static_cast<double>(n));
  };
  EXPECT_EQ(make_noise_texture(with_texture_kind(o, find_texture_kind("noise"))),
            make_noise_texture(o));
  EXPECT_EQ(std::string(texture_kinds().front().name), "noise");
  const double full = sd_of(make_noise_texture(o));
  const double coarse =
      sd_of(make_noise_texture(with_texture_kind(o, find_texture_kind("coarse"))));
  const double faint = sd_of(make_noise_texture(with_texture_kind(o, find_texture_kind("faint"))));
  EXPECT_NEAR(coarse / full, 0.25, 0.05);
  EXPECT_LT(faint, 2.0);
  const auto flat = make_noise_texture(with_texture_kind(o, find_texture_kind("uniform")));
  EXPECT_TRUE(std::all_of(flat.begin(), flat.end(), [](std::uint8_t v) { return v == 128; }));
  try {
    find_texture_kind("checker");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("noise, coarse, faint, uniform"), std::string::npos);
  }
}

}  // namespace
}  // namespace vorbench::models
