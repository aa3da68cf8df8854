// Scenario files (scenarios/NAME.yaml): the fixed description of one r-VOR experiment plus
// optional parameter overrides, validated strictly. Every error names the file, the line, the key
// and how to fix it; `--set KEY=VALUE` goes through the same checks as the file.
//
//   name: h30                # [A-Za-z0-9_.-]{1,64}, not . or ..: names the output folder
//   plane: horizontal        # horizontal: neck_yaw, eyes_version | vertical: neck_pitch, eyes_tilt
//   peak_velocity_deg_s: 30  # head velocity amplitude, > 0       } a sinusoid; or instead
//   frequency_hz: 1.0        # (0, 5]                             } a motion: block (below)
//   trials: 300              # 1 .. 100000 trials of one period (trial_s) each
//   seed: 1                  # unsigned 64-bit
//   backend: kinematic       # a backend name; the run checks it against the registered ones
//   load_state: RUN/state_end.bin  # optional: continue from a saved state (engine/state_io.h)
//   model: HEAD/iCub.xml     # optional, backend sim: the head model (`vorbench model build`)
//   plasticity:              # optional nested maps: the flattened dotted keys
//     pfpc: true             #   (plasticity.pfpc) must be in the ParamRegistry
//
// Instead of peak_velocity_deg_s and frequency_hz, a `motion:` block gives any head motion of
// engine/head_motion.h (docs in README's scenario section; examples in scenarios/motions/):
//
//   motion:
//     type: sum_of_sines     # sinusoid | sum_of_sines | trapezoid | noise | recorded
//     components:            # sinusoid: peak_velocity_deg_s, frequency_hz, phase_deg here
//       - {peak_velocity_deg_s: 30, frequency_hz: 0.5}          # 0.05 .. 5 Hz
//       - {peak_velocity_deg_s: 30, frequency_hz: 1.1, phase_deg: 90}
//     trial_s: 10            # optional (0.2 .. 1000 s); default the period
//   trapezoid: segments: [{velocity_deg_s, ramp_s, hold_s}, ...] repeating
//   noise: low_hz, high_hz, rms_velocity_deg_s, seed (1), period_s (100)
//   recorded: file (CSV t_s,velocity_deg_s, or a yarpdatadumper session folder, relative to the
//             scenario's folder), format (csv | dumper; default by what file is), signal (joint |
//             gyro, dumper only; default joint); trial_s required
//
// The whole trajectory's position (over trials x trial_s) must stay within the neck joint's
// range. For the top-level sinusoid: the head amplitude peak / (2 pi f) must fit the neck joint on both sides of zero (the head
// swings symmetrically): neck_yaw -45..45 deg (<= 45 deg), neck_pitch -30..22 deg (<= 22 deg).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/param_registry.h"
#include "engine/head_backend.h"

