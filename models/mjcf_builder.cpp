#include "models/mjcf_builder.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>

#include "common/atomic_file.h"
#include "models/mesh_generator.h"
#include "models/noise_texture.h"
#include "models/png_writer.h"

namespace vorbench::models {
namespace {

// The options' texture kind; ModelError naming the choices when there is none of that name.
const TextureKind& texture_kind_of(const ModelBuildOptions& o) {
  try {
    return find_texture_kind(o.texture_kind);
  } catch (const std::invalid_argument& e) {
    throw ModelError(std::string("models: texture_kind: ") + e.what());
  }
}

namespace fs = std::filesystem;

// Deterministic number text: 10 significant digits, no negative zero.
std::string num(double v) {
  if (std::fabs(v) < 1e-12) v = 0.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
std::string vec3(double x, double y, double z) { return num(x) + " " + num(y) + " " + num(z); }
std::string vec3(const Eigen::Vector3d& v) { return vec3(v.x(), v.y(), v.z()); }
std::string quat_wxyz(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // one sign for the same rotation
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  t.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  return t;
}
std::string pose_attrs(const Eigen::Isometry3d& t) {
  return "pos=\"" + vec3(t.translation()) + "\" quat=\"" +
         quat_wxyz(Eigen::Quaterniond(t.linear())) + "\"";
}

// urdfdom reports parse errors through console_bridge; collect them for the exception text.
class CollectingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += "\n  " + text;
  }
  std::string messages;
};

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& path) {
  if (!fs::is_regular_file(path)) {
    throw ModelError("models: URDF file " + path + " does not exist (give an existing URDF)");
  }
  static std::mutex console_mutex;  // console_bridge's handler is process-wide
  std::lock_guard lock(console_mutex);
  CollectingOutputHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    throw ModelError(
        "models: " + path + " is not a valid URDF:" +
        (handler.messages.empty() ? std::string("\n  (no details)") : handler.messages) +
        "\nFix the XML or the element named above.");
  }
  return model;
}

struct MeshAsset {
  std::string name;         // MJCF mesh name (file stem)
  std::string source_path;  // resolved URDF mesh file
  std::string stl_file;     // file name in out_dir/meshes
  Eigen::Vector3d scale{1, 1, 1};
};

// `package://NAME/REST`: package_root/REST when a package root is given. Without one, the first
// of: an ancestor folder A of the URDF's with A/REST (a package's robots/X/model.urdf sits below
// its root), then D/NAME/REST for each D of the model paths robotology's tools read
// (ROS_PACKAGE_PATH, GAZEBO_MODEL_PATH, GZ_SIM_RESOURCE_PATH, AMENT_PREFIX_PATH/share). Relative
// paths resolve against the package root, or the URDF's folder.
std::string resolve_mesh(const std::string& filename, const std::string& package_root,
                         const std::string& urdf_path) {
  static const std::string kPackage = "package://";
  std::string rest = filename;
  if (rest.rfind("file://", 0) == 0) return rest.substr(7);
  const bool package = rest.rfind(kPackage, 0) == 0;
  std::string package_name;
  if (package) {
    rest = rest.substr(kPackage.size());
    const auto slash = rest.find('/');
    package_name = rest.substr(0, slash);
    rest = slash == std::string::npos ? "" : rest.substr(slash + 1);
  }
  if (!rest.empty() && rest[0] == '/') return rest;
  if (!package_root.empty()) return (fs::path(package_root) / rest).lexically_normal().string();
  const fs::path urdf_dir = fs::absolute(fs::path(urdf_path)).parent_path();
  if (!package) return (urdf_dir / rest).lexically_normal().string();
  for (fs::path a = urdf_dir; !a.empty(); a = a.parent_path()) {
    if (fs::is_regular_file(a / rest)) return (a / rest).lexically_normal().string();
    if (a == a.root_path()) break;
  }
  const std::pair<const char*, const char*> paths[] = {{"ROS_PACKAGE_PATH", ""},
                                                       {"GAZEBO_MODEL_PATH", ""},
                                                       {"GZ_SIM_RESOURCE_PATH", ""},
                                                       {"AMENT_PREFIX_PATH", "share"}};
  for (const auto& [variable, sub] : paths) {
    const char* value = std::getenv(variable);
    if (!value) continue;
    std::stringstream list(value);
    for (std::string dir; std::getline(list, dir, ':');) {
      if (dir.empty()) continue;
      const fs::path candidate = fs::path(dir) / sub / package_name / rest;
      if (fs::is_regular_file(candidate)) return candidate.lexically_normal().string();
    }
  }
  return (urdf_dir / rest).lexically_normal().string();  // reported as missing by the caller
}

// Rotation of URDF / SDF roll-pitch-yaw (fixed axes x, y, z).
Eigen::Matrix3d rpy_matrix(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A Gazebo <sensor> inside a <gazebo reference="LINK"> block of the URDF (urdfdom skips them).
struct GazeboSensor {
  std::string name, type, link;
  int line = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // in the link's frame
  double horizontal_fov_rad = 0;                           // cameras
  int width_px = 0, height_px = 0;
};

std::vector<GazeboSensor> read_gazebo_sensors(const std::string& path) {
  TiXmlDocument doc;
  if (!doc.LoadFile(path.c_str())) {
    throw ModelError("models: " + path + ":" + std::to_string(doc.ErrorRow()) +
                     ": not readable XML: " + doc.ErrorDesc() + ". Fix the XML");
  }
  const TiXmlElement* robot = doc.RootElement();
  std::vector<GazeboSensor> sensors;
  if (!robot) return sensors;
  auto where = [&](const TiXmlElement* e, const std::string& what) {
    return "models: " + path + ":" + std::to_string(e->Row()) + ": " + what;
  };
  auto numbers = [&](const TiXmlElement* e, std::size_t count, const std::string& what) {
    std::vector<double> v;
    std::stringstream text(e->GetText() ? e->GetText() : "");
    for (double x; text >> x;) v.push_back(x);
    text.clear();
    std::string left;
    text >> left;
    if (v.size() != count || !left.empty() ||
        !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); })) {
      throw ModelError(where(e, what + " '" + (e->GetText() ? e->GetText() : "") + "' is not " +
                                    std::to_string(count) + " finite number" +
                                    (count > 1 ? "s" : "") + ". Fix the value"));
    }
    return v;
  };
  for (const TiXmlElement* g = robot->FirstChildElement("gazebo"); g;
       g = g->NextSiblingElement("gazebo")) {
    const char* reference = g->Attribute("reference");
    if (!reference) continue;
    for (const TiXmlElement* e = g->FirstChildElement("sensor"); e;
         e = e->NextSiblingElement("sensor")) {
      GazeboSensor s;
      s.link = reference;
      s.name = e->Attribute("name") ? e->Attribute("name") : "";
      s.type = e->Attribute("type") ? e->Attribute("type") : "";
      s.line = e->Row();
      const std::string what = "<sensor name=\"" + s.name + "\">";
      if (const TiXmlElement* pose = e->FirstChildElement("pose")) {
        const auto v = numbers(pose, 6, what + " <pose> (x y z roll pitch yaw)");
        s.pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
        s.pose.linear() = rpy_matrix(v[3], v[4], v[5]);
      }
      if (s.type == "camera") {
        const TiXmlElement* camera = e->FirstChildElement("camera");
        const TiXmlElement* fov = camera ? camera->FirstChildElement("horizontal_fov") : nullptr;
        const TiXmlElement* image = camera ? camera->FirstChildElement("image") : nullptr;
        const TiXmlElement* width = image ? image->FirstChildElement("width") : nullptr;
        const TiXmlElement* height = image ? image->FirstChildElement("height") : nullptr;
        if (!fov || !width || !height) {
          throw ModelError(where(e, what + " of type camera lacks <camera><horizontal_fov> or "
                                           "<image><width>/<height>. Fix: give them, or "
                                           "--camera-source link with camera links"));
        }
        s.horizontal_fov_rad = numbers(fov, 1, what + " <horizontal_fov>")[0];
        const double w = numbers(width, 1, what + " <width>")[0];
        const double h = numbers(height, 1, what + " <height>")[0];
        if (!(s.horizontal_fov_rad > 0.02 && s.horizontal_fov_rad < 3.0) || w < 1 || h < 1 ||
            w > 8192 || h > 8192 || w != std::floor(w) || h != std::floor(h)) {
          throw ModelError(where(e, what + ": horizontal_fov " + num(s.horizontal_fov_rad) +
                                        " rad or image " + num(w) + "x" + num(h) +
                                        " out of range. Fix: a field of view in 0.02..3 rad "
                                        "and whole image sizes in 1..8192"));
        }
        s.width_px = static_cast<int>(w);
        s.height_px = static_cast<int>(h);
      }
      sensors.push_back(s);
    }
  }
  return sensors;
}

