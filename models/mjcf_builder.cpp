#include "models/mjcf_builder.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <numbers>
#include <set>

#include "common/atomic_file.h"
#include "models/mesh_generator.h"
#include "models/noise_texture.h"
#include "models/png_writer.h"

namespace vorbench::models {
namespace {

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

std::string resolve_mesh(const std::string& filename, const std::string& package_root) {
  static const std::string kPackage = "package://";
  std::string rest = filename;
  if (rest.rfind(kPackage, 0) == 0) {
    rest = rest.substr(kPackage.size());
    const auto slash = rest.find('/');
    rest = slash == std::string::npos ? "" : rest.substr(slash + 1);
  } else if (rest.rfind("file://", 0) == 0) {
    return rest.substr(7);
  }
  if (!rest.empty() && rest[0] == '/') return rest;
  return (fs::path(package_root) / rest).lexically_normal().string();
}

// Loads a mesh with assimp and returns binary STL bytes (triangles in the file's coordinates,
// scaled). Throws ModelError naming the URDF, link and file.
std::string mesh_to_stl(const MeshAsset& asset, const std::string& where) {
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
  std::vector<float> triangles;  // 12 floats each: normal, three vertices
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      Eigen::Vector3d v[3];
      for (int k = 0; k < 3; ++k) {
        const aiVector3D& p = mesh->mVertices[face.mIndices[k]];
        v[k] = Eigen::Vector3d(p.x, p.y, p.z).cwiseProduct(asset.scale);
      }
      Eigen::Vector3d n = (v[1] - v[0]).cross(v[2] - v[0]);
      if (n.norm() > 0) n.normalize();
      for (int k = 0; k < 3; ++k) triangles.push_back(static_cast<float>(n[k]));
      for (const auto& p : v)
        for (int k = 0; k < 3; ++k) triangles.push_back(static_cast<float>(p[k]));
    }
  }
  const std::uint32_t count = static_cast<std::uint32_t>(triangles.size() / 12);
  if (count == 0) {
    throw ModelError("models: " + where + ": mesh " + asset.source_path + " has no triangles");
  }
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

class Builder {
 public:
  Builder(const ModelBuildOptions& options, urdf::ModelInterfaceSharedPtr model)
      : o_(options), model_(std::move(model)) {}

  ModelBuildResult build();

 private:
  std::string where(const std::string& element) const { return o_.urdf_path + ": " + element; }
  urdf::JointConstSharedPtr require_joint(const std::string& name, const char* role) const;
  urdf::LinkConstSharedPtr require_link(const std::string& name, const char* role) const;
  void compute_zero_pose(const urdf::LinkConstSharedPtr& link, const Eigen::Isometry3d& world);
  bool moved_by_eye_joint(const urdf::LinkConstSharedPtr& link) const;
  void write_body(const urdf::LinkConstSharedPtr& link, int depth, std::string* xml);
  std::string mesh_for(const urdf::Mesh& mesh, const std::string& element);

  const ModelBuildOptions& o_;
  urdf::ModelInterfaceSharedPtr model_;
  std::map<std::string, Eigen::Isometry3d> world_at_zero_;  // link frames at the zero pose
  std::map<std::string, MeshAsset> meshes_;                 // by MJCF mesh name
  std::set<std::string> eye_joint_names_;
  Eigen::Quaterniond imu_quat_in_link_ = Eigen::Quaterniond::Identity();
  std::map<std::string, int> geom_count_;
};

urdf::JointConstSharedPtr Builder::require_joint(const std::string& name, const char* role) const {
  auto joint = model_->getJoint(name);
  if (!joint) {
    throw ModelError("models: " + where("joint '" + name + "'") +
                     " not found; the builder needs it as " + role +
                     " (add it to the URDF or change the joint names in the build options)");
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
        l->parent_joint->name != o_.eye_joints.front()) {
      return true;  // below a per-eye pan joint (the shared tilt link itself is not an eye)
    }
  }
  return false;
}

