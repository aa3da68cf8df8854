// Off-screen eye cameras against an independent pinhole ray cast of the target texture.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "models/mjcf_builder.h"
#include "sim/sim_backend.h"
#include "tests/models/stored_png_reader.h"
#include "tests/sim/icub_dh.h"

namespace vorbench::sim {
namespace {

using test::kDeg;

std::vector<double> grey(const CameraFrame& f) {
  std::vector<double> g(static_cast<std::size_t>(f.width) * f.height);
  for (std::size_t i = 0; i < g.size(); ++i) {
    g[i] = 0.299 * f.rgb[3 * i] + 0.587 * f.rgb[3 * i + 1] + 0.114 * f.rgb[3 * i + 2];
  }
  return g;
}

double normalized_cross_correlation(const std::vector<double>& a, const std::vector<double>& b) {
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= static_cast<double>(a.size());
  mb /= static_cast<double>(b.size());
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// Every kStride-th pixel in both directions is compared (plenty, and 4x cheaper).
constexpr int kStride = 2;

std::vector<double> sampled(const std::vector<double>& image, int width, int height) {
  std::vector<double> out;
  for (int y = 0; y < height; y += kStride) {
    for (int x = 0; x < width; x += kStride)
      out.push_back(image[static_cast<std::size_t>(y) * width + x]);
  }
  return out;
}

// The image a pinhole camera at the DH eye pose would see of the target plane, from the texture
// the builder generated (the target: `target_distance_m` in front of the eyes at the zero pose,
// facing them, texture stretched once over its width and height, its first row at the top).
std::vector<double> ray_cast_target(const Eigen::Matrix4d& eye_in_world, const CameraFrame& f) {
  const models::ModelBuildOptions build;
  // The texture file MuJoCo loaded, read back independently.
  struct Texture {
    int width_px = 0, height_px = 0;
    std::vector<std::uint8_t> rgb;
  };
  static const Texture tex = [] {
    Texture t;
    const auto path = std::filesystem::path(default_sim_model_path()).parent_path() / "textures" /
                      "target_noise.png";
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    t.rgb = test::read_stored_png(bytes.str(), &t.width_px, &t.height_px);
    return t;
  }();
  const std::vector<std::uint8_t>& texture = tex.rgb;
  const Eigen::Matrix4d zero_l =
      test::sim_eye_in_world(true, 0, 0, 0, 0, 0, 0, build.root_height_m);
  const Eigen::Matrix4d zero_r =
      test::sim_eye_in_world(false, 0, 0, 0, 0, 0, 0, build.root_height_m);
  const Eigen::Vector3d optical = zero_l.block<3, 1>(0, 2);
  const Eigen::Vector3d centre = 0.5 * (zero_l.block<3, 1>(0, 3) + zero_r.block<3, 1>(0, 3)) +
                                 build.target_distance_m * optical;
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(-optical).normalized();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  std::vector<double> out;
  const Eigen::Matrix3d r = eye_in_world.block<3, 3>(0, 0);
  const Eigen::Vector3d o = eye_in_world.block<3, 1>(0, 3);
  for (int y = 0; y < f.height; y += kStride) {
    for (int x = 0; x < f.width; x += kStride) {
      const Eigen::Vector3d ray =
          r * Eigen::Vector3d((x - f.cx_px) / f.fx_px, (y - f.cy_px) / f.fy_px, 1.0);
      const double t = (centre - o).dot(optical) / ray.dot(optical);
      const Eigen::Vector3d p = o + t * ray - centre;
      const double u = (p.dot(across) / build.target_width_m + 0.5) * tex.width_px - 0.5;
      const double v = (0.5 - p.dot(up) / build.target_height_m) * tex.height_px - 0.5;
      const int iu = std::clamp(static_cast<int>(std::floor(u)), 0, tex.width_px - 2);
      const int iv = std::clamp(static_cast<int>(std::floor(v)), 0, tex.height_px - 2);
      const double fu = std::clamp(u - iu, 0.0, 1.0), fv = std::clamp(v - iv, 0.0, 1.0);
      auto g = [&](int i, int j) {
        const std::size_t k = (static_cast<std::size_t>(j) * tex.width_px + i) * 3;
        return 0.299 * texture[k] + 0.587 * texture[k + 1] + 0.114 * texture[k + 2];
      };
      out.push_back((1 - fv) * ((1 - fu) * g(iu, iv) + fu * g(iu + 1, iv)) +
                    fv * ((1 - fu) * g(iu, iv + 1) + fu * g(iu + 1, iv + 1)));
    }
  }
  return out;
}

TEST(SimRender, EyeFrameShowsTheTargetWhereThePinholeModelSaysSo) {
  SimBackend backend{SimBackendOptions{}};
  const double root = models::ModelBuildOptions{}.root_height_m;
  for (const std::array<double, 6>& q :
       {std::array<double, 6>{0, 0, 0, 0, 0, 0}, std::array<double, 6>{5, 0, -12, 4, 8, 6}}) {
    backend.set_joints_deg(q);
    CameraFrame frame;
    ASSERT_TRUE(backend.capture(Camera::kLeftEye, &frame));
    ASSERT_EQ(frame.width, 320);
    ASSERT_EQ(frame.height, 240);
    ASSERT_EQ(frame.rgb.size(), 320u * 240u * 3u);
    EXPECT_NEAR(frame.fy_px, 120.0 / std::tan(25.0 * kDeg), 1e-9);
    const auto image = grey(frame);
    double mean = 0, var = 0;
    for (double g : image) mean += g;
    mean /= static_cast<double>(image.size());
    for (double g : image) var += (g - mean) * (g - mean);
    EXPECT_GT(std::sqrt(var / static_cast<double>(image.size())), 10.0) << "blank frame";
    const Eigen::Matrix4d eye =
        test::sim_eye_in_world(true, q[0], q[1], q[2], q[3], q[4], q[5], root);
    const auto pixels = sampled(image, frame.width, frame.height);
    const double match = normalized_cross_correlation(pixels, ray_cast_target(eye, frame));
    EXPECT_GT(match, 0.95);
    // The comparison is sharp: the view of an eye turned 2 deg further matches much worse.
    const Eigen::Matrix4d off =
        test::sim_eye_in_world(true, q[0], q[1], q[2], q[3], q[4] + 2.0, q[5], root);
    EXPECT_LT(normalized_cross_correlation(pixels, ray_cast_target(off, frame)), match - 0.2);
  }
}

TEST(SimRender, IntrinsicsFollowTheOptions) {
  // A real iCub's fx of ~220 px at 320x240 is a fovy of ~56 deg; here at 640x480.
  SimBackendOptions options;
  options.eye_fovy_deg = 56.0;
  options.eye_width_px = 640;
  options.eye_height_px = 480;
  SimBackend backend{options};
  const std::array<double, 6> q{-4, 0, 6, 3, -5, 4};
  backend.set_joints_deg(q);
  CameraFrame frame;
  ASSERT_TRUE(backend.capture(Camera::kRightEye, &frame));
  ASSERT_EQ(frame.width, 640);
  ASSERT_EQ(frame.height, 480);
  EXPECT_NEAR(frame.fy_px, 240.0 / std::tan(28.0 * kDeg), 1e-9);
  EXPECT_EQ(frame.fx_px, frame.fy_px);
  EXPECT_EQ(frame.cx_px, 319.5);
  EXPECT_EQ(frame.cy_px, 239.5);
  const Eigen::Matrix4d eye = test::sim_eye_in_world(false, q[0], q[1], q[2], q[3], q[4], q[5],
                                                     models::ModelBuildOptions{}.root_height_m);
  EXPECT_GT(normalized_cross_correlation(sampled(grey(frame), frame.width, frame.height),
                                         ray_cast_target(eye, frame)),
            0.95);
}

// Horizontal shift (px) of the patch around the image centre of `a` within `b`: exhaustive
// search over whole pixels, then a parabola through the best three.
double patch_shift_px(const CameraFrame& a, const CameraFrame& b, int max_shift) {
  const auto ga = grey(a), gb = grey(b);
  const int w = a.width, half = 24, cx = a.width / 2, cy = a.height / 2;
  auto cost = [&](int dx) {
    double sum = 0;
    for (int y = cy - half; y < cy + half; ++y) {
      for (int x = cx - half; x < cx + half; ++x) {
        const double d =
            ga[static_cast<std::size_t>(y) * w + x] - gb[static_cast<std::size_t>(y) * w + x + dx];
        sum += d * d;
      }
    }
    return sum;
  };
  int best = -max_shift;
  for (int dx = -max_shift; dx <= max_shift; ++dx) best = cost(dx) < cost(best) ? dx : best;
  const double c0 = cost(best - 1), c1 = cost(best), c2 = cost(best + 1);
  return best + 0.5 * (c0 - c2) / (c0 - 2 * c1 + c2);
}

TEST(SimRender, NeckYawOfTenDegreesShiftsTheImageByFTanTheta) {
  SimBackend backend{SimBackendOptions{}};
  const double root = models::ModelBuildOptions{}.root_height_m;
  backend.set_joints_deg({0, 0, 0, 0, 0, 0});
  CameraFrame straight, turned;
  backend.capture(Camera::kLeftEye, &straight);
  backend.set_joints_deg({0, 0, 10, 0, 0, 0});
  backend.capture(Camera::kLeftEye, &turned);
  const double measured_px = patch_shift_px(straight, turned, 70);
  // Head turned right: the world moves left in the image.
  const double rotation_only_px = -straight.fx_px * std::tan(10.0 * kDeg);
  // Exact: project the point seen at the centre before into the turned eye (DH poses). The eye
  // also translates (it sits ~5 cm in front of the yaw axis), worth a few percent at 1 m.
  const Eigen::Matrix4d e0 = test::sim_eye_in_world(true, 0, 0, 0, 0, 0, 0, root);
  const Eigen::Matrix4d e1 = test::sim_eye_in_world(true, 0, 0, 10, 0, 0, 0, root);
  const models::ModelBuildOptions build;
  const Eigen::Vector3d seen =
      e0.block<3, 1>(0, 3) + build.target_distance_m * e0.block<3, 1>(0, 2);
  const Eigen::Vector3d in_turned =
      e1.block<3, 3>(0, 0).transpose() * (seen - e1.block<3, 1>(0, 3));
  const double exact_px = straight.fx_px * in_turned.x() / in_turned.z();
  EXPECT_NEAR(measured_px, exact_px, 0.5);
  EXPECT_NEAR(measured_px, rotation_only_px, 0.08 * std::fabs(rotation_only_px));
}

TEST(SimRender, SameInputsSameFrames) {
  auto run = [] {
    SimBackend backend{SimBackendOptions{}};
    HeadState s = backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 150.0, 1.0));
    std::vector<std::uint8_t> bytes;
    CameraFrame frame;
    for (int k = 0; k < 4; ++k) {
      for (int i = 0; i < backend.steps_per_frame(); ++i) {
        s = backend.step({-0.7 * s.head_velocity_deg_s(Plane::kHorizontal), 0.0}, 0.001);
      }
      for (const Camera c : {Camera::kLeftEye, Camera::kRightEye, Camera::kScene}) {
        backend.capture(c, &frame);
        bytes.insert(bytes.end(), frame.rgb.begin(), frame.rgb.end());
      }
    }
    return bytes;
  };
  const auto a = run();
  EXPECT_EQ(a, run());
}

TEST(SimRender, SceneCameraShowsTheEyesMove) {
  SimBackend backend{SimBackendOptions{}};
  CameraFrame ahead, aside;
  backend.set_joints_deg({0, 0, 0, 0, 0, 0});
  backend.capture(Camera::kScene, &ahead);
  backend.set_joints_deg({0, 0, 0, 0, 25, 0});
  backend.capture(Camera::kScene, &aside);
  ASSERT_EQ(ahead.width, 640);
  std::size_t changed = 0;
  for (std::size_t i = 0; i < ahead.rgb.size(); i += 3) {
    changed += std::abs(ahead.rgb[i] - aside.rgb[i]) > 40;
  }
  // The irises and pupils move; the head, the body and the room do not.
  EXPECT_GT(changed, 50u);
  EXPECT_LT(changed, ahead.rgb.size() / 3 / 50);
}

// The gain-adaptation surround (loop.visual_gain G: ratio 1 - G) turns about the neck's yaw axis
// with the head: in its frame the eye has turned by (1 - ratio) x the head's excursion, so the
// image moves by the pinhole projection of that smaller turn (0 at ratio 1: a head-fixed world).
TEST(SimRender, MovingSurroundShiftsTheImageByTheRelativeTurn) {
  const double root = models::ModelBuildOptions{}.root_height_m;
  const models::ModelBuildOptions build;
  for (const double ratio : {0.0, 0.5, 1.0}) {
    SCOPED_TRACE("ratio " + std::to_string(ratio));
    SimBackend backend{SimBackendOptions{}};
    EXPECT_TRUE(backend.set_surround_velocity_ratio(ratio));
    // 1 Hz, 62.8 deg/s peak: a 10 deg swing; eyes still in the head.
    const HeadState s0 = backend.start(HeadMotion::sinusoid(Plane::kHorizontal, 62.83, 1.0));
    CameraFrame before, after;
    ASSERT_TRUE(backend.capture(Camera::kLeftEye, &before));
    HeadState s1 = s0;
    for (int i = 0; i < 250; ++i) s1 = backend.step(EyeVelocityCommand{}, 0.001);
    ASSERT_TRUE(backend.capture(Camera::kLeftEye, &after));
    const double turn_deg = s1.neck_deg[2] - s0.neck_deg[2];
    ASSERT_GT(std::fabs(turn_deg), 8.0);
    const Eigen::Matrix4d e0 =
        test::sim_eye_in_world(true, 0, 0, s0.neck_deg[2], 0, s0.eyes_deg[1], s0.eyes_deg[2], root);
    const Eigen::Matrix4d e1 =
        test::sim_eye_in_world(true, 0, 0, s0.neck_deg[2] + (1.0 - ratio) * turn_deg, 0,
                               s1.eyes_deg[1], s1.eyes_deg[2], root);
    const Eigen::Vector3d seen =
        e0.block<3, 1>(0, 3) + build.target_distance_m * e0.block<3, 1>(0, 2);
    const Eigen::Vector3d in_turned =
        e1.block<3, 3>(0, 0).transpose() * (seen - e1.block<3, 1>(0, 3));
    const double exact_px = before.fx_px * in_turned.x() / in_turned.z();
    EXPECT_NEAR(patch_shift_px(before, after, 70), exact_px, 0.75);
    if (ratio == 1.0) {
      EXPECT_NEAR(exact_px, 0.0, 0.5);
    }
  }
}

TEST(SimBackendInput, SurroundRatioMustBeFinite) {
  SimBackend backend{SimBackendOptions{}};
  EXPECT_THROW(backend.set_surround_velocity_ratio(std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace vorbench::sim
