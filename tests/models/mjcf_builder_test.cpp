// The model builder: deterministic output, and bad input named with its file and element.
#include "models/mjcf_builder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "models/mesh_generator.h"

namespace vorbench::models {
namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class Builder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vorbench_models_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  ModelBuildOptions options(const std::string& out) const {
    ModelBuildOptions o;
    o.out_dir = (dir_ / out).string();
    o.texture_width_px = 120;  // small: these tests are about structure, not looks
    o.texture_height_px = 80;
    return o;
  }

  // A copy of the project's URDF with `from` (if any) replaced by `to`, meshes generated beside it.
  ModelBuildOptions edited(const std::string& from, const std::string& to) {
    std::string urdf = read_all(fs::path(VORBENCH_SOURCE_DIR) / "models" / "icub_head.urdf");
    if (!from.empty()) {
      const auto at = urdf.find(from);
      EXPECT_NE(at, std::string::npos) << from;
      if (at != std::string::npos) urdf.replace(at, from.size(), to);
    }
    const fs::path path = dir_ / "edited.urdf";
    std::ofstream(path) << urdf;
    write_icub_head_meshes((dir_ / "pkg" / "meshes").string());
    ModelBuildOptions o = options("out");
    o.urdf_path = path.string();
    o.package_root = (dir_ / "pkg").string();
    return o;
  }

  std::string error_of(const ModelBuildOptions& o) {
    try {
      build_mjcf(o);
    } catch (const ModelError& e) {
      return e.what();
    }
    ADD_FAILURE() << "the builder accepted bad input";
    return "";
  }

  fs::path dir_;
};

TEST_F(Builder, SameInputsSameBytes) {
  const auto a = build_icub_head_model(VORBENCH_SOURCE_DIR, options("a"));
  const auto b = build_icub_head_model(VORBENCH_SOURCE_DIR, options("b"));
  ASSERT_EQ(a.files_written.size(), b.files_written.size());
  ASSERT_GE(a.files_written.size(), 9u);  // 7 meshes, texture, MJCF
  for (std::size_t i = 0; i < a.files_written.size(); ++i) {
    const auto rel = fs::relative(a.files_written[i], dir_ / "a");
    EXPECT_EQ(rel, fs::relative(b.files_written[i], dir_ / "b"));
    EXPECT_EQ(read_all(a.files_written[i]), read_all(b.files_written[i])) << rel;
  }
  const std::string mjcf = read_all(a.mjcf_path);
  for (const char* needle :
       {"<camera name=\"left_eye\"", "<camera name=\"right_eye\"", "<camera name=\"scene\"",
        "<gyro name=\"head_gyro\" site=\"imu\"/>", "name=\"neck_yaw_position\"",
        "name=\"neck_yaw_velocity\"", "name=\"l_eye_pan_velocity\"", "offwidth=\"640\"",
        "shadowsize=\"0\"", "fovy=\"50\""}) {
    EXPECT_NE(mjcf.find(needle), std::string::npos) << needle;
  }
}

TEST_F(Builder, TextureSeedChangesOnlyTheTexture) {
  auto o = options("seed2");
  o.texture_seed = 2;
  const auto a = build_icub_head_model(VORBENCH_SOURCE_DIR, options("seed1"));
  const auto b = build_icub_head_model(VORBENCH_SOURCE_DIR, o);
  EXPECT_NE(read_all(dir_ / "seed1/textures/target_noise.png"),
            read_all(dir_ / "seed2/textures/target_noise.png"));
  EXPECT_EQ(read_all(a.mjcf_path), read_all(b.mjcf_path));
}

// A texture kind changes the texture, not the MJCF; a flat surround keeps the front plane's texture
// and drops the surround's; an unknown kind is refused naming the choices.
TEST_F(Builder, TextureKindAndFlatSurround) {
  auto coarse = options("coarse");
  coarse.texture_kind = "coarse";
  auto front = options("front");
  front.textured_surround = false;
  const auto a = build_icub_head_model(VORBENCH_SOURCE_DIR, options("noise"));
  const auto b = build_icub_head_model(VORBENCH_SOURCE_DIR, coarse);
  const auto c = build_icub_head_model(VORBENCH_SOURCE_DIR, front);
  EXPECT_NE(read_all(dir_ / "noise/textures/target_noise.png"),
            read_all(dir_ / "coarse/textures/target_noise.png"));
  EXPECT_EQ(read_all(a.mjcf_path), read_all(b.mjcf_path));
  const std::string textured = read_all(a.mjcf_path), flat = read_all(c.mjcf_path);
  const std::string surround = "<material name=\"target_surround\" texture=\"target_noise\"";
  EXPECT_NE(textured.find(surround), std::string::npos);
  EXPECT_EQ(flat.find(surround), std::string::npos);
  EXPECT_NE(flat.find("<material name=\"target_surround\" rgba="), std::string::npos);
  EXPECT_NE(flat.find("<material name=\"target\" texture=\"target_noise\""), std::string::npos);
  auto bad = options("bad");
  bad.texture_kind = "checker";
  try {
    build_icub_head_model(VORBENCH_SOURCE_DIR, bad);
    ADD_FAILURE() << "the builder accepted texture_kind checker";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("texture_kind"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("noise, coarse, faint, uniform"), std::string::npos);
  }
}

TEST_F(Builder, MissingMeshNamesLinkAndFile) {
  const std::string e = error_of(edited("meshes/iris.obj", "meshes/no_such_iris.obj"));
  EXPECT_NE(e.find("edited.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("l_eye_camera_frame"), std::string::npos) << e;
  EXPECT_NE(e.find("no_such_iris.obj"), std::string::npos) << e;
}

TEST_F(Builder, MalformedUrdfNamesTheFile) {
  const std::string e = error_of(edited("</robot>", "</robo"));
  EXPECT_NE(e.find("edited.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("not a valid URDF"), std::string::npos) << e;
  const std::string e2 = error_of(edited("<parent link=\"head\"/>", ""));
  EXPECT_NE(e2.find("edited.urdf"), std::string::npos) << e2;
}

TEST_F(Builder, MissingJointNamesTheJoint) {
  const std::string e = error_of(edited("name=\"eyes_tilt\"", "name=\"eye_tilt_renamed\""));
  EXPECT_NE(e.find("edited.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("'eyes_tilt'"), std::string::npos) << e;
}

TEST_F(Builder, MissingCameraFrameNamesTheLink) {
  auto o = edited("", "");
  o.right_camera_link = "r_eye_camera";
  const std::string e = error_of(o);
  EXPECT_NE(e.find("'r_eye_camera'"), std::string::npos) << e;
  EXPECT_NE(e.find("camera frame"), std::string::npos) << e;
}

TEST_F(Builder, MissingUrdfFileNamesIt) {
  auto o = options("out");
  o.urdf_path = (dir_ / "absent.urdf").string();
  const std::string e = error_of(o);
  EXPECT_NE(e.find("absent.urdf"), std::string::npos) << e;
}

}  // namespace
}  // namespace vorbench::models