// Loads a mesh with assimp and returns binary STL bytes (triangles in the file's coordinates,
// scaled). Throws ModelError naming the URDF, link and file.
// A mesh's triangles (three vertices each, in the file's coordinates, scaled), loaded with assimp.
std::vector<Eigen::Vector3d> load_triangles(const MeshAsset& asset, const std::string& where) {
  if (!fs::is_regular_file(asset.source_path)) {
    throw ModelError("models: " + where + ": mesh file " + asset.source_path +
                     " does not exist (generate the meshes or fix the filename)");
  }
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(asset.source_path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                               aiProcess_PreTransformVertices);
  if (!scene || !scene->mRootNode || scene->mNumMeshes == 0) {
    throw ModelError("models: " + where + ": cannot load mesh " + asset.source_path + ": " +
                     importer.GetErrorString());
  }
  std::vector<Eigen::Vector3d> vertices;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      for (int k = 0; k < 3; ++k) {
        const aiVector3D& p = mesh->mVertices[face.mIndices[k]];
        vertices.push_back(Eigen::Vector3d(p.x, p.y, p.z).cwiseProduct(asset.scale));
      }
    }
  }
  if (vertices.empty()) {
    throw ModelError("models: " + where + ": mesh " + asset.source_path + " has no triangles");
  }
  return vertices;
}

std::string mesh_to_stl(const MeshAsset& asset, const std::string& where) {
  const std::vector<Eigen::Vector3d> vertices = load_triangles(asset, where);
  std::vector<float> triangles;  // 12 floats each: normal, three vertices
  for (std::size_t t = 0; t + 2 < vertices.size(); t += 3) {
    const Eigen::Vector3d* v = &vertices[t];
    Eigen::Vector3d n = (v[1] - v[0]).cross(v[2] - v[0]);
    if (n.norm() > 0) n.normalize();
    for (int k = 0; k < 3; ++k) triangles.push_back(static_cast<float>(n[k]));
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) triangles.push_back(static_cast<float>(v[i][k]));
  }
  const std::uint32_t count = static_cast<std::uint32_t>(triangles.size() / 12);
  std::string stl(80, '\0');
  const char header[] = "binary STL written by the vorbench model builder";
  std::memcpy(stl.data(), header, sizeof header - 1);
  stl.append(reinterpret_cast<const char*>(&count), 4);
  for (std::uint32_t t = 0; t < count; ++t) {
    stl.append(reinterpret_cast<const char*>(&triangles[t * 12]), 48);
    stl.append(2, '\0');
  }
  return stl;
}

// An eye camera: the MuJoCo camera frame (looking along -z, y up) in its link.
struct CameraSpec {
  std::string link;
  Eigen::Isometry3d in_link = Eigen::Isometry3d::Identity();
  double fovy_deg = 50;
};

// MJCF names of the six head joints, in the order neck pitch, roll, yaw, eyes tilt, left pan,
// right pan (the simulation backend looks them up).
constexpr const char* kCanonicalJoints[6] = {"neck_pitch", "neck_roll", "neck_yaw",
                                             "eyes_tilt",  "l_eye_pan", "r_eye_pan"};

class Builder {
 public:
  Builder(const ModelBuildOptions& options, urdf::ModelInterfaceSharedPtr model)
      : o_(options), model_(std::move(model)) {}

  ModelBuildResult build();

 private:
  std::string where(const std::string& element) const { return o_.urdf_path + ": " + element; }
  urdf::JointConstSharedPtr require_joint(const std::string& name, const char* role);
  urdf::LinkConstSharedPtr require_link(const std::string& name, const char* role) const;
  void compute_zero_pose(const urdf::LinkConstSharedPtr& link, const Eigen::Isometry3d& world);
  bool moved_by_eye_joint(const urdf::LinkConstSharedPtr& link) const;
  bool is_below(const std::string& link, const std::string& ancestor) const;
  bool dropped(const urdf::JointConstSharedPtr& joint) const;
  int count_links(const urdf::LinkConstSharedPtr& link) const;
  void mark_needed(const std::string& link);
  void choose_cameras();
  void choose_imu();
  double joint_damping(const urdf::JointConstSharedPtr& joint) const;
  void check_inertia(const urdf::LinkConstSharedPtr& link, const Eigen::Vector3d& com, double mass,
                     Eigen::Matrix3d* inertia);
  void write_body(const urdf::LinkConstSharedPtr& link, int depth, std::string* xml);
  std::string mesh_for(const urdf::Mesh& mesh, const std::string& element);

