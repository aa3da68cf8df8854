#include "experiment/scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "common/closest_word.h"
#include "common/number_format.h"
#include "experiment/recorded_motion.h"

namespace vorbench::experiment {

namespace {

namespace fs = std::filesystem;

constexpr int kMaxTrials = 100000;
constexpr double kMaxFrequencyHz = 5.0;
constexpr double kMinTrialS = 0.2;
constexpr double kMaxTrialS = 1000.0;
constexpr double kMaxMotionVelocityDegS = 1000.0;
constexpr const char* kFixedKeys[] = {
    "name", "plane", "peak_velocity_deg_s", "frequency_hz", "trials", "seed", "backend"};

struct Location {
  std::string file;
  int line = 0;
};

std::string compose(const std::string& file, int line, const std::string& key,
                    const std::string& message) {
  std::string out = file;
  if (line > 0) out += ":" + std::to_string(line);
  out += ": ";
  if (!key.empty()) out += "key '" + key + "': ";
  return out + message;
}

[[noreturn]] void fail(const Location& at, const std::string& key, const std::string& message) {
  throw ScenarioError(at.file, at.line, key, message);
}

// A YAML double-quoted string (a path may hold ':', '#' or spaces).
std::string quoted_yaml(const std::string& text) {
  std::string out = "\"";
  for (char ch : text) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

// Fixed keys a scenario may leave out.
constexpr const char* kOptionalFixedKeys[] = {"load_state", "model"};

bool is_fixed_key(const std::string& key) {
  return std::find(std::begin(kFixedKeys), std::end(kFixedKeys), key) != std::end(kFixedKeys) ||
         std::find(std::begin(kOptionalFixedKeys), std::end(kOptionalFixedKeys), key) !=
             std::end(kOptionalFixedKeys);
}

// Numbers in messages: 6 significant digits.
std::string format_number(double v) { return vorbench::format_number(v, 6); }

// A value as a message shows it: at most 64 characters (a huge value is not echoed whole), control
// characters as '?'.
std::string shown_value(const std::string& text) {
  constexpr std::size_t kShown = 64;
  std::string shown = text.substr(0, kShown);
  for (char& c : shown)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  if (text.size() > kShown) shown += "... (" + std::to_string(text.size()) + " characters)";
  return shown;
}

// Strict text -> number conversions: the whole text must be the number.
bool parse_double(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text.c_str(), &end);
  return *end == '\0' && errno == 0 && std::isfinite(out);
}

bool parse_long(const std::string& text, long& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtol(text.c_str(), &end, 10);
  return *end == '\0' && errno == 0;
}

bool parse_u64(const std::string& text, std::uint64_t& out) {
  if (text.empty() ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoull(text.c_str(), &end, 10);
  return *end == '\0' && errno == 0;
}

// "Fix:" advice for an unknown key: the closest known key, or the keys of the same section.
std::string unknown_key_advice(const std::string& key, const vorbench::ParamRegistry& registry) {
  std::vector<std::string> known(std::begin(kFixedKeys), std::end(kFixedKeys));
  known.insert(known.end(), std::begin(kOptionalFixedKeys), std::end(kOptionalFixedKeys));
  for (const auto& f : registry.fields()) known.push_back(f.key);
  const std::string best = vorbench::closest_word(key, known);
  if (!best.empty()) return "did you mean '" + best + "'?";
  const std::string section = key.substr(0, key.find('.') + 1);
  std::vector<std::string> same_section;
  for (const auto& k : known)
    if (section.size() > 1 && k.rfind(section, 0) == 0) same_section.push_back(k);
  std::string list;
  const auto& shown = same_section.empty() ? known : same_section;
  for (std::size_t i = 0; i < shown.size() && i < 12; ++i) list += (i ? ", " : "") + shown[i];
  if (shown.size() > 12) list += ", ... (" + std::to_string(shown.size()) + " in all)";
  return "known keys" + (same_section.empty() ? std::string() : " under '" + section + "'") + ": " +
         list;
}

std::string field_expectation(const vorbench::ParamField& f) {
  switch (f.kind) {
    case vorbench::ParamField::Kind::kBool:
      return "true or false";
    case vorbench::ParamField::Kind::kInt:
      return "an integer in [" + format_number(f.min) + ", " + format_number(f.max) + "]";
    case vorbench::ParamField::Kind::kDouble:
      break;
  }
  return "a number in [" + format_number(f.min) + ", " + format_number(f.max) + "]";
}

// Checks KEY=TEXT against the registry exactly as set_from_string would, leaving the parameter's
// value as it was. `quoted` marks a YAML string where a number or boolean is expected.
void check_override(const vorbench::ParamRegistry& registry, const std::string& key,
                    const std::string& text, bool quoted, const Location& at) {
  const vorbench::ParamField* f = registry.find(key);
  if (!f) fail(at, key, "unknown key. Fix: " + unknown_key_advice(key, registry));
  const std::string fix = ". Fix: write " + field_expectation(*f) +
                          (f->doc.empty() ? std::string() : " (" + f->doc + ")");
  if (quoted) fail(at, key, "wrong type: a quoted string \"" + text + "\"" + fix);
  const double saved_double = f->as_double ? *f->as_double : 0.0;
  const int saved_int = f->as_int ? *f->as_int : 0;
  const bool saved_bool = f->as_bool ? *f->as_bool : false;
  std::string error;
  try {
    registry.set_from_string(key, text);
  } catch (const std::invalid_argument& e) {
    error = e.what();
  }
  if (f->as_double) *f->as_double = saved_double;
  if (f->as_int) *f->as_int = saved_int;
  if (f->as_bool) *f->as_bool = saved_bool;
  if (!error.empty()) fail(at, key, error + fix);
}

// Sets one fixed field from its text, with its own type and range checks.
void set_fixed(Scenario& s, const std::string& key, const std::string& text, bool quoted,
               const Location& at) {
  auto wrong = [&](const std::string& expectation) {
    fail(at, key,
         "invalid value '" + shown_value(text) + "'" + (quoted ? " (a quoted string)" : "") +
             ". Fix: write " + expectation);
  };
  const bool numeric =
      key == "peak_velocity_deg_s" || key == "frequency_hz" || key == "trials" || key == "seed";
  if (key == "name") {
    if (!is_valid_scenario_name(text))
      wrong("a file name of 1 to " + std::to_string(kMaxScenarioNameLength) +
            " letters, digits, '_', '-' or '.', not '.' or '..' (it names the output folder "
            "results/NAME), e.g. h30_slow");
    s.name = text;
  } else if (key == "plane") {
    if (text == "horizontal")
      s.plane = Plane::kHorizontal;
    else if (text == "vertical")
      s.plane = Plane::kVertical;
    else
      wrong("horizontal or vertical");
  } else if (key == "backend") {
    // Any backend name; run.cpp checks it against the backends built in (check_backend).
    const bool ok = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
    });
    if (!ok) wrong("a backend name of letters, digits, '_' or '-' (e.g. kinematic)");
    s.backend = text;
    s.backend_file = at.file;
    s.backend_line = at.line;
  } else if (key == "load_state") {
    // The file is read (and refused with its own message) when the run starts.
    if (text.empty()) wrong("a state file or a run directory holding state_end.bin");
    s.load_state = text;
  } else if (key == "model") {
    // The file is checked (exists, backend sim) when the run starts.
    if (text.empty()) wrong("an MJCF file written by `vorbench model build`");
    s.model = text;
    s.model_file = at.file;
    s.model_line = at.line;
  } else if (numeric && quoted) {
    wrong("a number without quotes");
  } else if (key == "peak_velocity_deg_s") {
    double v = 0.0;
    if (!parse_double(text, v) || v <= 0.0) wrong("a head peak velocity in deg/s, > 0");
    s.peak_velocity_deg_s = v;
  } else if (key == "frequency_hz") {
    double v = 0.0;
    if (!parse_double(text, v) || v <= 0.0 || v > kMaxFrequencyHz)
      wrong("a frequency in Hz in (0, 5]");
    s.frequency_hz = v;
  } else if (key == "trials") {
    long v = 0;
    if (!parse_long(text, v) || v < 1 || v > kMaxTrials)
      wrong("a whole number of trials in [1, " + std::to_string(kMaxTrials) + "]");
    s.trials = static_cast<int>(v);
  } else if (key == "seed") {
    std::uint64_t v = 0;
    if (!parse_u64(text, v)) wrong("an unsigned 64-bit integer (0 .. 18446744073709551615)");
    s.seed = v;
  }
}

// The head swings +-amplitude about zero: both extremes must lie within the neck joint's range.
void check_amplitude(const Scenario& s, const Location& at, const std::string& key) {
  const NeckRange range = neck_range(s.plane);
  const double limit_deg = std::min(-range.min_deg, range.max_deg);
  const double amplitude_deg = s.head_amplitude_deg();
  if (amplitude_deg <= limit_deg) return;
  const double two_pi = 2.0 * std::numbers::pi;
  fail(at, key,
       "head amplitude peak_velocity_deg_s / (2 pi frequency_hz) = " +
           format_number(s.peak_velocity_deg_s) + " / (2 pi " + format_number(s.frequency_hz) +
           ") = " + format_number(amplitude_deg) + " deg exceeds " + range.joint + "'s range " +
           format_number(range.min_deg) + " .. " + format_number(range.max_deg) + " deg (the " +
           plane_name(s.plane) + " head swings +-" + format_number(limit_deg) +
           " deg at most). Fix: lower peak_velocity_deg_s to at most " +
           format_number(limit_deg * two_pi * s.frequency_hz) +
           " or raise frequency_hz to at least " +
           format_number(s.peak_velocity_deg_s / (two_pi * limit_deg)));
}

// The motion: block (scenario.h). Every key is checked: its type, its range, and that it belongs
// to the block's type; the error names "motion.KEY" (components[N].KEY for list items).
struct MotionParser {
  const std::string& file;
  std::uint64_t default_seed = 1;

