// The official iCub model (robotology icub-models, iCubGazeboV2_10) built by the model builder,
// checked against the URDF read here on its own (TinyXML and a forward kinematics of this file):
// joint axes, anchors and limits, the eye cameras from the Gazebo sensor blocks, the IMU, the
// eyes rendering the target (a ray cast of the texture), the eye servos' speed.
//
// The data is not part of the project: VORBENCH_ICUB_MODELS names the folder holding
// iCub_creo2urdf/ (a checkout of icub-models); without it these tests skip.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <tinyxml.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "models/mjcf_builder.h"
#include "sim/sim_backend.h"
#include "tests/models/stored_png_reader.h"

namespace vorbench::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

std::string icub_urdf() {
  const char* root = std::getenv("VORBENCH_ICUB_MODELS");
  if (!root || !*root) return "";
  return (fs::path(root) / "iCub_creo2urdf" / "robots" / "iCubGazeboV2_10" / "model.urdf").string();
}

#define SKIP_WITHOUT_ICUB_MODELS()                                       \
  if (icub_urdf().empty() || !fs::is_regular_file(icub_urdf()))          \
  GTEST_SKIP() << "VORBENCH_ICUB_MODELS is not set to a folder holding " \
                  "iCub_creo2urdf/robots/iCubGazeboV2_10/model.urdf (icub-models); skipped"

std::vector<double> numbers(const char* text) {
  std::vector<double> v;
  std::stringstream in(text ? text : "");
  for (double x; in >> x;) v.push_back(x);
  return v;
}

Eigen::Matrix3d rpy(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Isometry3d pose(const std::vector<double>& v) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  t.linear() = rpy(v[3], v[4], v[5]);
  return t;
}

// The URDF as this test reads it: joints (parent, child, origin, axis, limits), Gazebo sensors.
struct Urdf {
  struct Joint {
    std::string parent, child, type;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
    double lower = 0, upper = 0;
  };
  struct Sensor {
    std::string link, type;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    double hfov = 0;
    int width = 0, height = 0;
  };
  std::map<std::string, Joint> joints;
  std::map<std::string, std::string> parent_joint;  // child link -> joint
  std::map<std::string, Sensor> sensors;            // by name

  explicit Urdf(const std::string& path) {
    TiXmlDocument doc;
    EXPECT_TRUE(doc.LoadFile(path.c_str()));
    const TiXmlElement* robot = doc.RootElement();
    for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      Joint joint;
      joint.type = j->Attribute("type");
      joint.parent = j->FirstChildElement("parent")->Attribute("link");
      joint.child = j->FirstChildElement("child")->Attribute("link");
      if (auto* o = j->FirstChildElement("origin")) {
        auto xyz = numbers(o->Attribute("xyz")), r = numbers(o->Attribute("rpy"));
        if (xyz.empty()) xyz = {0, 0, 0};
        if (r.empty()) r = {0, 0, 0};
        joint.origin = pose({xyz[0], xyz[1], xyz[2], r[0], r[1], r[2]});
      }
      if (auto* a = j->FirstChildElement("axis")) {
        const auto v = numbers(a->Attribute("xyz"));
        joint.axis = Eigen::Vector3d(v[0], v[1], v[2]).normalized();
      }
      if (auto* l = j->FirstChildElement("limit")) {
        joint.lower = numbers(l->Attribute("lower"))[0];
        joint.upper = numbers(l->Attribute("upper"))[0];
      }
      parent_joint[joint.child] = j->Attribute("name");
      joints[j->Attribute("name")] = joint;
    }
    for (auto* g = robot->FirstChildElement("gazebo"); g; g = g->NextSiblingElement("gazebo")) {
      if (!g->Attribute("reference")) continue;
      for (auto* s = g->FirstChildElement("sensor"); s; s = s->NextSiblingElement("sensor")) {
        Sensor sensor;
        sensor.link = g->Attribute("reference");
        sensor.type = s->Attribute("type");
        if (auto* p = s->FirstChildElement("pose")) sensor.pose = pose(numbers(p->GetText()));
        if (auto* c = s->FirstChildElement("camera")) {
          sensor.hfov = numbers(c->FirstChildElement("horizontal_fov")->GetText())[0];
          auto* image = c->FirstChildElement("image");
          sensor.width = static_cast<int>(numbers(image->FirstChildElement("width")->GetText())[0]);
          sensor.height =
              static_cast<int>(numbers(image->FirstChildElement("height")->GetText())[0]);
        }
        sensors[s->Attribute("name")] = sensor;
      }
    }
  }

  // A link's frame in the URDF root frame at the zero pose.
  Eigen::Isometry3d link_pose(const std::string& link) const {
    const auto it = parent_joint.find(link);
    if (it == parent_joint.end()) return Eigen::Isometry3d::Identity();
    const Joint& j = joints.at(it->second);
    return link_pose(j.parent) * j.origin;
  }
  Eigen::Isometry3d joint_frame(const std::string& name) const {
    const Joint& j = joints.at(name);
    return link_pose(j.parent) * j.origin;
  }
};