  const ModelBuildOptions& o_;
  urdf::ModelInterfaceSharedPtr model_;
  std::map<std::string, Eigen::Isometry3d> world_at_zero_;  // link frames at the zero pose
  std::map<std::string, MeshAsset> meshes_;                 // by MJCF mesh name
  std::set<std::string> eye_joint_names_;
  std::string tilt_joint_name_;
  std::string urdf_names_[6];  // the URDF's names of the head joints (kCanonicalJoints order)
  std::map<std::string, std::string> canonical_;  // URDF joint name -> MJCF joint name
  std::set<std::string> needed_links_;  // links on the way from the root to a head element
  CameraSpec cameras_[2];               // left, right
  int eye_width_px_ = 320, eye_height_px_ = 240;
  Eigen::Vector3d imu_pos_in_link_ = Eigen::Vector3d::Zero();
  bool servo_feedforward_ = false;
  std::vector<GazeboSensor> sensors_;
  Eigen::Quaterniond imu_quat_in_link_ = Eigen::Quaterniond::Identity();
  std::map<std::string, int> geom_count_;
  ModelBuildResult result_;
};

urdf::JointConstSharedPtr Builder::require_joint(const std::string& name, const char* role) {
  auto joint = model_->getJoint(name);
  if (!joint && o_.auto_joint_names && (joint = model_->getJoint(name + "_joint"))) {
    result_.conventions = "icub-models";
  }
  if (!joint) {
    throw ModelError("models: " + where("joint '" + name + "'") + " not found" +
                     (o_.auto_joint_names ? " (nor '" + name + "_joint')" : std::string()) +
                     "; the builder needs it as " + role +
                     ". Fix: give the URDF's joint names with --joints "
                     "PITCH,ROLL,YAW,TILT,LEFT_PAN,RIGHT_PAN");
  }
  if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS) {
    throw ModelError("models: " + where("joint '" + name + "'") + " must be revolute (it is " +
                     role + ")");
  }
  return joint;
}

urdf::LinkConstSharedPtr Builder::require_link(const std::string& name, const char* role) const {
  auto link = model_->getLink(name);
  if (!link) {
    throw ModelError("models: " + where("link '" + name + "'") +
                     " not found; the builder needs it as " + role +
                     " (add the link to the URDF or change the name in the build options)");
  }
  return link;
}

void Builder::compute_zero_pose(const urdf::LinkConstSharedPtr& link,
                                const Eigen::Isometry3d& world) {
  world_at_zero_[link->name] = world;
  for (const auto& joint : link->child_joints) {
    auto child = model_->getLink(joint->child_link_name);
    if (child)
      compute_zero_pose(child, world * to_isometry(joint->parent_to_joint_origin_transform));
  }
}

bool Builder::moved_by_eye_joint(const urdf::LinkConstSharedPtr& link) const {
  for (auto l = link; l && l->parent_joint; l = l->getParent()) {
    if (eye_joint_names_.count(l->parent_joint->name) &&
        l->parent_joint->name != tilt_joint_name_) {
      return true;  // below a per-eye pan joint (the shared tilt link itself is not an eye)
    }
  }
  return false;
}

bool Builder::is_below(const std::string& link, const std::string& ancestor) const {
  for (auto l = model_->getLink(link); l; l = l->getParent()) {
    if (l->name == ancestor) return true;
  }
  return false;
}

// Movable joints other than the head's six carry the rest of the robot (arms, legs): dropped
// with everything below them, unless a head element is below (the torso: welded).
bool Builder::dropped(const urdf::JointConstSharedPtr& joint) const {
  return joint->type != urdf::Joint::FIXED && !canonical_.count(joint->name) &&
         !needed_links_.count(joint->child_link_name);
}

int Builder::count_links(const urdf::LinkConstSharedPtr& link) const {
  int n = 1;
  for (const auto& j : link->child_joints) {
    if (auto child = model_->getLink(j->child_link_name)) n += count_links(child);
  }
  return n;
}

void Builder::mark_needed(const std::string& link) {
  for (auto l = model_->getLink(link); l; l = l->getParent()) needed_links_.insert(l->name);
}

double Builder::joint_damping(const urdf::JointConstSharedPtr& joint) const {
  return joint && joint->dynamics ? joint->dynamics->damping : 0.0;
}

void Builder::choose_cameras() {
  const bool links = model_->getLink(o_.left_camera_link) && model_->getLink(o_.right_camera_link);
  if (o_.camera_source != "auto" && o_.camera_source != "link" && o_.camera_source != "sensor") {
    throw ModelError("models: camera source '" + o_.camera_source +
                     "' is not one of auto, link, sensor. Fix: --camera-source auto|link|sensor");
  }
  const bool any_sensor = std::any_of(sensors_.begin(), sensors_.end(),
                                      [](const GazeboSensor& c) { return c.type == "camera"; });
  // auto: the links when the URDF has them or no camera sensor at all (a missing link is named).
  const bool use_links =
      o_.camera_source == "link" || (o_.camera_source == "auto" && (links || !any_sensor));
  const char* side[2] = {"left", "right"};
  if (use_links) {
    const std::string names[2] = {o_.left_camera_link, o_.right_camera_link};
    for (int i = 0; i < 2; ++i) {
      require_link(names[i], i == 0 ? "the left eye camera frame" : "the right eye camera frame");
      cameras_[i].link = names[i];
      // MuJoCo cameras look along -z with +y up; the iKin eye frame looks along +z with y down:
      // a half turn about x.
      cameras_[i].in_link.linear() = Eigen::Quaterniond(0, 1, 0, 0).toRotationMatrix();
      cameras_[i].fovy_deg = o_.eye_fovy_deg;
      result_.report.push_back(std::string(side[i]) + "_eye: camera in link " + names[i] +
                               " (iKin eye frame), fovy " + num(o_.eye_fovy_deg) + " deg, " +
                               std::to_string(o_.eye_width_px) + "x" +
                               std::to_string(o_.eye_height_px));
    }
    eye_width_px_ = o_.eye_width_px;
    eye_height_px_ = o_.eye_height_px;
    return;
  }
  // A Gazebo camera looks along its +x with z up: the MuJoCo camera's x (right) is its -y, y
  // (up) its z, z (backward) its -x.
  Eigen::Matrix3d gazebo_to_mujoco;
  gazebo_to_mujoco.col(0) = -Eigen::Vector3d::UnitY();
  gazebo_to_mujoco.col(1) = Eigen::Vector3d::UnitZ();
  gazebo_to_mujoco.col(2) = -Eigen::Vector3d::UnitX();
  const GazeboSensor* chosen[2] = {nullptr, nullptr};
  const std::string pan_child[2] = {model_->getJoint(urdf_names_[4])->child_link_name,
                                    model_->getJoint(urdf_names_[5])->child_link_name};
  for (int i = 0; i < 2; ++i) {
    for (const auto& sensor : sensors_) {
      if (sensor.type == "camera" && is_below(sensor.link, pan_child[i])) {
        chosen[i] = &sensor;
        break;
      }
    }
    if (!chosen[i]) {
      throw ModelError("models: " + where("link '" + pan_child[i] + "'") +
                       ": no Gazebo <sensor type=\"camera\"> on it or below it, and no camera "
                       "links " +
                       o_.left_camera_link + " / " + o_.right_camera_link +
                       ". Fix: add the sensor, or name the eye camera links with "
                       "--left-camera-link and --right-camera-link");
    }
    const GazeboSensor& c = *chosen[i];
    cameras_[i].link = c.link;
    cameras_[i].in_link = c.pose;
    cameras_[i].in_link.linear() = c.pose.linear() * gazebo_to_mujoco;
    // Square pixels: tan(fovy / 2) = tan(hfov / 2) x height / width.
    cameras_[i].fovy_deg =
        2.0 * std::atan(std::tan(0.5 * c.horizontal_fov_rad) * c.height_px / c.width_px) * 180.0 /
        std::numbers::pi;
    result_.report.push_back(std::string(side[i]) + "_eye: sensor '" + c.name + "' on link " +
                             c.link + " (" + o_.urdf_path + ":" + std::to_string(c.line) + "), " +
                             std::to_string(c.width_px) + "x" + std::to_string(c.height_px) +
                             ", horizontal fov " + num(c.horizontal_fov_rad) + " rad = fovy " +
                             num(cameras_[i].fovy_deg) + " deg");
  }
  if (chosen[0]->width_px != chosen[1]->width_px || chosen[0]->height_px != chosen[1]->height_px ||
      chosen[0]->horizontal_fov_rad != chosen[1]->horizontal_fov_rad) {
    throw ModelError("models: " + o_.urdf_path + ":" + std::to_string(chosen[1]->line) +
                     ": the eye camera sensors '" + chosen[0]->name + "' and '" + chosen[1]->name +
                     "' differ in image size or field of view; the simulation renders both eyes "
                     "alike. Fix: give them the same <image> and <horizontal_fov>");
  }
  eye_width_px_ = chosen[0]->width_px;
  eye_height_px_ = chosen[0]->height_px;
}

