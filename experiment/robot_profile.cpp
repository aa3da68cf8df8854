#include "experiment/robot_profile.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "common/number_format.h"
#include "experiment/scenario.h"

namespace vorbench::experiment {
namespace {

struct ProfileReader {
  std::string file;

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& message) const {
    throw ScenarioError(file, at.Mark().line + 1, key, message);
  }

  void only_keys(const YAML::Node& map, const std::string& prefix,
                 const std::vector<std::string>& keys) const {
    if (!map.IsMap()) fail(map, prefix, "must be a block of keys. Fix: see robots/icub.yaml");
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string k = it->first.IsScalar() ? it->first.Scalar() : "?";
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) {
        std::string list;
        for (const auto& a : keys) list += (list.empty() ? "" : ", ") + a;
        fail(it->first, prefix + k, "unknown key. Fix: the keys here are " + list);
      }
    }
  }

  YAML::Node need(const YAML::Node& map, const std::string& prefix, const std::string& key) const {
    const YAML::Node v = map[key];
    if (!v || v.IsNull()) fail(map, prefix + key, "missing. Fix: add `" + key + ": VALUE`");
    return v;
  }

  double number(const YAML::Node& v, const std::string& key, double min, double max,
                const std::string& unit) const {
    double x = 0.0;
    bool is_number = v.IsScalar() && v.Tag() != "!";
    if (is_number) {
      try {
        x = v.as<double>();
      } catch (const YAML::Exception&) {
        is_number = false;
      }
    }
    if (!is_number || !std::isfinite(x) || x < min || x > max) {
      fail(v, key,
           "invalid value '" + (v.IsScalar() ? v.Scalar() : std::string("(not a number)")) +
               "'. Fix: a number in [" + format_number(min) + ", " + format_number(max) + "]" +
               unit);
    }
    return x;
  }

  double number_at(const YAML::Node& map, const std::string& prefix, const std::string& key,
                   double min, double max, const std::string& unit) const {
    return number(need(map, prefix, key), prefix + key, min, max, unit);
  }
};

}  // namespace

