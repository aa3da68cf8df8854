#include "sim/sim_backend.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "sim/offscreen_renderer.h"

#ifndef VORBENCH_DEFAULT_MJCF
#define VORBENCH_DEFAULT_MJCF ""
#endif

namespace vorbench::sim {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// Geom groups written by the model builder: 1 head and neck, 2 eyes, 3 scene.
constexpr unsigned kEyeCameraGroups = 1u << 3;  // the eyes see the scene, not their own head
constexpr unsigned kSceneCameraGroups = (1u << 1) | (1u << 2) | (1u << 3);

// Joints in HeadState order; the sign maps MuJoCo (iCub) angles onto HeadState's.
struct NeckJoint {
  const char* name;
  double sign;
};
constexpr NeckJoint kNeckJoints[3] = {{"neck_pitch", 1.0}, {"neck_roll", 1.0}, {"neck_yaw", -1.0}};

int require_id(const mjModel* m, int type, const std::string& name, const std::string& path,
               const char* what) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    throw SimError("sim: " + path + ": " + what + " '" + name +
                   "' not found (rebuild the model with `vorbench model build`)");
  }
  return id;
}

}  // namespace

std::string default_sim_model_path() { return VORBENCH_DEFAULT_MJCF; }

struct SimBackend::Impl {
  SimBackendOptions o;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  std::optional<detail::OffscreenRenderer> renderer;

  int neck_qpos[3]{}, neck_dof[3]{}, neck_pos_act[3]{}, neck_vel_act[3]{};
  int tilt_qpos = 0, tilt_dof = 0, tilt_act = 0;
  int pan_qpos[2]{}, pan_dof[2]{}, pan_act[2]{};  // left, right
  int gyro_adr = 0;
  int camera_ids[3]{};                // left eye, right eye, scene
  double neck_lo[3]{}, neck_hi[3]{};  // MuJoCo joint ranges, rad
  int neck_joint[3]{};                // joint ids

  // The visual surround (the builder's mocap body "surround": the textured target box) turns
  // about the driven neck joint's axis by surround_ratio x that joint's excursion from its start.
  int surround_mocap = -1;
  double surround_ratio = 0.0;
  double surround_axis[3]{}, surround_anchor[3]{};  // world, at the start pose
  double surround_q0_rad = 0.0;
  // The servos add the joint damping torque at the commanded velocity, the eye servos also the
  // gravity and Coriolis torques (the model's numeric servo_feedforward; models/mjcf_builder.h).
  bool servo_feedforward = false;

  HeadMotion motion;
  bool started = false;
  bool stopped = false;
  double hold_neck_rad[3]{};  // MuJoCo neck angles held after stop()
  long long steps = 0;
  EyeVelocityCommand command;
  double vergence_target_rad = 0.0;

  double t() const { return static_cast<double>(steps) * m->opt.timestep; }