  Location at(const YAML::Node& n) const { return {file, n.Mark().line + 1}; }

  void check_keys(const YAML::Node& map, const std::string& prefix,
                  const std::vector<std::string>& allowed, const std::string& what) const {
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node k = it->first;
      const std::string name = k.IsScalar() ? k.Scalar() : "?";
      if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      const std::string best = vorbench::closest_word(name, allowed);
      fail(at(k), prefix + name,
           "unknown key for " + what + ". Fix: " +
               (best.empty() ? "" : "did you mean '" + best + "'? ") + "the keys are " + list);
    }
  }

  YAML::Node scalar(const YAML::Node& map, const std::string& prefix, const std::string& key,
                    bool required) const {
    const YAML::Node v = map[key];
    if (!v) {
      if (required)
        fail(at(map), prefix + key, "missing. Fix: add `" + key + ": VALUE` to this block");
      return v;
    }
    if (v.IsNull()) fail(at(map), prefix + key, "has no value. Fix: write `" + key + ": VALUE`");
    if (!v.IsScalar()) fail(at(v), prefix + key, "wrong type: not a single value. Fix: write one");
    return v;
  }

  double number(const YAML::Node& map, const std::string& prefix, const std::string& key,
                double min, double max, bool min_open, const std::string& expectation,
                std::optional<double> fallback = std::nullopt) const {
    const YAML::Node v = scalar(map, prefix, key, !fallback);
    if (!v) return *fallback;
    double x = 0.0;
    const bool quoted = v.Tag() == "!";
    const bool ok =
        !quoted && parse_double(v.Scalar(), x) && x <= max && (min_open ? x > min : x >= min);
    if (!ok)
      fail(at(v), prefix + key,
           "invalid value '" + shown_value(v.Scalar()) + "'" +
               (quoted ? " (a quoted string)" : "") + ". Fix: write " + expectation);
    return x;
  }

