// Quick phases of vestibular nystagmus: when the slow phase (the reflex's counter-rotation) has
// carried the eye past an eccentricity threshold and is still carrying it outward, a fast
// movement resets it toward the centre, as the brainstem's burst generator does (Leigh & Zee,
// The Neurology of Eye Movements, ch. 2: the quick phases of vestibular nystagmus). Without them a
// reflex of gain 1 with any drift, or a head excursion larger than the eye's, runs the eye into
// its joint limit, where it cannot counter-rotate at all.
//
// The quick phase adds velocity_deg_s toward the centre to the slow-phase command until the eye
// is back within reset_deg of the centre. Its samples are marked: the metrics are computed on the
// slow phase only (desaccaded, as VOR analyses do) and the olive is not taught by the slip of a
// quick phase (saccadic suppression).
#pragma once

#include <string>

namespace vorbench {

class ParamRegistry;

struct QuickPhaseParams {
  bool enabled = true;
  double threshold_deg = 27.0;    // eye eccentricity that triggers a quick phase
  double reset_deg = 20.0;        // a quick phase ends within this of the centre
  double velocity_deg_s = 500.0;  // added toward the centre during a quick phase
  double eye_limit_deg = 30.0;    // the eye joint's range (+-), for the time-at-limit metric

  void validate(const std::string& prefix = "loop.quick_phase.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

// The quick-phase generator's state: plain data and a function.
struct QuickPhaseState {
  int direction = 0;  // 0: slow phase; +1 / -1: a quick phase moving the eye that way
};

// The eye velocity command for the next step given the slow-phase command and the eye's position
// (deg); updates the state.
double quick_phase_command(const QuickPhaseParams& params, double eye_deg, double slow_deg_s,
                           QuickPhaseState* state);

}  // namespace vorbench
