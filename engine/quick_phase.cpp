#include "engine/quick_phase.h"

#include "common/param_registry.h"
#include "common/validation.h"

namespace vorbench {

void QuickPhaseParams::validate(const std::string& p) const {
  check_registered_ranges(*this, p);
  require_above((p + "threshold_deg").c_str(), threshold_deg, (p + "reset_deg").c_str(), reset_deg);
}

void QuickPhaseParams::register_params(ParamRegistry& r, const std::string& p) {
  const char* kSrc = "choice, engine/quick_phase.h (vestibular nystagmus)";
  r.add(p + "enabled", &enabled, kSrc,
        "quick phases reset the eye toward the centre past the threshold");
  r.add(p + "threshold_deg", &threshold_deg,
        {0.1, 90, "deg", kSrc, "eye eccentricity that triggers a quick phase"});
  r.add(p + "reset_deg", &reset_deg,
        {0, 90, "deg", kSrc, "a quick phase ends this close to the centre"});
  r.add(p + "velocity_deg_s", &velocity_deg_s,
        {1, 1000, "deg/s", kSrc, "velocity added toward the centre during a quick phase"});
  r.add(p + "eye_limit_deg", &eye_limit_deg,
        {0.1, 90, "deg", kSrc, "the eye joint's range (+-), for the time-at-limit metric"});
}

double quick_phase_command(const QuickPhaseParams& p, double eye_deg, double slow_deg_s,
                           QuickPhaseState* s) {
  if (!p.enabled) return slow_deg_s;
  if (s->direction == 0) {
    // Past the threshold and the slow phase still driving outward.
    if (eye_deg >= p.threshold_deg && slow_deg_s > 0) s->direction = -1;
    if (eye_deg <= -p.threshold_deg && slow_deg_s < 0) s->direction = +1;
  } else if (s->direction * eye_deg >= -p.reset_deg) {
    s->direction = 0;  // back near the centre
  }
  return slow_deg_s + s->direction * p.velocity_deg_s;
}

}  // namespace vorbench
