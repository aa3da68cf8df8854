#include "robot/state_message.h"

#include <cmath>

namespace vorbench::robot {
namespace {

bool joints_of(const Value& v, std::array<double, kHeadAxes>* out) {
  if (!v.is_list() || v.list.size() < static_cast<std::size_t>(kHeadAxes)) return false;
  for (int j = 0; j < kHeadAxes; ++j) {
    if (!v.list[j].is_number()) return false;
    (*out)[j] = v.list[j].as_double("joint value");
    if (!std::isfinite((*out)[j])) return false;
  }
  return true;
}

}  // namespace

std::optional<std::array<double, kHeadAxes>> parse_state(const List& message) {
  if (message.size() < static_cast<std::size_t>(kHeadAxes)) return std::nullopt;
  std::array<double, kHeadAxes> q{};
  for (int j = 0; j < kHeadAxes; ++j) {
    if (!message[j].is_number()) return std::nullopt;
    q[j] = message[j].as_double("encoder");
    if (!std::isfinite(q[j])) return std::nullopt;
  }
  return q;
}

std::optional<StateExt> parse_state_ext(const List& message) {
  StateExt s;
  if (message.size() < 4 || !joints_of(message[0], &s.position_deg) ||
      !joints_of(message[2], &s.velocity_deg_s)) {
    return std::nullopt;
  }
  s.velocity_valid = message[3].is_vocab("ok");
  // Control modes: the tenth list (item 18), integers, or vocabs from older senders.
  if (message.size() > 18 && message[18].is_list() &&
      message[18].list.size() >= static_cast<std::size_t>(kHeadAxes)) {
    for (int j = 0; j < kHeadAxes; ++j) {
      const Value& m = message[18].list[j];
      if (m.is_int() || m.type == ValueType::kVocab) {
        s.control_modes[j] = static_cast<std::int32_t>(m.integer);
      }
    }
  }
  return s;
}

}  // namespace vorbench::robot