  void apply_controls() {
    const double h = m->opt.timestep;
    // Neck: the plane's joint follows the motion, the others hold zero.
    const int driven = driven_neck();
    const double time = t();
    for (int i = 0; i < 3; ++i) {
      double q = 0.0, qd = 0.0, qdd = 0.0;
      if (stopped) {
        q = hold_neck_rad[i];
      } else if (i == driven) {
        q = kNeckJoints[i].sign * motion.position_deg(time) * kRadPerDeg;
        qd = kNeckJoints[i].sign * motion.velocity_deg_s(time) * kRadPerDeg;
        qdd = kNeckJoints[i].sign * motion.acceleration_deg_s2(time) * kRadPerDeg;
      }
      const double vmax = o.neck_velocity_max_deg_s * kRadPerDeg;
      if (q <= neck_lo[i] || q >= neck_hi[i]) qd = qdd = 0.0;  // the target rests on a limit
      q = std::clamp(q, neck_lo[i], neck_hi[i]);
      if (std::fabs(qd) > vmax) qdd = 0.0;
      qd = std::clamp(qd, -vmax, vmax);
      d->ctrl[neck_pos_act[i]] = q;
      d->ctrl[neck_vel_act[i]] = qd;
      double feedforward = 0.0;
      if (o.neck_feedforward) {
        const int dof = neck_dof[i];
        feedforward = d->qM[m->dof_Madr[dof]] * qdd + d->qfrc_bias[dof];
        const int act = neck_pos_act[i];
        if (servo_feedforward) feedforward += m->dof_damping[dof] * qd;
        feedforward = std::clamp(feedforward, m->actuator_forcerange[2 * act],
                                 m->actuator_forcerange[2 * act + 1]);
      }
      d->qfrc_applied[neck_dof[i]] = feedforward;
    }
    // Eyes: velocity servos; commands clipped to the speed cap and so that the next step stays
    // inside the software joint limits.
    const double vmax = o.eye_velocity_max_deg_s * kRadPerDeg;
    const double l = d->qpos[pan_qpos[0]], r = d->qpos[pan_qpos[1]];
    const double version = 0.5 * (l + r), vergence = l - r;
    const double tilt = d->qpos[tilt_qpos];
    // Near a limit the speed is capped in proportion to the distance left, so the joint glides
    // onto the limit; the gain stays below 1 / (4 x servo time constant) so it does not overshoot.
    auto limited = [&](double cmd_deg_s, double pos, double lo_deg, double hi_deg) {
      const double v = std::clamp(cmd_deg_s * kRadPerDeg, -vmax, vmax);
      const double k = std::min(o.eye_limit_approach_gain_per_s, 1.0 / h);
      return std::clamp(v, std::min(0.0, k * (lo_deg * kRadPerDeg - pos)),
                        std::max(0.0, k * (hi_deg * kRadPerDeg - pos)));
    };
    const double version_v =
        limited(command.version_deg_s, version, o.eyes_version_min_deg, o.eyes_version_max_deg);
    const double tilt_v =
        limited(command.tilt_deg_s, tilt, o.eyes_tilt_min_deg, o.eyes_tilt_max_deg);
    const double vergence_v = o.vergence_hold_gain_per_s * (vergence_target_rad - vergence);
    d->ctrl[tilt_act] = tilt_v;
    d->ctrl[pan_act[0]] = version_v + 0.5 * vergence_v;
    d->ctrl[pan_act[1]] = version_v - 0.5 * vergence_v;
    if (servo_feedforward) {
      const int dofs[3] = {tilt_dof, pan_dof[0], pan_dof[1]};
      const int acts[3] = {tilt_act, pan_act[0], pan_act[1]};
      for (int i = 0; i < 3; ++i) {
        const double torque = m->dof_damping[dofs[i]] * d->ctrl[acts[i]] + d->qfrc_bias[dofs[i]];
        d->qfrc_applied[dofs[i]] = std::clamp(torque, m->actuator_forcerange[2 * acts[i]],
                                              m->actuator_forcerange[2 * acts[i] + 1]);
      }
    }
  }

  // One physics step. Invariant between steps: position and velocity stages (mj_step1) are
  // computed for the current state, so sensors, camera poses and controls all see it.
  void physics_step() {
    apply_controls();
    mj_step2(m, d);
    place_surround();  // before the position stage, so cameras see the surround of this state
    mj_step1(m, d);
    ++steps;
  }

  int driven_neck() const { return motion.plane == Plane::kHorizontal ? 2 : 0; }

  // Rotation about the axis through the anchor: orientation R, position anchor - R anchor (the
  // body's frame is the world's in the built model).
  void place_surround() {
    if (surround_mocap < 0 || surround_ratio == 0.0) return;
    const double angle = surround_ratio * (d->qpos[neck_qpos[driven_neck()]] - surround_q0_rad);
    mjtNum* quat = d->mocap_quat + 4 * surround_mocap;
    mjtNum* pos = d->mocap_pos + 3 * surround_mocap;
    mju_axisAngle2Quat(quat, surround_axis, angle);
    mjtNum rotated[3];
    mju_rotVecQuat(rotated, surround_anchor, quat);
    for (int i = 0; i < 3; ++i) pos[i] = surround_anchor[i] - rotated[i];
  }