  std::string text(const YAML::Node& map, const std::string& prefix, const std::string& key,
                   const std::vector<std::string>& choices, const std::string& fallback) const {
    const YAML::Node v = scalar(map, prefix, key, fallback.empty());
    if (!v) return fallback;
    const std::string t = v.Scalar();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), t) == choices.end()) {
      std::string list;
      for (const auto& c : choices) list += (list.empty() ? "" : " | ") + c;
      fail(at(v), prefix + key, "invalid value '" + shown_value(t) + "'. Fix: write " + list);
    }
    return t;
  }

  const YAML::Node list(const YAML::Node& map, const std::string& prefix,
                        const std::string& key) const {
    const YAML::Node v = map[key];
    if (!v)
      fail(at(map), prefix + key,
           "missing. Fix: add `" + key + ":` with a list of maps (`- {KEY: VALUE, ...}`)");
    if (!v.IsSequence() || v.size() == 0)
      fail(at(v), prefix + key,
           "must be a non-empty list of maps. Fix: write `- {KEY: VALUE, ...}` items");
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!v[i].IsMap())
        fail(at(v[i]), prefix + key + "[" + std::to_string(i + 1) + "]",
             "is not a map. Fix: write `- {KEY: VALUE, ...}`");
    return v;
  }

  // `extra`: the other keys the map may hold (a type: sinusoid block's type and trial_s).
  SineComponent sine(const YAML::Node& map, const std::string& prefix,
                     const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> keys = extra;
    for (const char* k : {"peak_velocity_deg_s", "frequency_hz", "phase_deg"}) keys.push_back(k);
    check_keys(map, prefix, keys, extra.empty() ? "a sine" : "type sinusoid");
    SineComponent c;
    c.peak_velocity_deg_s = number(map, prefix, "peak_velocity_deg_s", 0.0, kMaxMotionVelocityDegS,
                                   true, "a peak velocity in deg/s, > 0");
    c.frequency_hz = number(map, prefix, "frequency_hz", kMinMotionFrequencyHz,
                            kMaxMotionFrequencyHz, false, "a frequency in Hz in [0.05, 5]");
    c.phase_deg = number(map, prefix, "phase_deg", -360.0, 360.0, false,
                         "a phase in deg in [-360, 360]", 0.0);
    return c;
  }

  // Parses the block into s (the recorded samples are read after the whole file: they need the
  // plane).
  void parse(const YAML::Node& block, int line, Scenario& s) const {
    const std::string p = "motion.";
    const std::string type =
        text(block, p, "type", {"sinusoid", "sum_of_sines", "trapezoid", "noise", "recorded"}, "");
    HeadMotion m;
    if (type == "sinusoid") {
      const SineComponent c = sine(block, p, {"type", "trial_s"});
      m = HeadMotion::sinusoid(s.plane, c.peak_velocity_deg_s, c.frequency_hz, c.phase_deg);
    } else if (type == "sum_of_sines") {
      check_keys(block, p, {"type", "trial_s", "components"}, "type sum_of_sines");
      const YAML::Node items = list(block, p, "components");
      std::vector<SineComponent> components;
      for (std::size_t i = 0; i < items.size(); ++i)
        components.push_back(sine(items[i], p + "components[" + std::to_string(i + 1) + "]."));
      m = HeadMotion::sum_of_sines(s.plane, components);
    } else if (type == "trapezoid") {
      check_keys(block, p, {"type", "trial_s", "segments"}, "type trapezoid");
      const YAML::Node items = list(block, p, "segments");
      std::vector<TrapezoidSegment> segments;
      for (std::size_t i = 0; i < items.size(); ++i) {
        const std::string q = p + "segments[" + std::to_string(i + 1) + "].";
        check_keys(items[i], q, {"velocity_deg_s", "ramp_s", "hold_s"}, "a trapezoid segment");
        TrapezoidSegment g;
        g.velocity_deg_s =
            number(items[i], q, "velocity_deg_s", -kMaxMotionVelocityDegS, kMaxMotionVelocityDegS,
                   false, "a velocity in deg/s in [-1000, 1000]");
        g.ramp_s = number(items[i], q, "ramp_s", 0.0, kMaxTrialS, false,
                          "a ramp duration in s in [0, 1000] (0: a velocity step)", 0.0);
        g.hold_s = number(items[i], q, "hold_s", 0.0, kMaxTrialS, false,
                          "a hold duration in s in [0, 1000]", 0.0);
        segments.push_back(g);
      }
      double cycle = 0;
      for (const auto& g : segments) cycle += g.ramp_s + g.hold_s;
      if (!(cycle > 0))
        fail(at(items), p + "segments",
             "the segments last 0 s in all. Fix: give ramp_s or hold_s > 0");
      m = HeadMotion::trapezoid(s.plane, segments);
    } else if (type == "noise") {
      check_keys(block, p,
                 {"type", "trial_s", "low_hz", "high_hz", "rms_velocity_deg_s", "seed", "period_s"},
                 "type noise");
      NoiseSpec n;
      n.low_hz = number(block, p, "low_hz", kMinMotionFrequencyHz, kMaxMotionFrequencyHz, false,
                        "the band's lower edge in Hz in [0.05, 5]");
      n.high_hz = number(block, p, "high_hz", kMinMotionFrequencyHz, kMaxMotionFrequencyHz, false,
                         "the band's upper edge in Hz in [0.05, 5]");
      if (n.high_hz <= n.low_hz)
        fail(at(block["high_hz"]), p + "high_hz",
             "must be above low_hz (" + format_number(n.low_hz) + "). Fix: raise high_hz");
      n.rms_velocity_deg_s = number(block, p, "rms_velocity_deg_s", 0.0, kMaxMotionVelocityDegS,
                                    true, "an rms velocity in deg/s, > 0");
      n.period_s =
          number(block, p, "period_s", 1.0, 10000.0, false,
                 "a period in s in [1, 10000] (the frequency grid is k / period_s)", 100.0);
      const YAML::Node seed = scalar(block, p, "seed", false);
      n.seed = default_seed;
      if (seed && (seed.Tag() == "!" || !parse_u64(seed.Scalar(), n.seed)))
        fail(at(seed), p + "seed",
             "invalid value '" + shown_value(seed.Scalar()) +
                 "'. Fix: write an unsigned 64-bit integer");
      m = HeadMotion::band_noise(s.plane, n);
    } else {  // recorded
      check_keys(block, p, {"type", "trial_s", "file", "format", "signal"}, "type recorded");
      const YAML::Node f = scalar(block, p, "file", true);
      fs::path path(f.Scalar());
      if (path.is_relative()) path = fs::path(file).parent_path() / path;
      std::error_code ec;
      const bool is_dir = fs::is_directory(path, ec);
      if (!is_dir && !fs::is_regular_file(path, ec))
        fail(at(f), p + "file",
             "no such file or folder '" + path.string() +
                 "'. Fix: give a CSV (t_s,velocity_deg_s) or a yarpdatadumper session folder, "
                 "relative to the scenario's folder");
      s.recorded_file = path.string();
      s.recorded_format = text(block, p, "format", {"csv", "dumper"}, is_dir ? "dumper" : "csv");
      if ((s.recorded_format == "dumper") != is_dir)
        fail(at(f), p + "file",
             path.string() + (is_dir ? " is a folder" : " is a file") + ", but format is " +
                 s.recorded_format + ". Fix: " +
                 (is_dir ? "write `format: dumper` (or leave format out)"
                         : "write `format: csv` (or leave format out)"));
      s.recorded_signal = s.recorded_format == "dumper"
                              ? text(block, p, "signal", {"joint", "gyro"}, "joint")
                              : std::string();
      if (s.recorded_format == "csv" && block["signal"])
        fail(at(block["signal"]), p + "signal",
             "only a dumper session has signals. Fix: remove it (a CSV holds the velocity)");
      m = HeadMotion::recorded(s.plane, {{0.0, 0.0}, {1.0, 0.0}});  // read after the file
      m.samples.clear();
    }
    m.trial_s_given =
        number(block, p, "trial_s", kMinTrialS, kMaxTrialS, false,
               "a trial duration in s in [" + format_number(kMinTrialS) + ", " +
                   format_number(kMaxTrialS) + "] (or leave it out: the motion's period)",
               0.0);
    s.has_motion_block = true;
    s.motion_block = m;
    s.motion_line = line;
  }
};