void Builder::choose_imu() {
  for (const auto& sensor : sensors_) {
    if (sensor.type != "imu" || sensor.link != o_.imu_link) continue;
    if (!o_.imu_sensor.empty() && sensor.name != o_.imu_sensor) continue;
    imu_pos_in_link_ = sensor.pose.translation();
    result_.report.push_back("imu: sensor '" + sensor.name + "' on link " + sensor.link + " (" +
                             o_.urdf_path + ":" + std::to_string(sensor.line) + "), at " +
                             vec3(imu_pos_in_link_) + " m in the link; axes the neck's");
    return;
  }
  if (!o_.imu_sensor.empty()) {
    throw ModelError("models: " + where("link '" + o_.imu_link + "'") +
                     ": has no Gazebo <sensor type=\"imu\" name=\"" + o_.imu_sensor +
                     "\">. Fix: name one of the URDF's IMU sensors with --imu-sensor, or leave it "
                     "out (the IMU then sits at the link's origin)");
  }
  result_.report.push_back("imu: at the origin of link " + o_.imu_link + "; axes the neck's");
}

std::string Builder::mesh_for(const urdf::Mesh& mesh, const std::string& element) {
  MeshAsset asset;
  asset.source_path = resolve_mesh(mesh.filename, o_.package_root, o_.urdf_path);
  asset.scale = Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z);
  const std::string stem = fs::path(asset.source_path).stem().string();
  std::string name = stem;
  if (asset.scale != Eigen::Vector3d(1, 1, 1)) name += "_scaled_" + num(asset.scale.x());
  auto found = meshes_.find(name);
  if (found != meshes_.end()) {
    if (found->second.source_path != asset.source_path) {
      throw ModelError("models: " + where(element) + ": mesh " + asset.source_path +
                       " has the same file name as " + found->second.source_path +
                       " (rename one of them)");
    }
    return name;
  }
  asset.name = name;
  asset.stl_file = name + ".stl";
  if (!fs::is_regular_file(asset.source_path)) {
    throw ModelError("models: " + where(element) + ": mesh '" + mesh.filename + "' resolves to " +
                     asset.source_path +
                     ", which does not exist. Fix: give the folder package:// stands for with "
                     "--package-root (icub-models: the folder holding meshes_creo2urdf/), or fix "
                     "the filename");
  }
  meshes_[name] = asset;
  return name;
}

// No body of mass m lying within R of its centre of mass has a moment of inertia above m R^2.
// An inertia above that bound (icub-models gives several links a placeholder 0.01 kg m^2, e.g. a
// 33 g eye 2 cm across) is replaced by that of the link's visual meshes as a uniform solid of the
// link's mass, about its centre of mass: the placeholder would make the eye a flywheel that the
// head's accelerations drag and its servo hardly turns.
void Builder::check_inertia(const urdf::LinkConstSharedPtr& link, const Eigen::Vector3d& com,
                            double mass, Eigen::Matrix3d* inertia) {
  std::vector<Eigen::Vector3d> v;  // triangles in the link frame
  for (const auto& visual : link->visual_array) {
    if (!visual || !visual->geometry || visual->geometry->type != urdf::Geometry::MESH) continue;
    const auto& mesh = static_cast<const urdf::Mesh&>(*visual->geometry);
    MeshAsset asset;
    asset.source_path = resolve_mesh(mesh.filename, o_.package_root, o_.urdf_path);
    asset.scale = Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z);
    if (!fs::is_regular_file(asset.source_path)) return;  // mesh_for reports it
    const Eigen::Isometry3d at = to_isometry(visual->origin);
    for (const auto& p : load_triangles(asset, where("link '" + link->name + "'")))
      v.push_back(at * p);
  }
  if (v.empty()) return;
  double r2 = 0;
  for (const auto& p : v) r2 = std::max(r2, (p - com).squaredNorm());
  const double largest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(*inertia).eigenvalues()(2);
  if (largest <= mass * r2 * (1 + 1e-9)) return;
  // Volume integrals over signed tetrahedra (origin, triangle): volume, first and second moments.
  double volume = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d canonical;  // second moment of the unit tetrahedron, times 6
  canonical << 2, 1, 1, 1, 2, 1, 1, 1, 2;
  canonical /= 20.0;
  for (std::size_t t = 0; t + 2 < v.size(); t += 3) {
    Eigen::Matrix3d a;
    a << v[t], v[t + 1], v[t + 2];
    const double det = a.determinant();
    volume += det / 6.0;
    first += det / 24.0 * (v[t] + v[t + 1] + v[t + 2]);
    second += det / 6.0 * (a * canonical * a.transpose());
  }
  Eigen::Matrix3d replaced;
  std::string how;
  if (std::fabs(volume) > 1e-12 && std::isfinite(volume)) {
    if (volume < 0) volume = -volume, first = -first, second = -second;  // inward normals
    const Eigen::Matrix3d about_com =
        second - first * com.transpose() - com * first.transpose() + volume * com * com.transpose();
    replaced = mass / volume * (about_com.trace() * Eigen::Matrix3d::Identity() - about_com);
    how = "its meshes as a uniform solid";
  } else {  // no volume (an open surface): a uniform ball of its extent
    replaced = 0.4 * mass * r2 * Eigen::Matrix3d::Identity();
    how = "a uniform ball of its meshes' extent";
  }
  result_.report.push_back("inertia of link " + link->name + " from " + how + ": the URDF's " +
                           num(largest) + " kg m^2 exceeds mass x extent^2 = " + num(mass * r2) +
                           " kg m^2; now diagonal " + vec3(replaced.diagonal()));
  *inertia = replaced;
}