  HeadState read_state() const {
    HeadState s;
    s.t_s = t();
    for (int i = 0; i < 3; ++i) {
      s.neck_deg[i] = kNeckJoints[i].sign * d->qpos[neck_qpos[i]] * kDegPerRad;
      s.neck_vel_deg_s[i] = kNeckJoints[i].sign * d->qvel[neck_dof[i]] * kDegPerRad;
    }
    const double l = d->qpos[pan_qpos[0]], r = d->qpos[pan_qpos[1]];
    const double lv = d->qvel[pan_dof[0]], rv = d->qvel[pan_dof[1]];
    s.eyes_deg[0] = d->qpos[tilt_qpos] * kDegPerRad;
    s.eyes_deg[1] = 0.5 * (l + r) * kDegPerRad;
    s.eyes_deg[2] = (l - r) * kDegPerRad;
    s.eyes_vel_deg_s[0] = d->qvel[tilt_dof] * kDegPerRad;
    s.eyes_vel_deg_s[1] = 0.5 * (lv + rv) * kDegPerRad;
    s.eyes_vel_deg_s[2] = (lv - rv) * kDegPerRad;
    const mjtNum* g = d->sensordata + gyro_adr;
    s.gyro_deg_s[0] = g[0] * kDegPerRad;
    s.gyro_deg_s[1] = g[1] * kDegPerRad;
    s.gyro_deg_s[2] = kNeckJoints[2].sign * g[2] * kDegPerRad;
    return s;
  }
};

SimBackend::SimBackend(const SimBackendOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.o = options;
  if (s.o.model_path.empty()) s.o.model_path = default_sim_model_path();
  const std::string& path = s.o.model_path;
  if (!(s.o.physics_dt_s > 0 && s.o.physics_dt_s <= 0.004)) {
    throw SimError("sim: physics_dt_s " + std::to_string(s.o.physics_dt_s) +
                   " is outside (0, 0.004] s (the servos are integrated explicitly)");
  }
  if (!(s.o.fps > 0) || s.o.eye_width_px < 0 || s.o.eye_height_px < 0 || s.o.scene_width_px <= 0 ||
      s.o.scene_height_px <= 0 ||
      !(s.o.eye_fovy_deg == 0 || (s.o.eye_fovy_deg > 1 && s.o.eye_fovy_deg < 170))) {
    throw SimError(
        "sim: fps, scene image sizes must be positive, eye image sizes 0 (the model's) or "
        "positive, and eye_fovy_deg 0 (the model's) or within 1..170");
  }
  if (path.empty() || !std::filesystem::is_regular_file(path)) {
    throw SimError("sim: model file '" + path +
                   "' does not exist (build it with `vorbench model build --out DIR` and pass "
                   "DIR/vorbench_icub_head.xml)");
  }
  char error[1000] = "";
  s.m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (!s.m) throw SimError("sim: cannot load " + path + ": " + error);
  s.d = mj_makeData(s.m);
  // The model's eye resolution (a numeric of the model builder's), unless the options give one.
  auto model_size = [&](const char* name, int fallback) {
    const int id = mj_name2id(s.m, mjOBJ_NUMERIC, name);
    if (id < 0 || s.m->numeric_size[id] < 1) return fallback;
    return static_cast<int>(s.m->numeric_data[s.m->numeric_adr[id]]);
  };
  if (s.o.eye_width_px == 0) s.o.eye_width_px = model_size("eye_width_px", 320);
  if (s.o.eye_height_px == 0) s.o.eye_height_px = model_size("eye_height_px", 240);
  if (s.o.eye_width_px <= 0 || s.o.eye_height_px <= 0) {
    throw SimError("sim: " + path + ": the eye image size " + std::to_string(s.o.eye_width_px) +
                   "x" + std::to_string(s.o.eye_height_px) +
                   " is not positive (rebuild the model with `vorbench model build`)");
  }
  s.m->opt.timestep = s.o.physics_dt_s;

  for (int i = 0; i < 3; ++i) {
    const std::string name = kNeckJoints[i].name;
    const int j = require_id(s.m, mjOBJ_JOINT, name, path, "joint");
    s.neck_qpos[i] = s.m->jnt_qposadr[j];
    s.neck_dof[i] = s.m->jnt_dofadr[j];
    s.neck_joint[i] = j;
    s.neck_lo[i] = s.m->jnt_range[2 * j];
    s.neck_hi[i] = s.m->jnt_range[2 * j + 1];
    s.neck_pos_act[i] = require_id(s.m, mjOBJ_ACTUATOR, name + "_position", path, "actuator");
    s.neck_vel_act[i] = require_id(s.m, mjOBJ_ACTUATOR, name + "_velocity", path, "actuator");
  }
  const int tilt = require_id(s.m, mjOBJ_JOINT, "eyes_tilt", path, "joint");
  s.tilt_qpos = s.m->jnt_qposadr[tilt];
  s.tilt_dof = s.m->jnt_dofadr[tilt];
  s.tilt_act = require_id(s.m, mjOBJ_ACTUATOR, "eyes_tilt_velocity", path, "actuator");
  const char* pans[2] = {"l_eye_pan", "r_eye_pan"};
  for (int i = 0; i < 2; ++i) {
    const int j = require_id(s.m, mjOBJ_JOINT, pans[i], path, "joint");
    s.pan_qpos[i] = s.m->jnt_qposadr[j];
    s.pan_dof[i] = s.m->jnt_dofadr[j];
    s.pan_act[i] =
        require_id(s.m, mjOBJ_ACTUATOR, std::string(pans[i]) + "_velocity", path, "actuator");
  }
  if (const int body = mj_name2id(s.m, mjOBJ_BODY, "surround"); body >= 0)
    s.surround_mocap = s.m->body_mocapid[body];
  const int gyro = require_id(s.m, mjOBJ_SENSOR, "head_gyro", path, "sensor");
  s.gyro_adr = s.m->sensor_adr[gyro];
  const char* cams[3] = {"left_eye", "right_eye", "scene"};
  for (int i = 0; i < 3; ++i)
    s.camera_ids[i] = require_id(s.m, mjOBJ_CAMERA, cams[i], path, "camera");
  if (s.o.eye_fovy_deg > 0) {
    s.m->cam_fovy[s.camera_ids[0]] = s.o.eye_fovy_deg;
    s.m->cam_fovy[s.camera_ids[1]] = s.o.eye_fovy_deg;
  }
  s.o.eye_fovy_deg = s.m->cam_fovy[s.camera_ids[0]];
  s.servo_feedforward = model_size("servo_feedforward", 0) == 1;
  start(HeadMotion{});
  // Velocity servos are integrated explicitly: kv x dt must stay below twice the joint's inertia
  // (its diagonal of the joint-space inertia), or the joint oscillates without bound.
  for (int a = 0; a < s.m->nu; ++a) {
    const double kv = -s.m->actuator_biasprm[a * mjNBIAS + 2];
    if (!(kv > 0)) continue;
    const int dof = s.m->jnt_dofadr[s.m->actuator_trnid[2 * a]];
    const double inertia = s.d->qM[s.m->dof_Madr[dof]];
    if (kv * s.m->opt.timestep >= 2.0 * inertia) {
      throw SimError("sim: " + path + ": actuator " + mj_id2name(s.m, mjOBJ_ACTUATOR, a) +
                     " has kv " + std::to_string(kv) + " N m s/rad, unstable at a " +
                     std::to_string(s.m->opt.timestep * 1e3) + " ms step on a joint inertia of " +
                     std::to_string(inertia) +
                     " kg m^2. Fix: a smaller physics_dt_s, or rebuild the model with more "
                     "armature or a smaller servo gain");
    }
  }
}