std::string Builder::mesh_for(const urdf::Mesh& mesh, const std::string& element) {
  MeshAsset asset;
  asset.source_path = resolve_mesh(mesh.filename, o_.package_root);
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
                     ", which does not exist (generate the meshes with `vorbench model build` or "
                     "fix the filename / package root)");
  }
  meshes_[name] = asset;
  return name;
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
  if (joint && joint->type != urdf::Joint::FIXED) {
    if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS) {
      throw ModelError("models: " + where("joint '" + joint->name + "'") +
                       ": only revolute, continuous and fixed joints are supported");
    }
    Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
    if (axis.norm() < 1e-9) {
      throw ModelError("models: " + where("joint '" + joint->name + "'") + ": axis is zero");
    }
    std::string j = in + "<joint name=\"" + joint->name + "\" type=\"hinge\" axis=\"" +
                    vec3(axis.normalized()) + "\"";
    if (joint->type == urdf::Joint::REVOLUTE) {
      if (!joint->limits) {
        throw ModelError("models: " + where("joint '" + joint->name + "'") +
                         ": revolute joint without <limit>");
      }
      j += " limited=\"true\" range=\"" + num(joint->limits->lower) + " " +
           num(joint->limits->upper) + "\"";
    }
    const double damping = joint->dynamics ? joint->dynamics->damping : 0.0;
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
    const Eigen::Matrix3d body_inertia = frame.linear() * inertia * frame.linear().transpose();
    *xml += in + "<inertial pos=\"" + vec3(frame.translation()) + "\" mass=\"" + num(in_.mass) +
            "\" fullinertia=\"" + num(body_inertia(0, 0)) + " " + num(body_inertia(1, 1)) + " " +
            num(body_inertia(2, 2)) + " " + num(body_inertia(0, 1)) + " " +
            num(body_inertia(0, 2)) + " " + num(body_inertia(1, 2)) + "\"/>\n";
  } else if (joint && joint->type != urdf::Joint::FIXED) {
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
    *xml += in + "<site name=\"imu\" pos=\"0 0 0\" quat=\"" + quat_wxyz(imu_quat_in_link_) +
            "\" size=\"0.005\" group=\"4\"/>\n";
  }
  // MuJoCo cameras look along -z with +y up; the iKin eye frame looks along +z with y down:
  // a half turn about x.
  if (link->name == o_.left_camera_link || link->name == o_.right_camera_link) {
    *xml += in + "<camera name=\"" +
            std::string(link->name == o_.left_camera_link ? "left_eye" : "right_eye") +
            "\" pos=\"0 0 0\" quat=\"0 1 0 0\" fovy=\"" + num(o_.eye_fovy_deg) + "\"/>\n";
  }

  for (const auto& child_joint : link->child_joints) {
    auto child = model_->getLink(child_joint->child_link_name);
    if (child) write_body(child, depth + 1, xml);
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
  std::vector<urdf::JointConstSharedPtr> neck, eyes;
  for (int i = 0; i < 3; ++i) neck.push_back(require_joint(o_.neck_joints[i], neck_roles[i]));
  for (int i = 0; i < 3; ++i) eyes.push_back(require_joint(o_.eye_joints[i], eye_roles[i]));
  for (const auto& e : o_.eye_joints) eye_joint_names_.insert(e);
  auto left_cam = require_link(o_.left_camera_link, "the left eye camera frame");
  auto right_cam = require_link(o_.right_camera_link, "the right eye camera frame");
  require_link(o_.imu_link, "the IMU link");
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
  const Eigen::Isometry3d lc = root_in_world * world_at_zero_.at(left_cam->name);
  const Eigen::Isometry3d rc = root_in_world * world_at_zero_.at(right_cam->name);
  const Eigen::Vector3d eyes_mid = 0.5 * (lc.translation() + rc.translation());
  const Eigen::Vector3d optical = lc.linear().col(2).normalized();
  const Eigen::Vector3d target_centre = eyes_mid + o_.target_distance_m * optical;
  Eigen::Matrix3d target_axes;  // plane z toward the eyes, plane y up
  target_axes.col(2) = -optical;
  target_axes.col(0) = Eigen::Vector3d::UnitZ().cross(target_axes.col(2)).normalized();
  target_axes.col(1) = target_axes.col(2).cross(target_axes.col(0));

  std::string body_xml;
  write_body(model_->getRoot(), 2, &body_xml);

  fs::create_directories(fs::path(o_.out_dir) / "meshes");
  fs::create_directories(fs::path(o_.out_dir) / "textures");
  ModelBuildResult result;
  for (const auto& [name, asset] : meshes_) {
    const std::string path = (fs::path(o_.out_dir) / "meshes" / asset.stl_file).string();
    write_file_atomically(path, mesh_to_stl(asset, o_.urdf_path + ": mesh '" + name + "'"));
    result.files_written.push_back(path);
  }
  NoiseTextureOptions tex;
  tex.width_px = o_.texture_width_px;
  tex.height_px = o_.texture_height_px;
  tex.seed = o_.texture_seed;
  const std::string texture_path =
      (fs::path(o_.out_dir) / "textures" / "target_noise.png").string();
  write_png_rgb(texture_path, tex.width_px, tex.height_px, make_noise_texture(tex));
  result.files_written.push_back(texture_path);

  const int off_w = std::max(o_.eye_width_px, o_.scene_width_px);
  const int off_h = std::max(o_.eye_height_px, o_.scene_height_px);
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
  x += "    <material name=\"target_surround\" texture=\"target_noise\" texrepeat=\"" +
       num(1.0 / o_.target_width_m) + " " + num(1.0 / o_.target_height_m) +
       "\" texuniform=\"true\" specular=\"0\" shininess=\"0\" reflectance=\"0\"/>\n";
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
  for (const auto& j : neck) {
    const double effort = j->limits && j->limits->effort > 0 ? j->limits->effort : 5.0;
    const double vmax =
        j->limits && j->limits->velocity > 0 ? j->limits->velocity : 17.453292519943297;
    x += "    <position name=\"" + j->name + "_position\" joint=\"" + j->name + "\" kp=\"" +
         num(o_.neck_kp_nm_per_rad) + "\" ctrllimited=\"true\" ctrlrange=\"" +
         num(j->limits->lower) + " " + num(j->limits->upper) +
         "\" forcelimited=\"true\" forcerange=\"" + num(-effort) + " " + num(effort) + "\"/>\n";
    x += "    <velocity name=\"" + j->name + "_velocity\" joint=\"" + j->name + "\" kv=\"" +
         num(o_.neck_kv_nm_s_per_rad) + "\" ctrllimited=\"true\" ctrlrange=\"" + num(-vmax) + " " +
         num(vmax) + "\" forcelimited=\"true\" forcerange=\"" + num(-effort) + " " + num(effort) +
         "\"/>\n";
  }
  for (const auto& j : eyes) {
    const double effort = j->limits->effort > 0 ? j->limits->effort : 1.5;
    x += "    <velocity name=\"" + j->name + "_velocity\" joint=\"" + j->name + "\" kv=\"" +
         num(o_.eye_kv_nm_s_per_rad) + "\" ctrllimited=\"true\" ctrlrange=\"" +
         num(-j->limits->velocity) + " " + num(j->limits->velocity) +
         "\" forcelimited=\"true\" forcerange=\"" + num(-effort) + " " + num(effort) + "\"/>\n";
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
  if (options.urdf_path.empty()) {
    options.urdf_path = (fs::path(source_dir) / "models" / "icub_head.urdf").string();
  }
  if (options.package_root.empty()) {
    options.package_root = (fs::path(options.out_dir) / "generated").string();
    write_icub_head_meshes((fs::path(options.package_root) / "meshes").string());
  }
  return build_mjcf(options);
}

}  // namespace vorbench::models