class IcubModels : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (icub_urdf().empty() || !fs::is_regular_file(icub_urdf())) return;
    out_ = (fs::temp_directory_path() / ("vorbench_icub_models_" + std::to_string(::getpid())))
               .string();
    fs::remove_all(out_);
    models::ModelBuildOptions options;
    options.urdf_path = icub_urdf();
    options.out_dir = out_;
    result_ = models::build_mjcf(options);  // the package root found from the URDF's folders
  }
  static void TearDownTestSuite() {
    if (!out_.empty()) fs::remove_all(out_);
  }
  static std::string out_;
  static models::ModelBuildResult result_;
};
std::string IcubModels::out_;
models::ModelBuildResult IcubModels::result_;

// The MJCF root body sits root_height_m above the world origin, unrotated.
Eigen::Isometry3d root_in_world() {
  return Eigen::Isometry3d(Eigen::Translation3d(0, 0, models::ModelBuildOptions{}.root_height_m));
}

TEST_F(IcubModels, JointsHaveTheUrdfAxesAnchorsAndLimits) {
  SKIP_WITHOUT_ICUB_MODELS();
  EXPECT_EQ(result_.conventions, "icub-models");
  const Urdf urdf(icub_urdf());
  char error[1000] = "";
  mjModel* m = mj_loadXML(result_.mjcf_path.c_str(), nullptr, error, sizeof error);
  ASSERT_TRUE(m) << error;
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  // Only the head's six joints move; arms and legs are gone, the torso is welded.
  EXPECT_EQ(m->njnt, 6);
  EXPECT_LT(mj_name2id(m, mjOBJ_BODY, "l_upper_arm"), 0);
  EXPECT_LT(mj_name2id(m, mjOBJ_BODY, "r_foot"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_BODY, "chest"), 0);
  const std::pair<const char*, const char*> names[] = {
      {"neck_pitch", "neck_pitch"},     {"neck_roll", "neck_roll"},
      {"neck_yaw", "neck_yaw"},         {"eyes_tilt", "eyes_tilt"},
      {"l_eye_pan", "l_eye_pan_joint"}, {"r_eye_pan", "r_eye_pan_joint"}};
  for (const auto& [mjcf, in_urdf] : names) {
    SCOPED_TRACE(mjcf);
    const int j = mj_name2id(m, mjOBJ_JOINT, mjcf);
    ASSERT_GE(j, 0);
    const auto& uj = urdf.joints.at(in_urdf);
    EXPECT_NEAR(m->jnt_range[2 * j], uj.lower, 1e-9);
    EXPECT_NEAR(m->jnt_range[2 * j + 1], uj.upper, 1e-9);
    const Eigen::Isometry3d frame = root_in_world() * urdf.joint_frame(in_urdf);
    const Eigen::Vector3d axis = frame.linear() * uj.axis;
    const Eigen::Vector3d anchor = frame.translation();
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(d->xaxis[3 * j + k], axis[k], 1e-7);
      EXPECT_NEAR(d->xanchor[3 * j + k], anchor[k], 1e-7);
    }
  }
  // The eyes' placeholder inertia (0.01 kg m^2 for a 33 g eye) is replaced: no body of mass m
  // within 3 cm of its centre of mass has a moment above m (3 cm)^2.
  for (const char* eye : {"l_eye", "r_eye"}) {
    const int b = mj_name2id(m, mjOBJ_BODY, eye);
    ASSERT_GE(b, 0);
    for (int k = 0; k < 3; ++k)
      EXPECT_LT(m->body_inertia[3 * b + k], m->body_mass[b] * 0.03 * 0.03) << eye;
  }
  mj_deleteData(d);
  mj_deleteModel(m);
}

