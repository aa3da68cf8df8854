// The control board's streams as YARP's controlBoard_nws_yarp sends them: state:o, a Vector of
// the joint positions (deg), and stateExt:o, a jointData of eleven per-joint lists each followed
// by its validity ([ok] / [fail]): joint positions, velocities, accelerations, motor positions,
// velocities, accelerations, torques, PWM duty cycles, currents, then control modes and
// interaction modes as plain integers (a vocab's value). One reader for the yarp backend (live)
// and the tests over captures of the real YARP (tests/robot/golden/).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "robot/bottle.h"
#include "robot/icub_head.h"

namespace vorbench::robot {

// state:o's six positions, or nullopt when the message is not six numbers (or more).
std::optional<std::array<double, kHeadAxes>> parse_state(const List& message);

struct StateExt {
  std::array<double, kHeadAxes> position_deg{};
  std::array<double, kHeadAxes> velocity_deg_s{};
  bool velocity_valid = false;
  std::array<std::int32_t, kHeadAxes> control_modes{};  // 0 when absent
};

// stateExt:o's positions, velocities (and their validity) and control modes; nullopt when the
// message does not start with (positions) valid (velocities) valid.
std::optional<StateExt> parse_state_ext(const List& message);

}  // namespace vorbench::robot