void Builder::write_body(const urdf::LinkConstSharedPtr& link, int depth, std::string* xml) {
  const std::string pad(static_cast<std::size_t>(depth) * 2, ' ');
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  if (link->parent_joint)
    origin = to_isometry(link->parent_joint->parent_to_joint_origin_transform);
  *xml += pad + "<body name=\"" + link->name + "\" " + pose_attrs(origin) + ">\n";
  const std::string in = pad + "  ";

  const auto& joint = link->parent_joint;
  const bool is_eye = joint && eye_joint_names_.count(joint->name);
  // A movable joint that is not one of the head's is welded (write_body is not called for the
  // dropped ones).
  const bool moves = joint && joint->type != urdf::Joint::FIXED && canonical_.count(joint->name);
  if (moves) {
    Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
    if (axis.norm() < 1e-9) {
      throw ModelError("models: " + where("joint '" + joint->name + "'") + ": axis is zero");
    }
    std::string j = in + "<joint name=\"" + canonical_.at(joint->name) +
                    "\" type=\"hinge\" axis=\"" + vec3(axis.normalized()) + "\"";
    if (joint->type == urdf::Joint::REVOLUTE) {
      if (!joint->limits) {
        throw ModelError("models: " + where("joint '" + joint->name + "'") +
                         ": revolute joint without <limit>");
      }
      j += " limited=\"true\" range=\"" + num(joint->limits->lower) + " " +
           num(joint->limits->upper) + "\"";
    }
    const double damping = joint_damping(joint);
    const double friction = joint->dynamics ? joint->dynamics->friction : 0.0;
    const double armature = is_eye ? o_.eye_armature_kg_m2 : o_.neck_armature_kg_m2;
    j += " damping=\"" + num(damping) + "\" frictionloss=\"" + num(friction) + "\" armature=\"" +
         num(armature) + "\"/>\n";
    *xml += j;
  }

  if (link->inertial) {
    const auto& in_ = *link->inertial;
    if (!(in_.mass > 0)) {
      throw ModelError("models: " + where("link '" + link->name + "' <inertial>") +
                       ": mass must be positive");
    }
    Eigen::Matrix3d inertia;
    inertia << in_.ixx, in_.ixy, in_.ixz, in_.ixy, in_.iyy, in_.iyz, in_.ixz, in_.iyz, in_.izz;
    const Eigen::Isometry3d frame = to_isometry(in_.origin);
    // URDF gives the inertia in the inertial frame; MJCF's fullinertia is in the body frame.
    Eigen::Matrix3d body_inertia = frame.linear() * inertia * frame.linear().transpose();
    check_inertia(link, frame.translation(), in_.mass, &body_inertia);
    *xml += in + "<inertial pos=\"" + vec3(frame.translation()) + "\" mass=\"" + num(in_.mass) +
            "\" fullinertia=\"" + num(body_inertia(0, 0)) + " " + num(body_inertia(1, 1)) + " " +
            num(body_inertia(2, 2)) + " " + num(body_inertia(0, 1)) + " " +
            num(body_inertia(0, 2)) + " " + num(body_inertia(1, 2)) + "\"/>\n";
  } else if (moves) {
    throw ModelError("models: " + where("link '" + link->name + "'") + " is moved by joint '" +
                     joint->name + "' but has no <inertial> (give it a mass and an inertia)");
  }

  const int group = moved_by_eye_joint(link) ? 2 : 1;
  int index = 0;
  for (const auto& visual : link->visual_array) {
    if (!visual || !visual->geometry) continue;
    const std::string element = "link '" + link->name + "' visual " + std::to_string(index);
    std::string name =
        visual->name.empty() ? link->name + "_visual_" + std::to_string(index) : visual->name;
    if (geom_count_[name]++) name += "_" + std::to_string(geom_count_[name]);
    ++index;
    std::string shape;
    const auto& g = *visual->geometry;
    switch (g.type) {
      case urdf::Geometry::MESH:
        shape =
            "type=\"mesh\" mesh=\"" + mesh_for(static_cast<const urdf::Mesh&>(g), element) + "\"";
        break;
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(g);
        shape = "type=\"box\" size=\"" + vec3(b.dim.x / 2, b.dim.y / 2, b.dim.z / 2) + "\"";
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(g);
        shape = "type=\"cylinder\" size=\"" + num(c.radius) + " " + num(c.length / 2) + "\"";
        break;
      }
      case urdf::Geometry::SPHERE:
        shape = "type=\"sphere\" size=\"" + num(static_cast<const urdf::Sphere&>(g).radius) + "\"";
        break;
    }
    urdf::Color color;
    color.init("0.6 0.6 0.6 1");
    if (visual->material) color = visual->material->color;
    auto channel = [](float c) {  // URDF colours are floats: 4 digits say all they hold
      char buf[16];
      std::snprintf(buf, sizeof buf, "%.4g", static_cast<double>(c));
      return std::string(buf);
    };
    *xml += in + "<geom name=\"" + name + "\" " + shape + " " +
            pose_attrs(to_isometry(visual->origin)) + " rgba=\"" + channel(color.r) + " " +
            channel(color.g) + " " + channel(color.b) + " " + channel(color.a) + "\" group=\"" +
            std::to_string(group) + "\" contype=\"0\" conaffinity=\"0\"/>\n";
  }

  if (link->name == o_.imu_link) {
    *xml += in + "<site name=\"imu\" pos=\"" + vec3(imu_pos_in_link_) + "\" quat=\"" +
            quat_wxyz(imu_quat_in_link_) + "\" size=\"0.005\" group=\"4\"/>\n";
  }
  for (int i = 0; i < 2; ++i) {
    if (link->name != cameras_[i].link) continue;
    *xml += in + "<camera name=\"" + std::string(i == 0 ? "left_eye" : "right_eye") + "\" " +
            pose_attrs(cameras_[i].in_link) + " fovy=\"" + num(cameras_[i].fovy_deg) + "\"/>\n";
  }

  for (const auto& child_joint : link->child_joints) {
    auto child = model_->getLink(child_joint->child_link_name);
    if (child && !dropped(child_joint)) write_body(child, depth + 1, xml);
  }
  *xml += pad + "</body>\n";
}

