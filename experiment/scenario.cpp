#include "experiment/scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>

#include "common/closest_word.h"
#include "common/number_format.h"

namespace vorbench::experiment {

namespace {

namespace fs = std::filesystem;

constexpr int kMaxTrials = 100000;
constexpr double kMaxFrequencyHz = 5.0;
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
constexpr const char* kOptionalFixedKeys[] = {"load_state"};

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
  for (const char* key : kFixedKeys)
    if (!loader.seen.count(key))
      throw ScenarioError(file, 1, key,
                          "missing. Fix: add `" + std::string(key) +
                              ": VALUE` (every scenario gives name, plane, "
                              "peak_velocity_deg_s, frequency_hz, trials, seed, backend)");
  check_amplitude(scenario, {file, loader.seen.at("peak_velocity_deg_s")}, "peak_velocity_deg_s");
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
    set_fixed(changed, key, value, false, at);
    check_amplitude(changed, at, key);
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
     << "name: " << s.name << "\nplane: " << plane_name(s.plane)
     << "\npeak_velocity_deg_s: " << exact_number(s.peak_velocity_deg_s)
     << "\nfrequency_hz: " << exact_number(s.frequency_hz) << "\ntrials: " << s.trials
     << "\nseed: " << s.seed << "\nbackend: " << s.backend << "\n";
  if (!s.load_state.empty()) os << "load_state: " << quoted_yaml(s.load_state) << "\n";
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
