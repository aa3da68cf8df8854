// Registers the `yarp` head backend (robot/yarp_backend.h) with the backend registry, so that
// `vorbench run --backend yarp [--yarp-server HOST:PORT] [--robot /icub]` drives a YARP head.
// Options read: yarp_server, robot, cameras ("true": read <robot>/cam/left|right), record_dir
// (record the session in yarpdatadumper's layout there; `vorbench run` sets <out>/yarp_session),
// velocity_source (auto | encoders | stateext | gyro, robot/yarp_backend.h VelocitySource),
// robot_profile (a robots/*.yaml file: prefix, limits, IMU axes, cameras, safety).
#include "apps/robot_profile_options.h"
#include "experiment/backend_registry.h"
#include "robot/yarp_backend.h"

namespace vorbench::app {
namespace {

const vorbench::experiment::BackendRegistration kYarpBackend{
    "yarp", [](const vorbench::experiment::BackendOptions& o) {
      vorbench::robot::YarpBackendOptions y;
      // The profile first: an explicit --robot prefix overrides the profile's.
      if (auto it = o.find("robot_profile"); it != o.end()) {
        apply_robot_profile(vorbench::experiment::load_robot_profile(it->second), &y);
      }
      if (auto it = o.find("yarp_server"); it != o.end()) y.server = it->second;
      if (auto it = o.find("robot"); it != o.end() && !it->second.empty()) {
        y.robot_prefix = it->second;
      }
      if (auto it = o.find("cameras"); it != o.end()) y.cameras = it->second == "true";
      if (auto it = o.find("record_dir"); it != o.end()) y.record_dir = it->second;
      if (auto it = o.find("velocity_source"); it != o.end()) {
        y.velocity_source = vorbench::robot::parse_velocity_source(it->second);
      }
      return vorbench::robot::make_yarp_backend(y);
    }};

}  // namespace
}  // namespace vorbench::app