ModelBuildResult Builder::build() {
  // Everything the simulation relies on must exist before anything is written.
  if (o_.neck_joints.size() != 3 || o_.eye_joints.size() != 3) {
    throw ModelError(
        "models: build options need 3 neck joints (pitch, roll, yaw) and 3 eye "
        "joints (tilt, left pan, right pan)");
  }
  const char* neck_roles[] = {"the neck pitch joint", "the neck roll joint", "the neck yaw joint"};
  const char* eye_roles[] = {"the eye tilt joint", "the left eye pan joint",
                             "the right eye pan joint"};
  result_.conventions = "vorbench";
  std::vector<urdf::JointConstSharedPtr> neck, eyes;
  for (int i = 0; i < 3; ++i) neck.push_back(require_joint(o_.neck_joints[i], neck_roles[i]));
  for (int i = 0; i < 3; ++i) eyes.push_back(require_joint(o_.eye_joints[i], eye_roles[i]));
  std::string mapping = "joints (MJCF <- URDF):";
  for (int i = 0; i < 6; ++i) {
    const auto& j =
        i < 3 ? neck[static_cast<std::size_t>(i)] : eyes[static_cast<std::size_t>(i - 3)];
    if (canonical_.count(j->name)) {
      throw ModelError("models: " + where("joint '" + j->name + "'") +
                       " is named for two of the head's joints. Fix: give six different names");
    }
    canonical_[j->name] = kCanonicalJoints[i];
    urdf_names_[i] = j->name;
    if (i >= 3) eye_joint_names_.insert(j->name);
    mapping += std::string(i ? "," : "") + " " + kCanonicalJoints[i] + " <- " + j->name;
  }
  tilt_joint_name_ = eyes[0]->name;
  result_.report.push_back("conventions: " + result_.conventions);
  result_.report.push_back(mapping);
  require_link(o_.imu_link, "the IMU link");
  if (o_.servo_feedforward != "auto" && o_.servo_feedforward != "on" &&
      o_.servo_feedforward != "off") {
    throw ModelError("models: servo_feedforward '" + o_.servo_feedforward +
                     "' is not one of auto, on, off. Fix: --servo-feedforward auto|on|off");
  }
  servo_feedforward_ = o_.servo_feedforward == "on" ||
                       (o_.servo_feedforward == "auto" && result_.conventions == "icub-models");
  sensors_ = read_gazebo_sensors(o_.urdf_path);
  choose_cameras();
  choose_imu();
  auto left_cam = model_->getLink(cameras_[0].link);
  auto right_cam = model_->getLink(cameras_[1].link);
  for (const auto& j : neck) mark_needed(j->child_link_name);
  for (const auto& j : eyes) mark_needed(j->child_link_name);
  mark_needed(cameras_[0].link);
  mark_needed(cameras_[1].link);
  mark_needed(o_.imu_link);
  {
    std::string welded, dropped_joints;
    int dropped_links = 0;
    // Walk the kept tree: a dropped joint takes its whole branch.
    std::function<void(const urdf::LinkConstSharedPtr&)> walk =
        [&](const urdf::LinkConstSharedPtr& link) {
          for (const auto& joint : link->child_joints) {
            auto child = model_->getLink(joint->child_link_name);
            if (!child) continue;
            if (dropped(joint)) {
              dropped_joints += (dropped_joints.empty() ? "" : ", ") + joint->name;
              dropped_links += count_links(child);
              continue;
            }
            if (joint->type != urdf::Joint::FIXED && !canonical_.count(joint->name))
              welded += (welded.empty() ? "" : ", ") + joint->name;
            walk(child);
          }
        };
    walk(model_->getRoot());
    if (!welded.empty()) result_.report.push_back("welded (not moved): " + welded);
    if (!dropped_joints.empty()) {
      result_.report.push_back("dropped: " + std::to_string(dropped_links) + " links moved by " +
                               dropped_joints);
    }
    if (servo_feedforward_) {
      std::string d =
          "servos feed forward the joint damping (N m s/rad) and, on the eyes, gravity:";
      for (int i = 0; i < 6; ++i) {
        d += std::string(i ? "," : "") + " " + kCanonicalJoints[i] + " " +
             num(joint_damping(model_->getJoint(urdf_names_[i])));
      }
      result_.report.push_back(d);
    }
  }
  for (const auto& j : eyes) {
    if (!j->limits || j->limits->velocity <= 0) {
      throw ModelError("models: " + where("joint '" + j->name + "' <limit>") +
                       ": needs a positive velocity limit (rad/s) for the velocity servo");
    }
  }

  compute_zero_pose(model_->getRoot(), Eigen::Isometry3d::Identity());
  // IMU axes: the neck joint axes in the root frame at the zero pose, expressed in the IMU link.
  Eigen::Matrix3d axes;
  for (int i = 0; i < 3; ++i) {
    const auto& j = neck[static_cast<std::size_t>(i)];
    const Eigen::Isometry3d joint_frame =
        world_at_zero_.at(j->parent_link_name) * to_isometry(j->parent_to_joint_origin_transform);
    axes.col(i) =
        joint_frame.linear() * Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
  }
  if ((axes.transpose() * axes - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      axes.determinant() < 0) {
    throw ModelError("models: " + o_.urdf_path +
                     ": the neck pitch, roll and yaw axes are not a right-handed orthogonal set at "
                     "the zero pose; the IMU frame is built from them");
  }
  imu_quat_in_link_ =
      Eigen::Quaterniond(world_at_zero_.at(o_.imu_link).linear().transpose() * axes);

  // The target plane faces the eyes, target_distance_m along their optical axis (+z of the
  // camera frames) from the midpoint between them.
  const Eigen::Isometry3d root_in_world(Eigen::Translation3d(0, 0, o_.root_height_m));
  const Eigen::Isometry3d lc =
      root_in_world * world_at_zero_.at(left_cam->name) * cameras_[0].in_link;
  const Eigen::Isometry3d rc =
      root_in_world * world_at_zero_.at(right_cam->name) * cameras_[1].in_link;
  const Eigen::Vector3d eyes_mid = 0.5 * (lc.translation() + rc.translation());
  const Eigen::Vector3d optical = -lc.linear().col(2).normalized();
  const Eigen::Vector3d target_centre = eyes_mid + o_.target_distance_m * optical;
  Eigen::Matrix3d target_axes;  // plane z toward the eyes, plane y up
  target_axes.col(2) = -optical;
  target_axes.col(0) = Eigen::Vector3d::UnitZ().cross(target_axes.col(2)).normalized();
  target_axes.col(1) = target_axes.col(2).cross(target_axes.col(0));

  std::string body_xml;
  write_body(model_->getRoot(), 2, &body_xml);

  fs::create_directories(fs::path(o_.out_dir) / "meshes");
  fs::create_directories(fs::path(o_.out_dir) / "textures");
  ModelBuildResult result = result_;
  for (const auto& [name, asset] : meshes_) {
    const std::string path = (fs::path(o_.out_dir) / "meshes" / asset.stl_file).string();
    write_file_atomically(path, mesh_to_stl(asset, o_.urdf_path + ": mesh '" + name + "'"));
    result.files_written.push_back(path);
  }
  const TextureKind* kind = &texture_kind_of(o_);
  NoiseTextureOptions tex;
  tex.width_px = o_.texture_width_px;
  tex.height_px = o_.texture_height_px;
  tex.seed = o_.texture_seed;
  const std::string texture_path =
      (fs::path(o_.out_dir) / "textures" / "target_noise.png").string();
  write_png_rgb(texture_path, tex.width_px, tex.height_px,
                make_noise_texture(with_texture_kind(tex, *kind)));
  result.files_written.push_back(texture_path);

  const int off_w = std::max(eye_width_px_, o_.scene_width_px);
  const int off_h = std::max(eye_height_px_, o_.scene_height_px);
  const Eigen::Vector3d head_at_zero =
      (root_in_world * world_at_zero_.at(o_.imu_link)).translation();
  std::string x;
  x += "<!-- " + model_->getName() + ": written by the vorbench model builder from " +
       fs::path(o_.urdf_path).filename().string() + "; do not edit, rebuild. -->\n";
  x += "<mujoco model=\"" + model_->getName() + "\">\n";
  x += "  <compiler angle=\"radian\" meshdir=\"meshes\" texturedir=\"textures\" "
       "inertiafromgeom=\"false\" boundmass=\"0\" boundinertia=\"0\"/>\n";
  x += "  <option timestep=\"" + num(o_.physics_dt_s) +
       "\" integrator=\"Euler\" gravity=\"0 0 -9.81\"/>\n";
  x += "  <visual>\n";
  x += "    <global offwidth=\"" + std::to_string(off_w) + "\" offheight=\"" +
       std::to_string(off_h) + "\"/>\n";
  // Software rendering: no multisampling, no shadows (each is several times slower).
  x += "    <quality shadowsize=\"0\" offsamples=\"0\"/>\n";
  // An ambient-only headlight: lighting that does not move with the camera keeps the target's
  // brightness constant while the eyes turn (optical flow assumes it).
  x += "    <headlight ambient=\"0.45 0.45 0.45\" diffuse=\"0 0 0\" specular=\"0 0 0\"/>\n";
  x += "    <map znear=\"0.005\" zfar=\"30\"/>\n";
  x += "  </visual>\n";
  x += "  <custom>\n";
  x += "    <numeric name=\"eye_width_px\" data=\"" + std::to_string(eye_width_px_) + "\"/>\n";
  x += "    <numeric name=\"eye_height_px\" data=\"" + std::to_string(eye_height_px_) + "\"/>\n";
  if (servo_feedforward_) x += "    <numeric name=\"servo_feedforward\" data=\"1\"/>\n";
  x += "  </custom>\n";
  x += "  <statistic extent=\"2\" center=\"" + vec3(head_at_zero) + "\"/>\n";
  x += "  <asset>\n";
  for (const auto& [name, asset] : meshes_) {
    x += "    <mesh name=\"" + name + "\" file=\"" + asset.stl_file + "\"/>\n";
  }
  x += "    <texture name=\"target_noise\" type=\"2d\" file=\"target_noise.png\"/>\n";
  x += "    <material name=\"target\" texture=\"target_noise\" texrepeat=\"1 1\" "
       "texuniform=\"false\" specular=\"0\" shininess=\"0\" reflectance=\"0\"/>\n";
  // The surround (below) carries the same noise at the front plane's scale: one texture per
  // target_width_m x target_height_m.
  if (!o_.textured_surround) {
    x += "    <material name=\"target_surround\" rgba=\"0.5 0.5 0.5 1\" specular=\"0\" "
         "shininess=\"0\" reflectance=\"0\"/>\n";
  } else {
    x += "    <material name=\"target_surround\" texture=\"target_noise\" texrepeat=\"" +
         num(1.0 / o_.target_width_m) + " " + num(1.0 / o_.target_height_m) +
         "\" texuniform=\"true\" specular=\"0\" shininess=\"0\" reflectance=\"0\"/>\n";
  }
  x += "    <texture name=\"floor_checker\" type=\"2d\" builtin=\"checker\" rgb1=\"0.55 0.55 0.5\" "
       "rgb2=\"0.4 0.4 0.38\" width=\"256\" height=\"256\"/>\n";
  x +=
      "    <material name=\"floor\" texture=\"floor_checker\" texrepeat=\"8 8\" specular=\"0\"/>\n";
  x += "    <material name=\"wall\" rgba=\"0.75 0.78 0.8 1\" specular=\"0\"/>\n";
  x += "  </asset>\n";
  x += "  <worldbody>\n";
  x += "    <light name=\"key\" directional=\"true\" pos=\"0 0 3\" dir=\"-0.6 0.2 -0.77\" "
       "diffuse=\"0.5 0.5 0.5\" specular=\"0 0 0\" castshadow=\"false\"/>\n";
  x += "    <light name=\"fill\" directional=\"true\" pos=\"0 0 3\" dir=\"0.3 -0.4 -0.87\" "
       "diffuse=\"0.25 0.25 0.25\" specular=\"0 0 0\" castshadow=\"false\"/>\n";
  // Scene geoms in group 3: eye cameras render only this group.
  x += "    <geom name=\"floor\" type=\"plane\" size=\"3 3 0.1\" material=\"floor\" group=\"3\" "
       "contype=\"0\" conaffinity=\"0\"/>\n";
  const double room = 3.0, wall_h = 1.5;
  const char* walls[][2] = {{"wall_front", "-3 0 1.5"},
                            {"wall_back", "3 0 1.5"},
                            {"wall_left", "0 -3 1.5"},
                            {"wall_right", "0 3 1.5"}};
  for (int i = 0; i < 4; ++i) {
    const bool along_y = i < 2;
    x += "    <geom name=\"" + std::string(walls[i][0]) + "\" type=\"box\" pos=\"" + walls[i][1] +
         "\" size=\"" + (along_y ? vec3(0.02, room, wall_h) : vec3(room, 0.02, wall_h)) +
         "\" material=\"wall\" group=\"3\" contype=\"0\" conaffinity=\"0\"/>\n";
  }
  Eigen::Isometry3d target_pose = Eigen::Isometry3d::Identity();
  target_pose.linear() = target_axes;
  target_pose.translation() = target_centre;
  // The target and its surround are one mocap body at the world's origin (its geoms keep their
  // world poses): the sim backend turns it with the head for the gain-adaptation paradigms
  // (a surround at (1 - G) x head velocity), so the eye cameras see the world the paradigm makes.
  x += "    <body name=\"surround\" mocap=\"true\" pos=\"0 0 0\">\n";
  x += "    <geom name=\"target\" type=\"plane\" " + pose_attrs(target_pose) + " size=\"" +
       vec3(o_.target_width_m / 2, o_.target_height_m / 2, 0.05) +
       "\" material=\"target\" group=\"3\" contype=\"0\" conaffinity=\"0\"/>\n";
  // The surround: the front plane alone leaves the eye cameras looking past its edges (in trial 1
  // the eyes hold their start, counter-rotated against the head's, so the gaze swings with the
  // head over 0..2 x its amplitude: 0..48 deg at 150 deg/s, 1 Hz; 64 deg of horizontal field on
  // top of that). Textured planes close a box around the head with the front plane as its front
  // face: the sides at +-target_width_m / 2, the back target_distance_m behind the eyes, a ceiling
  // at the front plane's top edge and a bottom just above the floor, each facing the eyes, so
  // every gaze the neck and eye ranges allow sees texture.
  {
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d across = target_axes.col(0);
    const double d = o_.target_distance_m, half_w = o_.target_width_m / 2,
                 half_h = o_.target_height_m / 2;
    const double top_z = target_centre.z() + half_h, bottom_z = 0.005;
    auto plane = [&](const std::string& name, const Eigen::Vector3d& centre,
                     const Eigen::Vector3d& normal, const Eigen::Vector3d& plane_y, double size_x,
                     double size_y) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear().col(0) = plane_y.cross(normal).normalized();
      pose.linear().col(1) = plane_y.normalized();
      pose.linear().col(2) = normal.normalized();
      pose.translation() = centre;
      x += "    <geom name=\"" + name + "\" type=\"plane\" " + pose_attrs(pose) + " size=\"" +
           vec3(size_x, size_y, 0.05) +
           "\" material=\"target_surround\" group=\"3\" contype=\"0\" conaffinity=\"0\"/>\n";
    };
    const Eigen::Vector3d mid_height = eyes_mid + (target_centre.z() - eyes_mid.z()) * up;
    plane("target_left", mid_height - half_w * across, across, up, d, half_h);
    plane("target_right", mid_height + half_w * across, -across, up, d, half_h);
    plane("target_back", mid_height - d * optical, optical, up, half_w, half_h);
    Eigen::Vector3d top = eyes_mid, bottom = eyes_mid;
    top.z() = top_z;
    bottom.z() = bottom_z;
    plane("target_top", top, -up, optical, half_w, d);
    plane("target_bottom", bottom, up, optical, half_w, d);
  }
  x += "    </body>\n";
  // Third person: in front of the face and to the robot's left, tracking the head.
  const Eigen::Vector3d scene_cam =
      head_at_zero + 0.5 * optical + 0.22 * target_axes.col(0) + Eigen::Vector3d(0, 0, 0.16);
  x += "    <camera name=\"scene\" mode=\"targetbody\" target=\"" + o_.imu_link + "\" pos=\"" +
       vec3(scene_cam) + "\" fovy=\"45\"/>\n";
  x += "    <!-- iCub root frame (x backward, y right, z up) -->\n";
  std::string root_xml = body_xml;
  // The root body sits at the root height (write_body gave it the identity pose).
  const std::string identity = "pos=\"0 0 0\" quat=\"1 0 0 0\"";
  const auto at = root_xml.find(identity);
  root_xml.replace(at, identity.size(),
                   "pos=\"" + vec3(0, 0, o_.root_height_m) + "\" quat=\"1 0 0 0\"");
  x += root_xml;
  x += "  </worldbody>\n";

  x += "  <actuator>\n";
  auto mjcf = [&](const urdf::JointConstSharedPtr& j) { return canonical_.at(j->name); };
  for (const auto& j : neck) {
    const double kv = o_.neck_kv_nm_s_per_rad;
    const double effort = j->limits && j->limits->effort > 0 ? j->limits->effort : 5.0;
    const double vmax =
        j->limits && j->limits->velocity > 0 ? j->limits->velocity : 17.453292519943297;
    x += "    <position name=\"" + mjcf(j) + "_position\" joint=\"" + mjcf(j) + "\" kp=\"" +
         num(o_.neck_kp_nm_per_rad) + "\" ctrllimited=\"true\" ctrlrange=\"" +
         num(j->limits->lower) + " " + num(j->limits->upper) +
         "\" forcelimited=\"true\" forcerange=\"" + num(-effort) + " " + num(effort) + "\"/>\n";
    x += "    <velocity name=\"" + mjcf(j) + "_velocity\" joint=\"" + mjcf(j) + "\" kv=\"" +
         num(kv) + "\" ctrllimited=\"true\" ctrlrange=\"" + num(-vmax) + " " + num(vmax) +
         "\" forcelimited=\"true\" forcerange=\"" + num(-effort) + " " + num(effort) + "\"/>\n";
  }
  for (const auto& j : eyes) {
    const double kv = o_.eye_kv_nm_s_per_rad;
    const double effort = j->limits->effort > 0 ? j->limits->effort : 1.5;
    x += "    <velocity name=\"" + mjcf(j) + "_velocity\" joint=\"" + mjcf(j) + "\" kv=\"" +
         num(kv) + "\" ctrllimited=\"true\" ctrlrange=\"" + num(-j->limits->velocity) + " " +
         num(j->limits->velocity) + "\" forcelimited=\"true\" forcerange=\"" + num(-effort) + " " +
         num(effort) + "\"/>\n";
  }
  x += "  </actuator>\n";
  x += "  <sensor>\n";
  x += "    <gyro name=\"head_gyro\" site=\"imu\"/>\n";
  x += "    <accelerometer name=\"head_accelerometer\" site=\"imu\"/>\n";
  x += "  </sensor>\n";
  x += "</mujoco>\n";

  result.mjcf_path = (fs::path(o_.out_dir) / (model_->getName() + ".xml")).string();
  write_file_atomically(result.mjcf_path, x);
  result.files_written.push_back(result.mjcf_path);
  return result;
}

}  // namespace