TEST_F(IcubModels, EyeCamerasAndImuComeFromTheSensorBlocks) {
  SKIP_WITHOUT_ICUB_MODELS();
  const Urdf urdf(icub_urdf());
  char error[1000] = "";
  mjModel* m = mj_loadXML(result_.mjcf_path.c_str(), nullptr, error, sizeof error);
  ASSERT_TRUE(m) << error;
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  const std::pair<const char*, const char*> cameras[] = {{"left_eye", "left_camera_rgb"},
                                                         {"right_eye", "right_camera_rgb"}};
  for (const auto& [cam, sensor_name] : cameras) {
    SCOPED_TRACE(cam);
    const auto& sensor = urdf.sensors.at(sensor_name);
    ASSERT_EQ(sensor.type, "camera");
    const int c = mj_name2id(m, mjOBJ_CAMERA, cam);
    ASSERT_GE(c, 0);
    // A Gazebo camera looks along its +x, z up; a MuJoCo camera along -z, y up.
    const Eigen::Isometry3d s = root_in_world() * urdf.link_pose(sensor.link) * sensor.pose;
    const Eigen::Vector3d forward = s.linear() * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d up = s.linear() * Eigen::Vector3d::UnitZ();
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(d->cam_xpos[3 * c + k], s.translation()[k], 1e-7);
      EXPECT_NEAR(-d->cam_xmat[9 * c + 3 * k + 2], forward[k], 1e-7);
      EXPECT_NEAR(d->cam_xmat[9 * c + 3 * k + 1], up[k], 1e-7);
    }
    // The iCub looks forward (its root frame's -x) and the image is upright.
    EXPECT_LT(forward.x(), -0.99);
    EXPECT_GT(up.z(), 0.99);
    const double fovy =
        2 * std::atan(std::tan(sensor.hfov / 2) * sensor.height / sensor.width) * 180 / kPi;
    EXPECT_NEAR(m->cam_fovy[c], fovy, 1e-6);
  }
  const int w = mj_name2id(m, mjOBJ_NUMERIC, "eye_width_px");
  const int h = mj_name2id(m, mjOBJ_NUMERIC, "eye_height_px");
  ASSERT_GE(w, 0);
  ASSERT_GE(h, 0);
  EXPECT_EQ(m->numeric_data[m->numeric_adr[w]], urdf.sensors.at("left_camera_rgb").width);
  EXPECT_EQ(m->numeric_data[m->numeric_adr[h]], urdf.sensors.at("left_camera_rgb").height);
  // The IMU site at the head IMU sensor's position.
  const auto& imu = urdf.sensors.at("head_imu_0");
  ASSERT_EQ(imu.link, "head");
  const Eigen::Vector3d at = root_in_world() * urdf.link_pose("head") * imu.pose.translation();
  const int site = mj_name2id(m, mjOBJ_SITE, "imu");
  ASSERT_GE(site, 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(d->site_xpos[3 * site + k], at[k], 1e-7);
  mj_deleteData(d);
  mj_deleteModel(m);
}