// Reads a recorded motion's samples for the scenario's plane.
void load_recorded(Scenario& s) {
  if (!s.has_motion_block || s.motion_block.kind != MotionKind::kRecorded) return;
  const std::string key = "motion.file";
  std::vector<RecordedSample> samples =
      s.recorded_format == "csv" ? read_motion_csv(s.recorded_file, key)
                                 : read_motion_session(s.recorded_file, s.plane, s.recorded_signal,
                                                       s.file, s.motion_line, key);
  const double trial_s = s.motion_block.trial_s_given;
  try {
    s.motion_block = HeadMotion::recorded(s.plane, std::move(samples), s.recorded_file);
  } catch (const std::invalid_argument& e) {
    fail({s.recorded_file, 0}, key, std::string(e.what()) + ". Fix: correct the recording");
  }
  s.motion_block.trial_s_given = trial_s;
}

// The motion: block's trial and trajectory against the run: a trial length, a recording long
// enough for every trial, and the whole trajectory's position within the neck joint's range.
void check_motion(const Scenario& s, const Location& at, const std::string& key) {
  const HeadMotion m = s.motion();
  double trial_s = 0.0;
  try {
    trial_s = m.trial_s();
  } catch (const std::invalid_argument&) {
    fail(at, "motion.trial_s",
         std::string("missing: a ") + motion_kind_name(m.kind) + " motion has no period (" +
             (m.kind == MotionKind::kRecorded
                  ? "a recording does not repeat"
                  : "no base frequency >= 0.05 Hz of which every component is a whole multiple") +
             "), so a trial has no default length. Fix: add `trial_s: SECONDS` to the motion: "
             "block");
  }
  const double run_s = trial_s * s.trials;
  if (m.kind == MotionKind::kRecorded && run_s > m.samples.back().t_s + 1e-9)
    fail(at, key == "trials" ? key : "motion.trial_s",
         "trials x trial_s = " + std::to_string(s.trials) + " x " + format_number(trial_s) + " = " +
             format_number(run_s) + " s is longer than the recording (" +
             format_number(m.samples.back().t_s) + " s, " + s.recorded_file +
             "). Fix: lower trials to at most " +
             std::to_string(static_cast<long>(std::floor(m.samples.back().t_s / trial_s + 1e-9))) +
             " or trial_s");
  if (!(m.peak_abs_velocity_deg_s() > 0))
    fail(at, key, "the head never moves (peak velocity 0). Fix: give the motion a velocity");
  const NeckRange range = neck_range(s.plane);
  const PositionExtent e = m.position_extent_deg(run_s);
  if (e.min_deg >= range.min_deg && e.max_deg <= range.max_deg) return;
  fail(at, key,
       "the head's position runs from " + format_number(e.min_deg) + " to " +
           format_number(e.max_deg) + " deg over the run (" + std::to_string(s.trials) +
           " trials of " + format_number(trial_s) + " s, " + m.describe() + "), outside " +
           range.joint + "'s range " + format_number(range.min_deg) + " .. " +
           format_number(range.max_deg) +
           " deg. Fix: lower the velocities or durations (a trapezoid whose cycle does not "
           "return to its start drifts: balance its segments), or lower trials");
}