namespace vorbench::experiment {

// A scenario error with its location. what() is the full message "FILE:LINE: key 'KEY': ...".
// line is 1-based, 0 when there is none (a --set option, a missing file).
class ScenarioError : public std::invalid_argument {
 public:
  ScenarioError(std::string file, int line, std::string key, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

// One parameter override: dotted registry key, its value as written, and where it came from
// (the scenario file and line, or "--set" and line 0).
struct ScenarioOverride {
  std::string key;
  std::string value;
  std::string file;
  int line = 0;
};

struct Scenario {
  std::string name;
  Plane plane = Plane::kHorizontal;
  double peak_velocity_deg_s = 0.0;
  double frequency_hz = 1.0;
  int trials = 1;
  std::uint64_t seed = 0;
  std::string backend = "kinematic";  // a name of experiment/backend_registry.h
  std::string backend_file;           // where backend was set (the file or "--set")
  int backend_line = 0;               // and its line (0: none)
  std::string file;                   // the file it was loaded from
  std::string load_state;             // a state file or run directory to continue from
  // The sim backend's head (an MJCF of `vorbench model build`); empty: the build's own model.
  std::string model;
  std::string model_file;  // where model was set (the file or the option)
  int model_line = 0;
  std::vector<ScenarioOverride> overrides;  // in file order; a later --set of a key replaces it
  // The motion: block, when there is one (it replaces peak_velocity_deg_s and frequency_hz).
  bool has_motion_block = false;
  HeadMotion motion_block;      // its plane is the scenario's (motion() sets it)
  int motion_line = 0;          // the line of `motion:`
  std::string recorded_file;    // recorded: the file or folder, resolved
  std::string recorded_format;  // recorded: csv or dumper
  std::string recorded_signal;  // recorded dumper session: joint or gyro

  HeadMotion motion() const;
  double head_amplitude_deg() const;  // peak / (2 pi f) of the top-level sinusoid
  // What summary.json's peak_velocity_deg_s and frequency_hz say: the peak |velocity|, and the
  // first sine's frequency (1 / trial_s for motions without sines).
  double summary_peak_velocity_deg_s() const;
  double summary_frequency_hz() const;
};

// Neck limits the head amplitude must fit in (iCub v2, docs/model.md#the-icub-head), deg.
struct NeckRange {
  const char* joint;
  double min_deg;
  double max_deg;
};
NeckRange neck_range(Plane plane);

// A scenario name names its run's folder (results/NAME, BATCH/NAME), so it is a plain file name:
// 1 to kMaxScenarioNameLength letters, digits, '_', '-' or '.', and neither "." nor "..".
inline constexpr std::size_t kMaxScenarioNameLength = 64;
bool is_valid_scenario_name(const std::string& name);

// The scenario file for NAME_OR_PATH: a path when it names an existing file or contains '/' or
// ends in .yaml/.yml, else SCENARIOS_DIR/NAME.yaml. Throws ScenarioError (listing the available
// names) when there is none.
std::string resolve_scenario_path(const std::string& name_or_path,
                                  const std::string& scenarios_dir);

// The scenario names (file stems of *.yaml) in SCENARIOS_DIR, sorted. Empty if none.
std::vector<std::string> list_scenarios(const std::string& scenarios_dir);

// Loads and validates a scenario: YAML syntax, required fixed keys, types, ranges, the head
// amplitude against the neck's limits, and every override key/value against `registry` (the
// registry's parameters are left unchanged). Throws ScenarioError.
Scenario load_scenario(const std::string& name_or_path, const std::string& scenarios_dir,
                       const vorbench::ParamRegistry& registry);

// Writes the scenario's overrides into the parameters behind `registry`, in order. Throws
// ScenarioError naming the override's file and line if one is refused.
void apply_overrides(const Scenario& scenario, const vorbench::ParamRegistry& registry);

// Applies one `--set KEY=VALUE`: a fixed key (name, plane, peak_velocity_deg_s, frequency_hz,
// trials, seed, backend) changes the scenario after the same checks as in a file (the amplitude
// included); any other key must be a registry key and becomes (or replaces) an override. The
// registry's parameters are left unchanged until apply_overrides. Throws ScenarioError naming
// `source`: "--set", or the command-line option that stands for the key (e.g. "--backend").
void apply_set(Scenario& scenario, const std::string& key_equals_value,
               const vorbench::ParamRegistry& registry, const std::string& source = "--set");

// The fully resolved configuration a run writes as config.yaml: a header comment, the fixed keys
// and every key of `registry` with its current value (value_string, 17 significant digits), as
// nested maps in the registry's order. It is a scenario file: `vorbench run RUN_DIR/config.yaml`
// repeats the run exactly.
std::string scenario_config_yaml(const Scenario& scenario, const vorbench::ParamRegistry& registry);

// The parameters whose value in `resolved` differs from `defaults` (a registry over a default
// configuration), as (key, value_string), in the registry's order: what a run's summary.json lists
// as its overrides. A run from its config.yaml gives the same list as the run that wrote it.
std::vector<std::pair<std::string, std::string>> changed_parameters(
    const vorbench::ParamRegistry& resolved, const vorbench::ParamRegistry& defaults);

// Throws ScenarioError naming where the backend was set unless it is one of `available`
// (backend_names() of experiment/backend_registry.h: the kinematic backend and those the build
// registers).
void check_backend(const Scenario& scenario, const std::vector<std::string>& available);

}  // namespace vorbench::experiment
