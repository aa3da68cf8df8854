// The model builder: URDF (urdfdom) + meshes (assimp) -> a MuJoCo MJCF with what URDF cannot
// carry: eye cameras, joint servos, an IMU, a textured target, a room, lights and a third-person
// camera. The output is deterministic: same inputs, same bytes.
//
// Names in the MJCF (the simulation backend looks them up):
//   joints     the head's six joints under the canonical names neck_pitch, neck_roll, neck_yaw,
//              eyes_tilt, l_eye_pan, r_eye_pan (whatever the URDF calls them); every other
//              movable joint is welded (on the way from the root to the neck) or dropped with
//              the links it moves (arms, legs)
//   actuators  <neck joint>_position and <neck joint>_velocity (position + velocity servos),
//              <eye joint>_velocity (velocity servos)
//   cameras    left_eye, right_eye (in the camera-frame links, looking along the frame's +z),
//              scene (third person, tracking the IMU link)
//   sensors    head_gyro, head_accelerometer at site imu (site axes: x = neck pitch axis,
//              y = neck roll axis, z = neck yaw axis at the zero pose, iCub joint signs)
//   geom groups 1 head and neck, 2 eyes (hidden from the eye cameras), 3 scene
//   custom     numerics eye_width_px, eye_height_px: the eye cameras' resolution;
//              servo_feedforward 1 when the servos feed damping (and on the eyes, gravity)
//              forward
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace vorbench::models {

// Bad input to the builder. The message names the file and the element and says what to fix.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModelBuildOptions {
  std::string urdf_path;
  // `package://NAME/REST` and relative mesh paths resolve to package_root/REST.
  std::string package_root;
  std::string out_dir;

  int eye_width_px = 320, eye_height_px = 240;
  double eye_fovy_deg = 50.0;
  int scene_width_px = 640, scene_height_px = 480;
  double physics_dt_s = 0.001;

  // The URDF's names of the six head joints. With auto_joint_names, a name the URDF lacks is
  // also tried as NAME_joint (the icub-models spelling: l_eye_pan_joint); finding one that way
  // marks the URDF as an icub-models one (ModelBuildResult::conventions).
  std::vector<std::string> neck_joints = {"neck_pitch", "neck_roll", "neck_yaw"};
  std::vector<std::string> eye_joints = {"eyes_tilt", "l_eye_pan", "r_eye_pan"};
  bool auto_joint_names = true;
  // Eye cameras. camera_source "link": a camera in each of these links, looking along the link's
  // +z with y down (the iKin eye frame), eye_fovy_deg and eye_width_px x eye_height_px.
  // "sensor": the Gazebo <sensor type="camera"> on the link each eye pan joint moves (or a link
  // below it), with the sensor's <pose>, <horizontal_fov> and <image> size (a Gazebo camera looks
  // along its +x with z up). "auto": the links when the URDF has them, the sensors otherwise.
  std::string camera_source = "auto";
  std::string left_camera_link = "l_eye_camera_frame";
  std::string right_camera_link = "r_eye_camera_frame";
  // The IMU site sits at the <pose> of the Gazebo <sensor type="imu"> on imu_link (imu_sensor by
  // name; empty: the first one there), at imu_link's origin when there is none. Its axes are the
  // neck's (x pitch, y roll, z yaw): a gyro's mounting only rotates what it reads.
  std::string imu_link = "head";
  std::string imu_sensor;
  // The servos' feedforward (the simulation reads the MJCF numeric servo_feedforward): the neck
  // and eye servos add the joint's damping torque at the commanded velocity, the eye servos also
  // the gravity and Coriolis torques on their joints, as the integral action of the robot's PIDs
  // would. Without it a damping d leaves a velocity servo kv at kv / (kv + d) of the commanded
  // speed, and the eyes' weight slows the tilt. "auto": on for icub-models URDFs (every joint
  // damping 2 N m s/rad, a Gazebo setting that Gazebo's own PIDs override; the eyes 2.5 cm off
  // the tilt axis), off otherwise; "on", "off".
  std::string servo_feedforward = "auto";

  // Servos. Armature is the motor's reflected inertia (rotor inertia x gear ratio^2); the eye
  // velocity servo's time constant is about armature / kv (2.5 ms). Explicit integration of the
  // velocity gains needs kv * dt / armature < 2: 0.4 at 1 ms.
  double neck_kp_nm_per_rad = 150.0;
  double neck_kv_nm_s_per_rad = 2.5;
  double neck_armature_kg_m2 = 0.005;
  double eye_kv_nm_s_per_rad = 0.4;
  double eye_armature_kg_m2 = 0.001;

  // Scene: the iCub root frame sits this high above the floor; the target plane stands
  // target_distance_m in front of the eyes (along the optical axis at the zero pose).
  double root_height_m = 0.6;
  double target_distance_m = 1.0;
  double target_width_m = 3.0, target_height_m = 2.0;
  std::uint64_t texture_seed = 1;
  // The texture's kind (models/noise_texture.h: noise, coarse, faint, uniform), on the front
  // plane and the surround alike.
  std::string texture_kind = "noise";
  // false: the surround planes are a flat grey, so that only the front plane carries texture
  // (to measure where the eye's view leaves it: `vorbench flowcheck --coverage`).
  bool textured_surround = true;
  int texture_width_px = 1200, texture_height_px = 800;
};

struct ModelBuildResult {
  std::string mjcf_path;
  std::vector<std::string> files_written;
  std::string conventions;  // "icub-models" (joint names found as NAME_joint) or "vorbench"
  // What the build took from the URDF, one line each (joints, cameras, IMU, dropped links).
  std::vector<std::string> report;
};

// Parses options.urdf_path, loads and converts its meshes into out_dir/meshes (binary STL), writes
// the target texture into out_dir/textures and the MJCF to out_dir/<robot name>.xml.
// Throws ModelError on bad input.
ModelBuildResult build_mjcf(const ModelBuildOptions& options);

// The project's iCub head: writes the generated meshes into out_dir/generated/meshes and builds
// models/icub_head.urdf (from `source_dir`) against them. Fields of `options` left empty
// (urdf_path, package_root) get these defaults.
ModelBuildResult build_icub_head_model(const std::string& source_dir, ModelBuildOptions options);

}  // namespace vorbench::models