struct Loader {
  const vorbench::ParamRegistry& registry;
  Scenario& scenario;
  std::map<std::string, int> seen;  // key -> line, for duplicates and missing keys

  void note(const std::string& key, const Location& at) {
    const auto [it, inserted] = seen.emplace(key, at.line);
    if (!inserted)
      fail(at, key,
           "given twice (first at line " + std::to_string(it->second) + "). Fix: keep one");
  }

  void walk(const YAML::Node& map, const std::string& prefix, const std::string& file) {
    for (auto it = map.begin(); it != map.end(); ++it) {
      // Copies: the iterator hands out temporaries.
      const YAML::Node key_node = it->first;
      const YAML::Node value = it->second;
      const Location key_at{file, key_node.Mark().line + 1};
      if (!key_node.IsScalar())
        fail(key_at, prefix,
             "keys must be plain names. Fix: write a name (letters, digits, '_') before ':'");
      const std::string key = prefix + key_node.Scalar();
      const Location value_at{file, value.Mark().line >= 0 ? value.Mark().line + 1 : key_at.line};
      const bool fixed = prefix.empty() && is_fixed_key(key);
      if (prefix.empty() && key == "motion") {
        note(key, key_at);
        if (!value.IsMap())
          fail(value_at, key,
               "must be a map (type: sinusoid | sum_of_sines | trapezoid | noise | recorded, and "
               "its keys). Fix: see scenarios/motions/");
        MotionParser{file, 1}.parse(value, key_at.line, scenario);
        continue;
      }
      if (value.IsNull())
        fail(key_at, key, "has no value. Fix: write `" + key + ": VALUE` or remove the line");
      if (value.IsSequence()) fail(value_at, key, "wrong type: a list. Fix: write a single value");
      if (value.IsMap()) {
        if (fixed || registry.find(key))
          fail(value_at, key, "wrong type: a nested map. Fix: write a single value");
        walk(value, key + ".", file);
        continue;
      }
      note(key, key_at);
      const bool quoted = value.Tag() == "!";  // yaml-cpp tags quoted scalars "!", plain "?"
      if (fixed) {
        set_fixed(scenario, key, value.Scalar(), quoted, value_at);
      } else {
        check_override(registry, key, value.Scalar(), quoted, value_at);
        scenario.overrides.push_back({key, value.Scalar(), file, value_at.line});
      }
    }
  }
};

}  // namespace