std::vector<double> grey(const CameraFrame& f) {
  std::vector<double> g(static_cast<std::size_t>(f.width) * f.height);
  for (std::size_t i = 0; i < g.size(); ++i) {
    g[i] = 0.299 * f.rgb[3 * i] + 0.587 * f.rgb[3 * i + 1] + 0.114 * f.rgb[3 * i + 2];
  }
  return g;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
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

TEST_F(IcubModels, BothEyesSeeTheTexturedTarget) {
  SKIP_WITHOUT_ICUB_MODELS();
  const Urdf urdf(icub_urdf());
  // The target texture the build wrote, read back independently.
  std::ifstream in(fs::path(out_) / "textures" / "target_noise.png", std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  int tw = 0, th = 0;
  const auto texture = test::read_stored_png(bytes.str(), &tw, &th);
  ASSERT_GT(tw, 0);
  // Where the target plane stands (docs/model.md): target_distance_m along the left eye's optical
  // axis from the point between the eyes, upright, the texture stretched over its size.
  const models::ModelBuildOptions build;
  auto eye_pose = [&](const char* sensor) {
    const auto& s = urdf.sensors.at(sensor);
    return root_in_world() * urdf.link_pose(s.link) * s.pose;
  };
  const Eigen::Isometry3d l = eye_pose("left_camera_rgb"), r = eye_pose("right_camera_rgb");
  const Eigen::Vector3d optical = l.linear() * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d centre =
      0.5 * (l.translation() + r.translation()) + build.target_distance_m * optical;
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(-optical).normalized();
  SimBackend backend{[&] {
    SimBackendOptions o;
    o.model_path = result_.mjcf_path;
    return o;
  }()};
  backend.set_joints_deg({0, 0, 0, 0, 0, 0});
  const std::pair<Camera, const Eigen::Isometry3d*> eyes[] = {{Camera::kLeftEye, &l},
                                                              {Camera::kRightEye, &r}};
  for (const auto& [camera, eye] : eyes) {
    CameraFrame frame;
    ASSERT_TRUE(backend.capture(camera, &frame));
    ASSERT_EQ(frame.width, 320);
    ASSERT_EQ(frame.height, 240);
    // fx from the sensor block's comment: 343.12 px.
    EXPECT_NEAR(frame.fx_px, 343.12, 0.01);
    const auto image = grey(frame);
    std::vector<double> seen, expected;
    for (int y = 0; y < frame.height; y += 2) {
      for (int x = 0; x < frame.width; x += 2) {
        // Pinhole ray through pixel (x, y): image right is the camera's -y (Gazebo axes), down -z.
        const Eigen::Vector3d ray =
            eye->linear() * Eigen::Vector3d(1.0, -(x - frame.cx_px) / frame.fx_px,
                                            -(y - frame.cy_px) / frame.fy_px);
        const double t = (centre - eye->translation()).dot(optical) / ray.dot(optical);
        const Eigen::Vector3d p = eye->translation() + t * ray - centre;
        const double u = (p.dot(across) / build.target_width_m + 0.5) * tw - 0.5;
        const double v = (0.5 - p.z() / build.target_height_m) * th - 0.5;
        const int iu = std::clamp(static_cast<int>(std::floor(u)), 0, tw - 2);
        const int iv = std::clamp(static_cast<int>(std::floor(v)), 0, th - 2);
        const double fu = std::clamp(u - iu, 0.0, 1.0), fv = std::clamp(v - iv, 0.0, 1.0);
        auto g = [&](int i, int j) {
          const std::size_t k = (static_cast<std::size_t>(j) * tw + i) * 3;
          return 0.299 * texture[k] + 0.587 * texture[k + 1] + 0.114 * texture[k + 2];
        };
        expected.push_back((1 - fv) * ((1 - fu) * g(iu, iv) + fu * g(iu + 1, iv)) +
                           fv * ((1 - fu) * g(iu, iv + 1) + fu * g(iu + 1, iv + 1)));
        seen.push_back(image[static_cast<std::size_t>(y) * frame.width + x]);
      }
    }
    double mean = 0, var = 0;
    for (double g : seen) mean += g;
    mean /= static_cast<double>(seen.size());
    for (double g : seen) var += (g - mean) * (g - mean);
    EXPECT_GT(std::sqrt(var / static_cast<double>(seen.size())), 10.0) << "blank frame";
    EXPECT_GT(correlation(seen, expected), 0.95) << "the eye does not see the target texture";
  }
}

TEST_F(IcubModels, EyeServosReachTheCommandedSpeed) {
  SKIP_WITHOUT_ICUB_MODELS();
  // The URDF's joint damping (2 N m s/rad) against a 0.4 N m s/rad velocity servo would leave the
  // eyes at 17% of the commanded speed; the servos feed the damping torque forward.
  // Analytic: with the feedforward the joint settles at the commanded speed within a few servo
  // time constants (inertia / (kv + damping), well under 1 ms).
  SimBackend backend{[&] {
    SimBackendOptions o;
    o.model_path = result_.mjcf_path;
    return o;
  }()};
  backend.start(HeadMotion{});
  EyeVelocityCommand command;
  command.version_deg_s = 40.0;
  command.tilt_deg_s = -30.0;
  HeadState s;
  for (int i = 0; i < 100; ++i) s = backend.step(command, 0.002);  // 0.2 s
  EXPECT_NEAR(s.eyes_vel_deg_s[1], 40.0, 0.3);
  // The tilt also carries the eyes' weight (0.19 kg, 2.5 cm off its axis: ~0.03 N m against
  // kv + damping = 2.4 N m s/rad, ~0.7 deg/s slower without the servo's gravity feedforward).
  EXPECT_NEAR(s.eyes_vel_deg_s[0], -30.0, 0.3);
  EXPECT_NEAR(s.eyes_deg[1], 40.0 * 0.2, 0.4);

  // Without the feedforward the damping takes its analytic share: kv / (kv + d) of the speed.
  models::ModelBuildOptions options;
  options.urdf_path = icub_urdf();
  options.out_dir = out_ + "_no_feedforward";
  options.servo_feedforward = "off";
  const auto plain = models::build_mjcf(options);
  SimBackend without{[&] {
    SimBackendOptions o;
    o.model_path = plain.mjcf_path;
    return o;
  }()};
  without.start(HeadMotion{});
  for (int i = 0; i < 100; ++i) s = without.step(command, 0.002);
  const double kv = options.eye_kv_nm_s_per_rad, damping = 2.0;  // the URDF's
  EXPECT_NEAR(s.eyes_vel_deg_s[1], 40.0 * kv / (kv + damping), 0.3);
  fs::remove_all(options.out_dir);
}

}  // namespace
}  // namespace vorbench::sim