RobotProfile load_robot_profile(const std::string& file) {
  if (!std::filesystem::is_regular_file(file)) {
    throw ScenarioError(file, 0, "--robot-profile",
                        "no such file. Fix: give a robot profile such as robots/icub.yaml");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file, e.mark.line + 1, "(yaml)",
                        e.msg + ". Fix: correct the YAML syntax at that line");
  }
  ProfileReader r{file};
  RobotProfile p;
  p.file = file;
  r.only_keys(root, "",
              {"name", "prefix", "control_period_ms", "joints", "imu", "cameras", "safety"});
  p.name = r.need(root, "", "name").Scalar();
  p.prefix = r.need(root, "", "prefix").Scalar();
  if (p.prefix.empty() || p.prefix[0] != '/' || p.prefix.find(' ') != std::string::npos) {
    r.fail(root["prefix"], "prefix",
           "'" + p.prefix + "' is not a port prefix. Fix: a name starting with '/', e.g. /icub");
  }
  p.control_period_ms = r.number_at(root, "", "control_period_ms", 1, 100, " ms");

  const YAML::Node joints = r.need(root, "", "joints");
  if (!joints.IsSequence() || joints.size() != 6) {
    r.fail(joints, "joints",
           "must list the head's 6 joints. Fix: one entry per joint, as in robots/icub.yaml");
  }
  std::array<bool, 6> seen{};
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const YAML::Node j = joints[i];
    const std::string prefix = "joints[" + std::to_string(i) + "].";
    r.only_keys(j, prefix, {"name", "index", "limits_deg", "velocity_limit_deg_s"});
    const int index = static_cast<int>(r.number_at(j, prefix, "index", 0, 5, " (board order)"));
    const std::string name = r.need(j, prefix, "name").Scalar();
    if (name != kProfileJointNames[index]) {
      r.fail(j["name"], prefix + "name",
             "joint " + std::to_string(index) + " of the head board is " +
                 kProfileJointNames[index] + ", not '" + name +
                 "'. Fix: name it so, or correct its index");
    }
    if (seen[index]) {
      r.fail(j["index"], prefix + "index",
             "joint " + std::to_string(index) + " is listed twice. Fix: list each once");
    }
    seen[index] = true;
    const YAML::Node lim = r.need(j, prefix, "limits_deg");
    if (!lim.IsSequence() || lim.size() != 2) {
      r.fail(lim, prefix + "limits_deg", "must be [MIN, MAX] in deg. Fix: e.g. [-45, 45]");
    }
    ProfileJoint& pj = p.joints[index];
    pj.name = name;
    pj.min_deg = r.number(lim[0], prefix + "limits_deg", -180, 180, " deg");
    pj.max_deg = r.number(lim[1], prefix + "limits_deg", -180, 180, " deg");
    if (!(pj.min_deg < pj.max_deg)) {
      r.fail(lim, prefix + "limits_deg",
             "MIN must be below MAX. Fix: write [MIN, MAX] with MIN < MAX");
    }
    pj.velocity_limit_deg_s = r.number_at(j, prefix, "velocity_limit_deg_s", 1, 10000, " deg/s");
  }

  const YAML::Node imu = r.need(root, "", "imu");
  r.only_keys(imu, "imu.", {"gyro_axis", "gyro_sign"});
  const YAML::Node axes = r.need(imu, "imu.", "gyro_axis");
  const YAML::Node signs = r.need(imu, "imu.", "gyro_sign");
  r.only_keys(axes, "imu.gyro_axis.", {"neck_pitch", "neck_roll", "neck_yaw"});
  r.only_keys(signs, "imu.gyro_sign.", {"neck_pitch", "neck_roll", "neck_yaw"});
  std::array<bool, 3> axis_used{};
  for (int i = 0; i < 3; ++i) {
    const std::string joint = kProfileJointNames[i];
    p.gyro_axis[i] =
        static_cast<int>(r.number_at(axes, "imu.gyro_axis.", joint, 0, 2, " (0 x, 1 y, 2 z)"));
    if (axis_used[p.gyro_axis[i]]) {
      r.fail(axes[joint], "imu.gyro_axis." + joint,
             "gyro axis " + std::to_string(p.gyro_axis[i]) +
                 " is given to two joints. Fix: each neck joint its own axis");
    }
    axis_used[p.gyro_axis[i]] = true;
    p.gyro_sign[i] = r.number_at(signs, "imu.gyro_sign.", joint, -1, 1, "");
    if (p.gyro_sign[i] != 1 && p.gyro_sign[i] != -1) {
      r.fail(signs[joint], "imu.gyro_sign." + joint, "must be 1 or -1. Fix: write 1 or -1");
    }
  }

  const YAML::Node cams = r.need(root, "", "cameras");
  r.only_keys(cams, "cameras.", {"width_px", "height_px", "fov_y_deg"});
  p.camera_width_px = static_cast<int>(r.number_at(cams, "cameras.", "width_px", 16, 8192, " px"));
  p.camera_height_px =
      static_cast<int>(r.number_at(cams, "cameras.", "height_px", 16, 8192, " px"));
  p.camera_fov_y_deg = r.number_at(cams, "cameras.", "fov_y_deg", 1, 170, " deg");

  const YAML::Node safety = r.need(root, "", "safety");
  r.only_keys(safety, "safety.",
              {"neck_peak_velocity_deg_s", "joint_limit_margin_deg", "watchdog_timeout_ms"});
  p.neck_peak_velocity_deg_s =
      r.number_at(safety, "safety.", "neck_peak_velocity_deg_s", 1, 400, " deg/s");
  p.joint_limit_margin_deg =
      r.number_at(safety, "safety.", "joint_limit_margin_deg", 0, 10, " deg");
  p.watchdog_timeout_ms = r.number_at(safety, "safety.", "watchdog_timeout_ms", 10, 1000, " ms");
  return p;
}

void check_motion_against_profile(const RobotProfile& p, const HeadMotion& motion,
                                  const std::string& scenario) {
  const int j = motion.plane == Plane::kHorizontal ? 2 : 0;  // neck yaw / neck pitch
  const ProfileJoint& joint = p.joints[j];
  const double peak = motion.peak_abs_velocity_deg_s();
  const double cap = std::min(p.neck_peak_velocity_deg_s, joint.velocity_limit_deg_s);
  const std::string where = " (robot profile " + p.file + ", ";
  if (peak > cap) {
    throw std::invalid_argument(
        "scenario " + scenario + " asks " + joint.name + " for a peak velocity of " +
        format_number(peak) + " deg/s, above the robot's " + format_number(cap) + " deg/s" + where +
        (cap == p.neck_peak_velocity_deg_s
             ? std::string("safety.neck_peak_velocity_deg_s")
             : "joints[" + std::to_string(j) + "].velocity_limit_deg_s") +
        "). Fix: a lower peak velocity, --peak-scale below " + format_number(cap / peak, 3) +
        ", or another robot profile");
  }
  const PositionExtent e = motion.position_extent_deg(motion.span_s());
  const double lo = joint.min_deg + p.joint_limit_margin_deg;
  const double hi = joint.max_deg - p.joint_limit_margin_deg;
  if (e.min_deg < lo || e.max_deg > hi) {
    throw std::invalid_argument(
        "scenario " + scenario + " swings " + joint.name + " over " + format_number(e.min_deg) +
        ".." + format_number(e.max_deg) + " deg, outside " + format_number(lo) + ".." +
        format_number(hi) + " deg" + where + "joints[" + std::to_string(j) +
        "].limits_deg less safety.joint_limit_margin_deg). Fix: a smaller amplitude (lower "
        "velocity or higher frequency), or --peak-scale");
  }
}

}  // namespace vorbench::experiment