ScenarioError::ScenarioError(std::string file, int line, std::string key,
                             const std::string& message)
    : std::invalid_argument(compose(file, line, key, message)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

HeadMotion Scenario::motion() const {
  if (!has_motion_block) return HeadMotion::sinusoid(plane, peak_velocity_deg_s, frequency_hz);
  HeadMotion m = motion_block;
  m.plane = plane;
  return m;
}

double Scenario::summary_peak_velocity_deg_s() const {
  return has_motion_block ? motion().peak_abs_velocity_deg_s() : peak_velocity_deg_s;
}

double Scenario::summary_frequency_hz() const {
  if (!has_motion_block) return frequency_hz;
  const HeadMotion m = motion();
  const SineComponent* first = m.first_sine();
  return first ? first->frequency_hz : 1.0 / m.trial_s();
}

double Scenario::head_amplitude_deg() const {
  return peak_velocity_deg_s / (2.0 * std::numbers::pi * frequency_hz);
}

NeckRange neck_range(Plane plane) {
  return plane == Plane::kHorizontal ? NeckRange{"neck_yaw", -45.0, 45.0}
                                     : NeckRange{"neck_pitch", -30.0, 22.0};
}

std::vector<std::string> list_scenarios(const std::string& scenarios_dir) {
  std::vector<std::string> names;
  std::error_code ec;
  if (!fs::is_directory(scenarios_dir, ec)) return names;
  for (const auto& entry : fs::directory_iterator(scenarios_dir, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".yaml")
      names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

bool is_valid_scenario_name(const std::string& name) {
  return !name.empty() && name.size() <= kMaxScenarioNameLength && name != "." && name != ".." &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
         });
}

std::string resolve_scenario_path(const std::string& name_or_path,
                                  const std::string& scenarios_dir) {
  std::error_code ec;
  const fs::path given(name_or_path);
  const bool looks_like_path = name_or_path.find('/') != std::string::npos ||
                               given.extension() == ".yaml" || given.extension() == ".yml";
  if (fs::is_regular_file(given, ec)) return name_or_path;
  if (looks_like_path)
    throw ScenarioError(name_or_path, 0, "", "no such scenario file. Fix: check the path");
  const fs::path in_dir = fs::path(scenarios_dir) / (name_or_path + ".yaml");
  if (fs::is_regular_file(in_dir, ec)) return in_dir.string();
  std::string names;
  for (const auto& n : list_scenarios(scenarios_dir)) names += (names.empty() ? "" : ", ") + n;
  throw ScenarioError(in_dir.string(), 0, "",
                      "no scenario named '" + name_or_path + "'. Fix: use one of " +
                          (names.empty() ? "(none in " + scenarios_dir + ")" : names) +
                          ", or give the path of a scenario file");
}

Scenario load_scenario(const std::string& name_or_path, const std::string& scenarios_dir,
                       const vorbench::ParamRegistry& registry) {
  const std::string file = resolve_scenario_path(name_or_path, scenarios_dir);
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(file, e.mark.line + 1, "",
                        "YAML syntax error: " + e.msg + ". Fix: correct the syntax there");
  } catch (const YAML::BadFile&) {
    throw ScenarioError(file, 0, "", "cannot read the file. Fix: check its permissions");
  }
  if (!root.IsMap())
    throw ScenarioError(file, root.IsNull() ? 1 : root.Mark().line + 1, "",
                        "a scenario must be a map of keys (name, plane, peak_velocity_deg_s, "
                        "frequency_hz, trials, seed, backend). Fix: see scenarios/h30.yaml");
  Scenario scenario;
  scenario.file = file;
  Loader loader{registry, scenario, {}};
  loader.walk(root, "", file);
  const bool block = scenario.has_motion_block;
  for (const char* key : {"peak_velocity_deg_s", "frequency_hz"})
    if (block && loader.seen.count(key))
      throw ScenarioError(
          file, loader.seen.at(key), key,
          "given with a motion: block (line " + std::to_string(scenario.motion_line) +
              "), which sets the head motion. Fix: remove " + key + " (or the motion: block)");
  for (const char* key : kFixedKeys)
    if (!loader.seen.count(key) && !(block && (std::string(key) == "peak_velocity_deg_s" ||
                                               std::string(key) == "frequency_hz")))
      throw ScenarioError(file, 1, key,
                          "missing. Fix: add `" + std::string(key) +
                              ": VALUE` (every scenario gives name, plane, "
                              "peak_velocity_deg_s, frequency_hz, trials, seed, backend)");
  if (block) {
    load_recorded(scenario);
    check_motion(scenario, {file, scenario.motion_line}, "motion");
  } else {
    check_amplitude(scenario, {file, loader.seen.at("peak_velocity_deg_s")}, "peak_velocity_deg_s");
  }
  return scenario;
}