SimBackend::~SimBackend() {
  impl_->renderer.reset();
  mj_deleteData(impl_->d);
  mj_deleteModel(impl_->m);
}

HeadState SimBackend::start(const HeadMotion& motion) {
  Impl& s = *impl_;
  s.motion = motion;
  s.stopped = false;
  s.steps = 0;
  s.command = {};
  s.vergence_target_rad = s.o.vergence_deg * kRadPerDeg;
  mj_resetData(s.m, s.d);
  const int driven = s.driven_neck();
  s.d->qpos[s.neck_qpos[driven]] =
      std::clamp(kNeckJoints[driven].sign * motion.position_deg(0.0) * kRadPerDeg,
                 s.neck_lo[driven], s.neck_hi[driven]);
  s.d->qvel[s.neck_dof[driven]] =
      kNeckJoints[driven].sign * motion.velocity_deg_s(0.0) * kRadPerDeg;
  // Gaze straight ahead: the eyes start counter-rotated against the head's starting angle, so
  // that counter-rotating through the whole motion stays inside the eyes' range.
  const double eye_start_rad = -motion.position_deg(0.0) * kRadPerDeg;
  const double version_rad = motion.plane == Plane::kHorizontal ? eye_start_rad : 0.0;
  if (motion.plane == Plane::kVertical) s.d->qpos[s.tilt_qpos] = eye_start_rad;
  s.d->qpos[s.pan_qpos[0]] = version_rad + 0.5 * s.vergence_target_rad;
  s.d->qpos[s.pan_qpos[1]] = version_rad - 0.5 * s.vergence_target_rad;
  mj_forward(s.m, s.d);
  // The surround starts where the model put it and turns about the driven joint as it is now.
  const int j = s.neck_joint[driven];
  for (int i = 0; i < 3; ++i) {
    s.surround_axis[i] = s.d->xaxis[3 * j + i];
    s.surround_anchor[i] = s.d->xanchor[3 * j + i];
  }
  s.surround_q0_rad = s.d->qpos[s.neck_qpos[driven]];
  s.started = true;
  return s.read_state();
}