ModelBuildResult build_mjcf(const ModelBuildOptions& options) {
  if (options.out_dir.empty()) throw ModelError("models: no output folder given");
  texture_kind_of(options);
  if (!(options.eye_fovy_deg > 1 && options.eye_fovy_deg < 170)) {
    throw ModelError("models: eye camera fovy " + num(options.eye_fovy_deg) +
                     " deg is outside 1..170 deg");
  }
  if (options.eye_width_px <= 0 || options.eye_height_px <= 0 || options.scene_width_px <= 0 ||
      options.scene_height_px <= 0) {
    throw ModelError("models: image sizes must be positive");
  }
  Builder builder(options, parse_urdf(options.urdf_path));
  return builder.build();
}

ModelBuildResult build_icub_head_model(const std::string& source_dir, ModelBuildOptions options) {
  texture_kind_of(options);  // before the meshes are written
  const bool own = options.urdf_path.empty();
  if (own) options.urdf_path = (fs::path(source_dir) / "models" / "icub_head.urdf").string();
  if (own && options.package_root.empty()) {
    options.package_root = (fs::path(options.out_dir) / "generated").string();
    write_icub_head_meshes((fs::path(options.package_root) / "meshes").string());
  }
  return build_mjcf(options);
}

}  // namespace vorbench::models