void apply_overrides(const Scenario& scenario, const vorbench::ParamRegistry& registry) {
  for (const auto& o : scenario.overrides) {
    try {
      registry.set_from_string(o.key, o.value);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(o.file, o.line, o.key, e.what());
    }
  }
}

void apply_set(Scenario& scenario, const std::string& key_equals_value,
               const vorbench::ParamRegistry& registry, const std::string& source) {
  const Location at{source, 0};
  const std::size_t eq = key_equals_value.find('=');
  if (eq == std::string::npos || eq == 0)
    fail(at, "",
         "expects KEY=VALUE, got '" + key_equals_value +
             "'. Fix: for example --set plasticity.pfpc=false or --set trials=10");
  const std::string key = key_equals_value.substr(0, eq);
  const std::string value = key_equals_value.substr(eq + 1);
  if (is_fixed_key(key)) {
    Scenario changed = scenario;  // the scenario stays as it was if the change is refused
    if (changed.has_motion_block && (key == "peak_velocity_deg_s" || key == "frequency_hz"))
      fail(at, key,
           "the scenario's motion: block (" + changed.file + ":" +
               std::to_string(changed.motion_line) +
               ") sets the head motion. Fix: change the motion: block instead");
    set_fixed(changed, key, value, false, at);
    if (changed.has_motion_block) {
      if (key == "plane" && changed.recorded_format == "dumper") load_recorded(changed);
      check_motion(changed, at, key);
    } else {
      check_amplitude(changed, at, key);
    }
    scenario = std::move(changed);
    return;
  }
  check_override(registry, key, value, false, at);
  auto& overrides = scenario.overrides;
  overrides.erase(std::remove_if(overrides.begin(), overrides.end(),
                                 [&](const ScenarioOverride& o) { return o.key == key; }),
                  overrides.end());
  overrides.push_back({key, value, source, 0});
}

namespace {

// The registry's keys as a tree of their dotted parts, each level in the order its first key
// comes in the registry (a section is written once even if its keys are not adjacent).
struct KeyTree {
  std::string name;
  const vorbench::ParamField* field = nullptr;  // a leaf
  std::vector<KeyTree> children;

  KeyTree& child(const std::string& part) {
    for (auto& c : children)
      if (c.name == part) return c;
    children.push_back({part, nullptr, {}});
    return children.back();
  }