bool SimBackend::set_surround_velocity_ratio(double velocity_ratio) {
  Impl& s = *impl_;
  if (!std::isfinite(velocity_ratio))
    throw std::invalid_argument("sim: surround velocity ratio must be finite");
  if (velocity_ratio != 0.0 && s.surround_mocap < 0) {
    throw SimError("sim: " + s.o.model_path +
                   " has no mocap body 'surround', so its target cannot move with the head "
                   "(loop.visual_gain != 1). Fix: rebuild the model with `vorbench model build`");
  }
  s.surround_ratio = velocity_ratio;
  return true;
}

HeadState SimBackend::step(const EyeVelocityCommand& command, double dt_s) {
  Impl& s = *impl_;
  const double h = s.m->opt.timestep;
  const double n_real = dt_s / h;
  const long long n = std::llround(n_real);
  if (n < 0 || std::fabs(n_real - static_cast<double>(n)) > 1e-6) {
    throw std::invalid_argument("sim: step of " + std::to_string(dt_s) +
                                " s is not a whole number of physics steps of " +
                                std::to_string(h) + " s");
  }
  s.command = s.stopped ? EyeVelocityCommand{} : command;
  for (long long i = 0; i < n; ++i) s.physics_step();
  return s.read_state();
}

void SimBackend::stop() {
  Impl& s = *impl_;
  s.command = {};
  if (!s.stopped) {
    for (int i = 0; i < 3; ++i) s.hold_neck_rad[i] = s.d->qpos[s.neck_qpos[i]];
  }
  s.stopped = true;
}

void SimBackend::set_joints_deg(const std::array<double, 6>& j) {
  Impl& s = *impl_;
  const double l = (j[4] + 0.5 * j[5]) * kRadPerDeg, r = (j[4] - 0.5 * j[5]) * kRadPerDeg;
  struct Target {
    const char* name;
    int qpos;
    double value;
  };
  const Target targets[] = {{"neck_pitch", s.neck_qpos[0], kNeckJoints[0].sign * j[0] * kRadPerDeg},
                            {"neck_roll", s.neck_qpos[1], kNeckJoints[1].sign * j[1] * kRadPerDeg},
                            {"neck_yaw", s.neck_qpos[2], kNeckJoints[2].sign * j[2] * kRadPerDeg},
                            {"eyes_tilt", s.tilt_qpos, j[3] * kRadPerDeg},
                            {"l_eye_pan", s.pan_qpos[0], l},
                            {"r_eye_pan", s.pan_qpos[1], r}};
  for (const auto& t : targets) {
    const int jid = mj_name2id(s.m, mjOBJ_JOINT, t.name);
    const double lo = s.m->jnt_range[2 * jid], hi = s.m->jnt_range[2 * jid + 1];
    if (t.value < lo - 1e-12 || t.value > hi + 1e-12) {
      throw std::invalid_argument("sim: joint " + std::string(t.name) + " at " +
                                  std::to_string(t.value * kDegPerRad) + " deg is outside " +
                                  std::to_string(lo * kDegPerRad) + " .. " +
                                  std::to_string(hi * kDegPerRad) + " deg (MuJoCo sign)");
    }
  }
  mj_resetData(s.m, s.d);
  for (const auto& t : targets) s.d->qpos[t.qpos] = t.value;
  s.steps = 0;
  s.vergence_target_rad = j[5] * kRadPerDeg;
  s.motion = HeadMotion{};
  s.stopped = true;  // hold this pose if stepped
  for (int i = 0; i < 3; ++i) s.hold_neck_rad[i] = s.d->qpos[s.neck_qpos[i]];
  mj_forward(s.m, s.d);
}

HeadState SimBackend::state() const { return impl_->read_state(); }