  void write(std::ostringstream& os, const vorbench::ParamRegistry& registry, int depth) const {
    for (const auto& c : children) {
      os << std::string(2 * depth, ' ') << c.name << ":";
      if (c.field) {
        os << " " << registry.value_string(*c.field) << "\n";
      } else {
        os << "\n";
        c.write(os, registry, depth + 1);
      }
    }
  }
};

std::string exact_number(double v) {
  std::ostringstream os;
  os.precision(17);  // as ParamRegistry::value_string: read back to the same double
  os << v;
  return os.str();
}

// The motion: block as a scenario file gives it (without the final line end).
std::string motion_block_yaml(const Scenario& s) {
  const HeadMotion& m = s.motion_block;
  std::ostringstream os;
  os << "motion:\n  type: " << motion_kind_name(m.kind);
  auto sine = [&](const SineComponent& c) {
    return "peak_velocity_deg_s: " + exact_number(c.peak_velocity_deg_s) +
           ", frequency_hz: " + exact_number(c.frequency_hz) +
           ", phase_deg: " + exact_number(c.phase_deg);
  };
  switch (m.kind) {
    case MotionKind::kSinusoid:
      os << "\n  peak_velocity_deg_s: " << exact_number(m.sines.front().peak_velocity_deg_s)
         << "\n  frequency_hz: " << exact_number(m.sines.front().frequency_hz)
         << "\n  phase_deg: " << exact_number(m.sines.front().phase_deg);
      break;
    case MotionKind::kSumOfSines:
      os << "\n  components:";
      for (const auto& c : m.sines) os << "\n    - {" << sine(c) << "}";
      break;
    case MotionKind::kTrapezoid:
      os << "\n  segments:";
      for (const auto& g : m.segments)
        os << "\n    - {velocity_deg_s: " << exact_number(g.velocity_deg_s)
           << ", ramp_s: " << exact_number(g.ramp_s) << ", hold_s: " << exact_number(g.hold_s)
           << "}";
      break;
    case MotionKind::kNoise:
      os << "\n  low_hz: " << exact_number(m.noise.low_hz)
         << "\n  high_hz: " << exact_number(m.noise.high_hz)
         << "\n  rms_velocity_deg_s: " << exact_number(m.noise.rms_velocity_deg_s)
         << "\n  period_s: " << exact_number(m.noise.period_s) << "\n  seed: " << m.noise.seed;
      break;
    case MotionKind::kRecorded:
      os << "\n  file: \"" << fs::absolute(s.recorded_file).string() << "\""
         << "\n  format: " << s.recorded_format;
      if (!s.recorded_signal.empty()) os << "\n  signal: " << s.recorded_signal;
      break;
  }
  if (m.trial_s_given > 0) os << "\n  trial_s: " << exact_number(m.trial_s_given);
  return os.str();
}

}  // namespace

std::string scenario_config_yaml(const Scenario& s, const vorbench::ParamRegistry& registry) {
  std::ostringstream os;
  os << "# The fully resolved configuration of run '" << s.name
     << "', written by `vorbench run`: the scenario's\n"
        "# fixed keys and every model parameter (as --set KEY=VALUE would set it), resolved from "
        "the\n"
        "# scenario file, its overrides and --set. Reproduce the run (bit for bit, same seed) "
        "with\n"
        "#   vorbench run RUN_DIR/config.yaml --out OTHER_DIR\n"
        "# Run options outside the model are not in it; give them again when the run had them:\n"
        "# --realtime, --flow-every, --video, --error-source, --flow-method, --camera-fps.\n"
     << "name: " << s.name << "\nplane: " << plane_name(s.plane);
  if (s.has_motion_block)
    os << "\n" << motion_block_yaml(s);
  else
    os << "\npeak_velocity_deg_s: " << exact_number(s.peak_velocity_deg_s)
       << "\nfrequency_hz: " << exact_number(s.frequency_hz);
  os << "\ntrials: " << s.trials << "\nseed: " << s.seed << "\nbackend: " << s.backend << "\n";
  if (!s.load_state.empty()) os << "load_state: " << quoted_yaml(s.load_state) << "\n";
  if (!s.model.empty()) os << "model: " << quoted_yaml(s.model) << "\n";
  KeyTree root;
  for (const auto& f : registry.fields()) {
    KeyTree* node = &root;
    std::size_t begin = 0;
    for (std::size_t dot; (dot = f.key.find('.', begin)) != std::string::npos; begin = dot + 1)
      node = &node->child(f.key.substr(begin, dot - begin));
    node->child(f.key.substr(begin)).field = &f;
  }
  root.write(os, registry, 0);
  return os.str();
}

std::vector<std::pair<std::string, std::string>> changed_parameters(
    const vorbench::ParamRegistry& resolved, const vorbench::ParamRegistry& defaults) {
  std::vector<std::pair<std::string, std::string>> changed;
  for (const auto& f : resolved.fields()) {
    const std::string value = resolved.value_string(f);
    const vorbench::ParamField* d = defaults.find(f.key);
    if (!d || defaults.value_string(*d) != value) changed.emplace_back(f.key, value);
  }
  return changed;
}

void check_backend(const Scenario& scenario, const std::vector<std::string>& available) {
  if (std::find(available.begin(), available.end(), scenario.backend) != available.end()) return;
  std::string list;
  for (const auto& name : available) list += (list.empty() ? "" : ", ") + name;
  throw ScenarioError(scenario.backend_file.empty() ? scenario.file : scenario.backend_file,
                      scenario.backend_line, "backend",
                      "unknown backend '" + scenario.backend + "'. Fix: write one of the " +
                          "backends this build has: " + list);
}

}  // namespace vorbench::experiment