bool SimBackend::capture(Camera camera, CameraFrame* frame) {
  Impl& s = *impl_;
  const bool scene = camera == Camera::kScene;
  const int w = scene ? s.o.scene_width_px : s.o.eye_width_px;
  const int h = scene ? s.o.scene_height_px : s.o.eye_height_px;
  if (!s.renderer) {
    s.renderer.emplace(s.m, std::max(s.o.eye_width_px, s.o.scene_width_px),
                       std::max(s.o.eye_height_px, s.o.scene_height_px));
  }
  const int cam = s.camera_ids[static_cast<int>(camera)];
  s.renderer->render(s.m, s.d, cam, w, h, scene ? kSceneCameraGroups : kEyeCameraGroups,
                     &frame->rgb);
  frame->t_s = s.t();
  frame->width = w;
  frame->height = h;
  // MuJoCo's fovy is vertical, pixels square, the principal point at the image centre
  // (pixel centres at integer coordinates).
  frame->fy_px = 0.5 * h / std::tan(0.5 * s.m->cam_fovy[cam] * kRadPerDeg);
  frame->fx_px = frame->fy_px;
  frame->cx_px = 0.5 * (w - 1);
  frame->cy_px = 0.5 * (h - 1);
  return true;
}

CameraGroundTruth SimBackend::camera_ground_truth(Camera camera) const {
  const Impl& s = *impl_;
  const int cam = s.camera_ids[static_cast<int>(camera)];
  CameraGroundTruth g;
  const mjtNum* p = s.d->cam_xpos + 3 * cam;
  const mjtNum* r = s.d->cam_xmat + 9 * cam;  // columns: MuJoCo camera x right, y up, z back
  for (int i = 0; i < 3; ++i) {
    g.position_m[i] = p[i];
    g.rotation_world_from_camera[3 * i + 0] = r[3 * i + 0];
    g.rotation_world_from_camera[3 * i + 1] = -r[3 * i + 1];
    g.rotation_world_from_camera[3 * i + 2] = -r[3 * i + 2];
  }
  mjtNum velocity[6];
  mj_objectVelocity(s.m, s.d, mjOBJ_CAMERA, cam, velocity, 0);
  for (int i = 0; i < 3; ++i) {
    g.angular_velocity_world_rad_s[i] = velocity[i];
    g.linear_velocity_world_m_s[i] = velocity[3 + i];
  }
  for (int c = 0; c < 3; ++c) {
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += g.rotation_world_from_camera[3 * i + c] * velocity[i];
    g.angular_velocity_camera_rad_s[c] = sum;
  }
  return g;
}

double SimBackend::time_s() const { return impl_->t(); }
double SimBackend::physics_dt_s() const { return impl_->m->opt.timestep; }
int SimBackend::steps_per_frame() const {
  return std::max(1, static_cast<int>(std::lround(1.0 / (impl_->o.fps * physics_dt_s()))));
}
double SimBackend::frame_period_s() const { return steps_per_frame() * physics_dt_s(); }
const SimBackendOptions& SimBackend::options() const { return impl_->o; }

std::unique_ptr<HeadBackend> make_sim_backend(const SimBackendOptions& options) {
  return std::make_unique<SimBackend>(options);
}

namespace {

double number_option(const std::map<std::string, std::string>& options, const std::string& key,
                     double fallback) {
  const auto it = options.find(key);
  if (it == options.end()) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used == it->second.size()) return v;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("backend option " + key + "=\"" + it->second + "\" is not a number");
}

}  // namespace

std::unique_ptr<HeadBackend> make_sim_backend(const std::map<std::string, std::string>& o) {
  SimBackendOptions options;
  if (auto it = o.find("sim_model"); it != o.end()) options.model_path = it->second;
  options.physics_dt_s = number_option(o, "sim_physics_dt_ms", 1.0) * 1e-3;
  options.fps = number_option(o, "sim_fps", options.fps);
  options.eye_fovy_deg = number_option(o, "sim_fovy_deg", options.eye_fovy_deg);
  options.eye_width_px = static_cast<int>(number_option(o, "sim_eye_width", options.eye_width_px));
  options.eye_height_px =
      static_cast<int>(number_option(o, "sim_eye_height", options.eye_height_px));
  return make_sim_backend(options);
}

}  // namespace vorbench::sim
