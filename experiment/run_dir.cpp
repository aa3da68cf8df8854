#include "experiment/run_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include "common/atomic_file.h"
#include "experiment/dir_lock.h"

namespace vorbench::experiment {

namespace fs = std::filesystem;

namespace {

std::string location(const std::string& file, int line) {
  return line > 0 ? file + ":" + std::to_string(line) : file;
}

const char* kTrialColumns[] = {"trial",      "mae_deg_s",    "gain",
                               "phase_deg",  "cf_rate_hz",   "pc_rate_hz",
                               "vn_rate_hz", "mean_pfpc_nS", "mean_mfvn_nS"};
constexpr int kTrialColumnCount = 9;
constexpr const char* kSlipColumn = "slip_flow_deg_s";
constexpr const char* kSlipRatioColumn = "slip_ratio";
// Quick phases and the time at a joint limit (engine/quick_phase.h); absent in older runs and
// imported sessions.
constexpr const char* kQuickPhasesColumn = "quick_phases";
constexpr const char* kEyeLimitColumn = "eye_limit_fraction";
const char* kTraceColumns[] = {
    "t_s",         "head_vel_deg_s", "eye_vel_deg_s", "error_deg_s", "cerebellar_output_deg_s",
    "io_ag_input", "io_ant_input",   "eye_pos_deg",   "quick_phase"};
constexpr int kTraceColumnCount = 9;
// Traces written before eye position and quick phases were recorded have the first 7 columns.
constexpr int kTraceColumnCountV1 = 7;

std::string read_whole_file(const std::string& path,
                            const std::string& fix = "rerun the scenario") {
  if (!fs::is_regular_file(path))
    throw RunFileError(path, 0, "missing (the run did not write it; " + fix + ")");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RunFileError(path, 0, "cannot be opened");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

}  // namespace

std::vector<std::string> read_csv_lines(const std::string& path, const std::string& fix) {
  const std::string text = read_whole_file(path, fix);
  if (text.empty()) throw RunFileError(path, 0, "empty file (truncated; " + fix + ")");
  std::vector<std::string> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      throw RunFileError(path, static_cast<int>(lines.size()) + 1,
                         "truncated: the last line has no line end; " + fix);
    }
    std::string line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    begin = end + 1;
  }
  return lines;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = line.find(',', begin);
    fields.push_back(
        line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) return fields;
    begin = comma + 1;
  }
}

std::vector<std::string> csv_row(const std::string& path, const std::vector<std::string>& lines,
                                 std::size_t i, std::size_t count) {
  std::vector<std::string> f = split_csv(lines[i]);
  if (f.size() != count)
    throw RunFileError(path, static_cast<int>(i) + 1,
                       std::to_string(f.size()) + " fields, expected " + std::to_string(count) +
                           " (truncated or malformed line '" + lines[i] + "')");
  return f;
}

double parse_csv_number(const std::string& field, const std::string& path, int line,
                        const std::string& column, bool may_be_empty) {
  if (field.empty()) {
    if (may_be_empty) return NAN;
    throw RunFileError(path, line, "column '" + column + "' is empty (truncated or malformed)");
  }
  const char* begin = field.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  if (end == begin || *end != '\0')
    throw RunFileError(path, line, "column '" + column + "' has '" + field + "', not a number");
  if (!std::isfinite(v))
    throw RunFileError(path, line,
                       "column '" + column + "' is '" + field +
                           "', not a finite number (the run diverged or the file is damaged)");
  return v;
}

namespace {

// Every file of the layout (run_file::kYarpSession, a folder, aside).
const char* kLayoutFiles[] = {
    run_file::kSummary,          run_file::kRunning,        run_file::kConfig,
    run_file::kTrials,           run_file::kTraceFirst,     run_file::kTraceLast,
    run_file::kSpikesFirst,      run_file::kSpikesLast,     run_file::kRealtime,
    run_file::kWeightsPfpcStart, run_file::kWeightsPfpcEnd, run_file::kWeightsMfvnStart,
    run_file::kWeightsMfvnEnd,   run_file::kStateEnd};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Whether a run wrote `entry` (a file of the layout, a figure, its yarp recording, a comparison
// `vorbench compare` put into it by default, or the temporary of an atomic write a killed run
// left, NAME.tmp.PID). Only such entries are removed before a re-run.
bool belongs_to_a_run(const fs::directory_entry& entry) {
  const std::string name = entry.path().filename().string();
  if (entry.is_directory())
    return name == run_file::kYarpSession || name.rfind("compare_vs_", 0) == 0;
  const std::size_t tmp = name.find(".tmp.");
  const std::string base = tmp == std::string::npos ? name : name.substr(0, tmp);
  for (const char* file : kLayoutFiles)
    if (base == file) return true;
  return base == "video.mp4" || ends_with(base, ".png")  // results/plot_run.py, vision/
         || base == "index.html";                        // results/report.py
}

std::string trial_json(const TrialMetrics& s) {
  return "{\"mae_deg_s\": " + json_number(s.mae_deg_s) + ", \"gain\": " + json_number(s.gain) +
         ", \"phase_deg\": " + json_number(s.phase_deg) +
         ", \"cf_rate_hz\": " + json_number(s.cf_rate_hz) + "}";
}

std::string spikes_csv(const std::vector<SpikeEvent>& events) {
  std::ostringstream os;
  os << "t_s,population,neuron\n";
  for (const auto& e : events)
    os << format_number(e.t_ms * 1e-3) << ',' << population_name(e.population) << ',' << e.neuron
       << '\n';
  return os.str();
}

std::string realtime_csv(const SupervisorLog& log) {
  std::ostringstream os;
  os << "wall_s,st_net_minus_rt_ms,level,speed\n";
  for (const auto& s : log.samples)
    os << format_number(s.wall_s) << ',' << format_number(s.gap_ms) << ',' << s.level << ','
       << format_number(s.speed) << '\n';
  return os.str();
}

std::string joined(const char* const* names, int count) {
  std::string s;
  for (int i = 0; i < count; ++i) {
    if (i) s.push_back(',');
    s.append(names[i]);
  }
  return s;
}

}  // namespace

RunFileError::RunFileError(const std::string& file, int line, const std::string& message)
    : std::runtime_error(location(file, line) + ": " + message),
      file_(file),
      line_(line),
      message_(message) {}

std::string json_number(double v) { return std::isfinite(v) ? format_number(v) : "null"; }

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string trials_csv(const std::vector<TrialSummary>& rows, const std::vector<double>* slips,
                       bool motion_columns, bool eye_columns) {
  auto field = [](double v) { return std::isfinite(v) ? format_number(v) : std::string(); };
  const std::size_t components =
      motion_columns && !rows.empty() && rows.front().components.size() > 1
          ? rows.front().components.size()
          : 0;
  std::ostringstream os;
  os << joined(kTrialColumns, kTrialColumnCount) << (slips ? std::string(",") + kSlipColumn : "");
  if (eye_columns) os << ',' << kQuickPhasesColumn << ',' << kEyeLimitColumn;
  if (motion_columns) os << ',' << kSlipRatioColumn;
  for (std::size_t c = 1; c <= components; ++c) os << ",gain_c" << c << ",phase_c" << c << "_deg";
  os << "\n";
  for (size_t n = 0; n < rows.size(); ++n) {
    const auto& r = rows[n];
    os << r.trial << ',' << field(r.mae_deg_s) << ',' << field(r.gain) << ',' << field(r.phase_deg)
       << ',' << field(r.cf_rate_hz) << ',' << field(r.pc_rate_hz) << ',' << field(r.vn_rate_hz)
       << ',' << field(r.mean_pfpc_nS) << ',' << field(r.mean_mfvn_nS);
    if (slips) os << ',' << (n < slips->size() ? field((*slips)[n]) : std::string());
    if (eye_columns) os << ',' << r.quick_phases << ',' << field(r.eye_limit_fraction);
    if (motion_columns) os << ',' << field(r.slip_ratio);
    for (std::size_t c = 0; c < components; ++c)
      os << ',' << (c < r.components.size() ? field(r.components[c].gain) : std::string()) << ','
         << (c < r.components.size() ? field(r.components[c].phase_deg) : std::string());
    os << '\n';
  }
  return os.str();
}

std::string trace_csv(const TrialTrace& t) {
  std::ostringstream os;
  os << joined(kTraceColumns, kTraceColumnCount) << "\n";
  // The network's columns are empty where nothing was measured (an imported session).
  auto network = [](double v) { return std::isfinite(v) ? format_number(v) : std::string(); };
  auto at = [](const std::vector<double>& v, size_t k) {
    return k < v.size() && std::isfinite(v[k]) ? format_number(v[k]) : std::string();
  };
  for (size_t k = 0; k < t.t_s.size(); ++k)
    os << format_number(t.t_s[k]) << ',' << format_number(t.head_vel_deg_s[k]) << ','
       << format_number(t.eye_vel_deg_s[k]) << ',' << format_number(t.error_deg_s[k]) << ','
       << network(t.output_deg_s[k]) << ',' << network(t.io_ag_input[k]) << ','
       << network(t.io_ant_input[k]) << ',' << at(t.eye_pos_deg, k) << ',' << at(t.quick_phase, k)
       << '\n';
  return os.str();
}

TrialMetrics trial_metrics(const TrialSummary& s) {
  return {s.mae_deg_s, s.gain, s.phase_deg, s.cf_rate_hz};
}

const char* run_status_name(RunStatus status) {
  switch (status) {
    case RunStatus::kComplete:
      return "complete";
    case RunStatus::kIncomplete:
      return "incomplete";
    case RunStatus::kFailed:
      return "failed";
    case RunStatus::kInterrupted:
      return "interrupted";
  }
  return "?";
}

std::string motion_json(const HeadMotion& m) {
  std::ostringstream js;
  js << "{\"kind\": " << json_string(motion_kind_name(m.kind))
     << ", \"description\": " << json_string(m.describe());
  double trial_s = NAN;
  try {
    trial_s = m.trial_s();
  } catch (const std::invalid_argument&) {
  }
  const double period_s = m.period_s();
  js << ", \"trial_s\": " << json_number(trial_s)
     << ", \"period_s\": " << json_number(period_s > 0 ? period_s : NAN);
  auto sines = [&](const char* name) {
    js << ", \"" << name << "\": [";
    for (std::size_t i = 0; i < m.sines.size(); ++i)
      js << (i ? ", " : "")
         << "{\"peak_velocity_deg_s\": " << json_number(m.sines[i].peak_velocity_deg_s)
         << ", \"frequency_hz\": " << json_number(m.sines[i].frequency_hz)
         << ", \"phase_deg\": " << json_number(m.sines[i].phase_deg) << "}";
    js << "]";
  };
  switch (m.kind) {
    case MotionKind::kSinusoid:
    case MotionKind::kSumOfSines:
      sines("components");
      break;
    case MotionKind::kTrapezoid:
      js << ", \"segments\": [";
      for (std::size_t i = 0; i < m.segments.size(); ++i)
        js << (i ? ", " : "")
           << "{\"velocity_deg_s\": " << json_number(m.segments[i].velocity_deg_s)
           << ", \"ramp_s\": " << json_number(m.segments[i].ramp_s)
           << ", \"hold_s\": " << json_number(m.segments[i].hold_s) << "}";
      js << "]";
      break;
    case MotionKind::kNoise:
      js << ", \"low_hz\": " << json_number(m.noise.low_hz)
         << ", \"high_hz\": " << json_number(m.noise.high_hz)
         << ", \"rms_velocity_deg_s\": " << json_number(m.noise.rms_velocity_deg_s)
         << ", \"seed\": " << json_string(std::to_string(m.noise.seed))
         << ", \"noise_period_s\": " << json_number(m.noise.period_s)
         << ", \"frequencies\": " << m.sines.size();
      break;
    case MotionKind::kRecorded:
      js << ", \"source\": " << json_string(m.source) << ", \"samples\": " << m.samples.size()
         << ", \"duration_s\": " << json_number(m.samples.empty() ? NAN : m.samples.back().t_s);
      break;
  }
  js << "}";
  return js.str();
}

namespace {

// A JSON value read back into the text json_number / json_string write (for objects summary.json
// passes through, like "motion"): maps in their order, numbers by json_number.
std::string node_json(const YAML::Node& n) {
  std::string out;
  if (n.IsMap()) {
    out = "{";
    bool first = true;
    for (auto it = n.begin(); it != n.end(); ++it) {
      out += (first ? "" : ", ") + json_string(it->first.Scalar()) + ": " + node_json(it->second);
      first = false;
    }
    return out + "}";
  }
  if (n.IsSequence()) {
    out = "[";
    for (std::size_t i = 0; i < n.size(); ++i) out += (i ? ", " : "") + node_json(n[i]);
    return out + "]";
  }
  if (n.IsNull()) return "null";
  const std::string text = n.Scalar();
  if (n.Tag() != "!") {  // a plain scalar: a number or a literal
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (!text.empty() && *end == '\0') return json_number(v);
    if (text == "true" || text == "false") return text;
  }
  return json_string(text);
}

}  // namespace

std::string motion_description(const RunSummary& s) {
  if (s.motion) {
    try {
      const YAML::Node n = YAML::Load(*s.motion);
      if (n.IsMap() && n["description"] && n["description"].IsScalar())
        return n["description"].Scalar();
    } catch (const YAML::Exception&) {
    }
  }
  return s.plane + " sinusoid " + format_number(s.peak_velocity_deg_s, 6) + " deg/s at " +
         format_number(s.frequency_hz, 6) + " Hz";
}

std::string summary_json(const RunSummary& s) {
  std::ostringstream js;
  auto key = [&](const char* name) -> std::ostream& {
    return js << ",\n  " << json_string(name) << ": ";
  };
  js << "{\n  \"schema_version\": " << s.schema_version;
  key("scenario") << json_string(s.scenario);
  key("plane") << json_string(s.plane);
  key("peak_velocity_deg_s") << json_number(s.peak_velocity_deg_s);
  key("frequency_hz") << json_number(s.frequency_hz);
  key("trials") << s.trials;
  key("seed") << (s.seed.empty() ? "null" : s.seed);
  key("backend") << json_string(s.backend);
  key("realtime") << (s.realtime ? "true" : "false");
  if (s.source != "run" || !s.network) {
    key("source") << json_string(s.source);
    key("network") << (s.network ? "true" : "false");
  }
  if (s.error_full_scale_deg_s)
    key("error_full_scale_deg_s") << json_number(*s.error_full_scale_deg_s);
  if (s.decoder_deg_s_per_spike)
    key("decoder_deg_s_per_spike") << json_number(*s.decoder_deg_s_per_spike);
  if (s.first) key("first") << trial_json(*s.first);
  if (s.last) key("last") << trial_json(*s.last);
  if (s.realtime_factor) key("realtime_factor") << json_number(*s.realtime_factor);
  if (s.wall_s) key("wall_s") << json_number(*s.wall_s);
  if (s.contingency_percent) {
    std::string list = "null";
    if (!s.contingency_percent->empty()) {
      list = "[";
      for (std::size_t l = 0; l < s.contingency_percent->size(); ++l)
        list += (l ? ", " : "") + json_number((*s.contingency_percent)[l]);
      list += "]";
    }
    key("contingency_percent") << list;
  }
  if (s.slip_flow_deg_s)
    key("slip_flow_deg_s") << "{\"first\": " << json_number(s.slip_flow_deg_s->first)
                           << ", \"last\": " << json_number(s.slip_flow_deg_s->last) << "}";
  if (s.error_source) key("error_source") << json_string(*s.error_source);
  if (s.steps_within_rt_bounds)
    key("steps_within_rt_bounds") << json_number(*s.steps_within_rt_bounds);
  if (s.rtgap_ms) key("rtgap_ms") << json_number(*s.rtgap_ms);
  if (s.overrides) {
    key("overrides") << "{";
    for (std::size_t i = 0; i < s.overrides->size(); ++i)
      js << (i ? ", " : "") << json_string((*s.overrides)[i].first) << ": "
         << json_string((*s.overrides)[i].second);
    js << "}";
  }
  if (s.imported_from) {
    const ImportedFrom& f = *s.imported_from;
    key("imported_from") << "{\"session\": " << json_string(f.session)
                         << ", \"state\": " << json_string(f.state)
                         << ", \"imu\": " << json_string(f.imu)
                         << ", \"command\": " << json_string(f.command)
                         << ", \"stamp\": " << json_string(f.stamp)
                         << ", \"head_velocity\": " << json_string(f.head_velocity)
                         << ", \"mean_cycle_s\": " << json_number(f.mean_cycle_s) << "}";
  }
  if (s.state)
    key("state") << "{\"loaded_from\": " << json_string(s.state->loaded_from)
                 << ", \"source_run\": " << json_string(s.state->source_run)
                 << ", \"first_trial\": " << s.state->first_trial
                 << ", \"saved\": " << json_string(s.state->saved) << "}";
  if (!s.interrupted_by.empty()) {
    key("status") << json_string("interrupted");
    key("interrupted_by") << json_string(s.interrupted_by);
  }
  if (s.trials_done) key("trials_done") << *s.trials_done;
  if (!s.error.empty()) key("error") << json_string(s.error);
  // Last: the keys before it keep their lines (tools that re-indent summary.json expand it).
  if (s.motion) key("motion") << *s.motion;
  js << "\n}\n";
  return js.str();
}

namespace {

// summary.json's reader: every key's type and range is checked, and a problem names the file,
// the line, the key and what to do about it. JSON's strings are quoted scalars (yaml-cpp's tag
// "!"), its numbers, true/false and null plain ones ("?").
class SummaryReader {
 public:
  SummaryReader(std::string path, YAML::Node root) : path_(std::move(path)), root_(root) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& key,
                         const std::string& what) const {
    throw RunFileError(
        path_, n ? n.Mark().line + 1 : 0,
        "key '" + key + "' " + what +
            ". Fix: rerun the scenario (or import the session again); a summary.json "
            "edited by hand must keep the layout of docs/run-directory.md");
  }
  static std::string text_of(const YAML::Node& n) {
    if (n.IsScalar()) return "'" + n.Scalar() + "'";
    return n.IsMap() ? "an object" : n.IsSequence() ? "a list" : "null";
  }
  static bool is_plain(const YAML::Node& n) { return n.IsScalar() && n.Tag() != "!"; }
  static bool is_string(const YAML::Node& n) { return n.IsScalar() && n.Tag() == "!"; }

  // A number (not null); `range` says what it must be, `ok` checks it.
  template <typename Ok>
  double number(const YAML::Node& n, const std::string& key, const char* range, Ok ok) const {
    double v = NAN;
    if (!is_plain(n) || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
      fail(n, key, "is " + text_of(n) + ", not a finite number (it must be " + range + ")");
    if (!ok(v)) fail(n, key, "is " + n.Scalar() + "; it must be " + range);
    return v;
  }
  // A number or null (NaN).
  template <typename Ok>
  double nullable(const YAML::Node& n, const std::string& key, const char* range, Ok ok) const {
    return n.IsNull() ? NAN : number(n, key, range, ok);
  }
  long long integer(const YAML::Node& n, const std::string& key, const char* range, long long lo,
                    long long hi) const {
    long long v = 0;
    if (!is_plain(n) || !YAML::convert<long long>::decode(n, v))
      fail(n, key, "is " + text_of(n) + ", not an integer (it must be " + range + ")");
    if (v < lo || v > hi) fail(n, key, "is " + n.Scalar() + "; it must be " + range);
    return v;
  }
  std::string string(const YAML::Node& n, const std::string& key) const {
    if (!is_string(n)) fail(n, key, "is " + text_of(n) + ", not a string");
    return n.Scalar();
  }
  bool boolean(const YAML::Node& n, const std::string& key) const {
    if (!is_plain(n) || (n.Scalar() != "true" && n.Scalar() != "false"))
      fail(n, key, "is " + text_of(n) + ", not true or false");
    return n.Scalar() == "true";
  }
  // One of `allowed` (a string).
  std::string one_of(const YAML::Node& n, const std::string& key,
                     std::initializer_list<const char*> allowed) const {
    const std::string v = string(n, key);
    std::string list;
    for (const char* a : allowed) {
      if (v == a) return v;
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    fail(n, key, "is '" + v + "', not one of " + list);
  }
  YAML::Node object(const YAML::Node& n, const std::string& key) const {
    if (!n.IsMap()) fail(n, key, "is " + text_of(n) + ", not an object");
    return n;
  }

 private:
  std::string path_;
  YAML::Node root_;
};

bool non_negative(double v) { return v >= 0; }
bool positive(double v) { return v > 0; }
bool any_value(double) { return true; }

}  // namespace

RunSummary read_summary(const std::string& path) {
  const std::string text = read_whole_file(path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw RunFileError(path, e.mark.line + 1, "not valid JSON (" + e.msg + "); truncated?");
  }
  if (!root.IsMap()) throw RunFileError(path, 0, "expected a JSON object");
  const SummaryReader in(path, root);
  auto need = [&](const char* key) {
    const YAML::Node n = root[key];
    if (!n || n.IsNull())
      throw RunFileError(path, 0,
                         std::string("missing key '") + key +
                             "' (a run that failed early, or not a vorbench run)");
    return n;
  };
  RunSummary s;
  try {
    // Any version >= 1 is read (compare refuses one other than kRunSchemaVersion unless forced).
    s.schema_version =
        static_cast<int>(in.integer(need("schema_version"), "schema_version",
                                    "an integer >= 1 (this vorbench writes 1)", 1, 1000000));
    if (root["error"] && !root["error"].IsNull()) s.error = in.string(root["error"], "error");
    s.scenario = in.string(need("scenario"), "scenario");
    if (s.scenario.empty()) in.fail(root["scenario"], "scenario", "is empty (the scenario's name)");
    if (!s.error.empty() && !root["plane"])
      throw RunFileError(path, 0, "the run failed (" + s.error + ") before it finished");
    s.plane = in.one_of(need("plane"), "plane", {"horizontal", "vertical"});
    s.peak_velocity_deg_s = in.number(need("peak_velocity_deg_s"), "peak_velocity_deg_s",
                                      "> 0 (deg/s, the head's peak velocity)", positive);
    s.frequency_hz = in.number(need("frequency_hz"), "frequency_hz",
                               "in (0, 5] (Hz, the head motion's frequency)",
                               [](double v) { return v > 0 && v <= 5; });
    s.trials = static_cast<int>(in.integer(need("trials"), "trials",
                                           "an integer >= 1 (the trials the run was asked for)", 1,
                                           100000000));
    if (root["backend"]) s.backend = in.string(root["backend"], "backend");
    if (const YAML::Node n = root["seed"]; n && !n.IsNull()) {
      const std::string seed = n.IsScalar() ? n.Scalar() : "";
      bool ok = SummaryReader::is_plain(n) && !seed.empty() && seed.size() <= 20 &&
                seed.find_first_not_of("0123456789") == std::string::npos;
      if (ok && seed.size() == 20) ok = seed <= "18446744073709551615";
      if (!ok)
        in.fail(n, "seed",
                "is " + SummaryReader::text_of(n) +
                    ", not an unsigned 64-bit integer (or null: no seed)");
      s.seed = seed;
    }
    if (root["source"]) s.source = in.one_of(root["source"], "source", {"run", "yarpdatadumper"});
    if (root["network"]) s.network = in.boolean(root["network"], "network");
    if (root["realtime"]) s.realtime = in.boolean(root["realtime"], "realtime");
    if (const YAML::Node n = root["status"])  // written for interrupted runs; checked if there
      in.one_of(n, "status", {"complete", "incomplete", "interrupted", "failed"});
    // The optional keys: absent stays absent; null is NaN (or an empty list).
    auto optional = [&](const char* key, const char* range, auto ok) -> std::optional<double> {
      const YAML::Node n = root[key];
      if (!n) return std::nullopt;
      return in.nullable(n, key, range, ok);
    };
    s.error_full_scale_deg_s = optional("error_full_scale_deg_s", "> 0 (deg/s)", positive);
    s.decoder_deg_s_per_spike = optional("decoder_deg_s_per_spike", "> 0", positive);
    for (auto [key, metrics] : {std::pair{"first", &s.first}, std::pair{"last", &s.last}}) {
      const YAML::Node n = root[key];
      if (!n) continue;
      in.object(n, key);
      auto field = [&](const char* name, const char* range, auto ok) {
        const std::string k = std::string(key) + "." + name;
        if (!n[name]) in.fail(n, k, "is missing");
        return in.nullable(n[name], k, range, ok);
      };
      *metrics = TrialMetrics{field("mae_deg_s", ">= 0 (deg/s) or null", non_negative),
                              field("gain", ">= 0 or null", non_negative),
                              field("phase_deg", "a number (deg) or null", any_value),
                              field("cf_rate_hz", ">= 0 (Hz) or null", non_negative)};
    }
    s.realtime_factor = optional("realtime_factor", "> 0 or null", positive);
    s.wall_s = optional("wall_s", ">= 0 (s) or null", non_negative);
    if (const YAML::Node n = root["contingency_percent"]) {
      s.contingency_percent.emplace();
      if (!n.IsNull()) {
        if (!n.IsSequence())
          in.fail(n, "contingency_percent", "is " + SummaryReader::text_of(n) + ", not a list");
        for (std::size_t i = 0; i < n.size(); ++i)
          s.contingency_percent->push_back(
              in.number(n[i], "contingency_percent[" + std::to_string(i) + "]",
                        "a percentage in [0, 100]", [](double v) { return v >= 0 && v <= 100; }));
      }
    }
    if (const YAML::Node n = root["slip_flow_deg_s"]) {
      in.object(n, "slip_flow_deg_s");
      auto field = [&](const char* name) {
        const std::string k = std::string("slip_flow_deg_s.") + name;
        if (!n[name]) in.fail(n, k, "is missing");
        return in.nullable(n[name], k, ">= 0 (deg/s) or null", non_negative);
      };
      s.slip_flow_deg_s = SlipFlow{field("first"), field("last")};
    }
    if (root["error_source"]) s.error_source = in.string(root["error_source"], "error_source");
    s.steps_within_rt_bounds = optional("steps_within_rt_bounds", "a fraction in [0, 1] or null",
                                        [](double v) { return v >= 0 && v <= 1; });
    s.rtgap_ms = optional("rtgap_ms", "> 0 (ms) or null", positive);
    if (const YAML::Node n = root["overrides"]) {
      in.object(n, "overrides");
      s.overrides.emplace();
      for (auto it = n.begin(); it != n.end(); ++it) {
        const std::string k = it->first.as<std::string>();
        s.overrides->emplace_back(k, in.string(it->second, "overrides." + k));
      }
    }
    if (const YAML::Node n = root["motion"]) {
      in.object(n, "motion");
      s.motion = node_json(n);
    }
    if (const YAML::Node n = root["imported_from"]) {
      in.object(n, "imported_from");
      auto text = [&](const char* key) {
        return n[key] ? in.string(n[key], std::string("imported_from.") + key) : "";
      };
      s.imported_from = ImportedFrom{
          text("session"),
          text("state"),
          text("imu"),
          text("command"),
          text("stamp"),
          text("head_velocity"),
          n["mean_cycle_s"] ? in.nullable(n["mean_cycle_s"], "imported_from.mean_cycle_s",
                                          "> 0 (s) or null", positive)
                            : NAN};
    }
    if (const YAML::Node n = root["state"]) {
      in.object(n, "state");
      auto text = [&](const char* key) {
        return n[key] ? in.string(n[key], std::string("state.") + key) : "";
      };
      StateProvenance p{text("loaded_from"), text("source_run"), 1, text("saved")};
      if (n["first_trial"])
        p.first_trial = static_cast<int>(
            in.integer(n["first_trial"], "state.first_trial", "an integer >= 1", 1, 2000000000));
      s.state = p;
    }
    if (const YAML::Node n = root["trials_done"])
      s.trials_done = static_cast<int>(in.integer(
          n, "trials_done",
          ("an integer in 0..trials (0.." + std::to_string(s.trials) + ")").c_str(), 0, s.trials));
    if (const YAML::Node n = root["status"]; n && in.string(n, "status") == "interrupted") {
      s.interrupted_by =
          root["interrupted_by"] ? in.string(root["interrupted_by"], "interrupted_by") : "";
      if (s.interrupted_by.empty()) s.interrupted_by = "a signal";
    }
  } catch (const YAML::Exception& e) {
    throw RunFileError(path, e.mark.line + 1, "a value has the wrong type (" + e.msg + ")");
  }
  return s;
}

std::vector<TrialRow> read_trials(const std::string& path, bool* has_slip_column) {
  const auto lines = read_csv_lines(path);
  const auto header = split_csv(lines[0]);
  const std::string expected = joined(kTrialColumns, kTrialColumnCount);
  bool ok = header.size() >= kTrialColumnCount;
  for (int i = 0; ok && i < kTrialColumnCount; ++i) ok = header[i] == kTrialColumns[i];
  // After the fixed columns: [slip_flow_deg_s] [slip_ratio [gain_c1,phase_c1_deg,...]].
  std::size_t next = kTrialColumnCount;
  const bool slip = ok && next < header.size() && header[next] == kSlipColumn;
  if (slip) ++next;
  const bool eye = ok && next + 1 < header.size() && header[next] == kQuickPhasesColumn &&
                   header[next + 1] == kEyeLimitColumn;
  const std::size_t eye_at = next;
  if (eye) next += 2;
  const bool ratio = ok && next < header.size() && header[next] == kSlipRatioColumn;
  const std::size_t ratio_at = next;
  if (ratio) ++next;
  std::size_t components = 0;
  while (ok && ratio && next + 1 < header.size() &&
         header[next] == "gain_c" + std::to_string(components + 1) &&
         header[next + 1] == "phase_c" + std::to_string(components + 1) + "_deg") {
    ++components;
    next += 2;
  }
  if (ok && next != header.size()) ok = false;
  if (!ok)
    throw RunFileError(path, 1,
                       "header is '" + lines[0] + "', expected '" + expected + "[," + kSlipColumn +
                           "][," + kQuickPhasesColumn + "," + kEyeLimitColumn + "][," +
                           kSlipRatioColumn + "[,gain_c1,phase_c1_deg,...]]'");
  if (lines.size() < 2) throw RunFileError(path, 0, "no trials after the header (truncated)");
  std::vector<TrialRow> rows;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    const auto f = csv_row(path, lines, i, header.size());
    TrialRow r;
    const double trial = parse_csv_number(f[0], path, line, "trial", false);
    r.trial = static_cast<int>(trial);
    // A run continued from a saved state (--load-state) goes on from its source's trials.
    const double expected = rows.empty() ? std::max(1.0, std::floor(trial)) : rows.back().trial + 1;
    if (trial != expected)
      throw RunFileError(
          path, line,
          "trial is " + f[0] + ", expected " + format_number(expected) +
              " (trial numbers count up by one from 1, or from a loaded state's first trial)");
    // The VOR metrics are always measured; network columns are empty for recorded sessions.
    double* network[] = {&r.cf_rate_hz, &r.pc_rate_hz, &r.vn_rate_hz, &r.mean_pfpc_nS,
                         &r.mean_mfvn_nS};
    r.mae_deg_s = parse_csv_number(f[1], path, line, kTrialColumns[1], false);
    r.gain = parse_csv_number(f[2], path, line, kTrialColumns[2], false);
    r.phase_deg = parse_csv_number(f[3], path, line, kTrialColumns[3], false);
    for (int c = 0; c < 5; ++c)
      *network[c] = parse_csv_number(f[4 + c], path, line, kTrialColumns[4 + c], true);
    if (slip) r.slip_flow_deg_s = parse_csv_number(f[9], path, line, kSlipColumn, true);
    if (eye) {
      r.quick_phases = parse_csv_number(f[eye_at], path, line, kQuickPhasesColumn, false);
      r.eye_limit_fraction = parse_csv_number(f[eye_at + 1], path, line, kEyeLimitColumn, false);
    }
    if (ratio) r.slip_ratio = parse_csv_number(f[ratio_at], path, line, kSlipRatioColumn, false);
    for (std::size_t c = 0; c < components; ++c)
      r.components.emplace_back(parse_csv_number(f[ratio_at + 1 + 2 * c], path, line,
                                                 header[ratio_at + 1 + 2 * c], false),
                                parse_csv_number(f[ratio_at + 2 + 2 * c], path, line,
                                                 header[ratio_at + 2 + 2 * c], false));
    rows.push_back(r);
  }
  if (has_slip_column) *has_slip_column = slip;
  return rows;
}

TrialTrace read_trace(const std::string& path) {
  const auto lines = read_csv_lines(path);
  const std::string expected = joined(kTraceColumns, kTraceColumnCount);
  const std::string expected_v1 = joined(kTraceColumns, kTraceColumnCountV1);
  if (lines[0] != expected && lines[0] != expected_v1)
    throw RunFileError(path, 1, "header is '" + lines[0] + "', expected '" + expected + "'");
  const std::size_t n_columns = lines[0] == expected ? kTraceColumnCount : kTraceColumnCountV1;
  if (lines.size() < 3) throw RunFileError(path, 0, "fewer than two samples (truncated)");
  TrialTrace t;
  std::vector<double>* columns[] = {&t.t_s,          &t.head_vel_deg_s, &t.eye_vel_deg_s,
                                    &t.error_deg_s,  &t.output_deg_s,   &t.io_ag_input,
                                    &t.io_ant_input, &t.eye_pos_deg,    &t.quick_phase};
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    const auto f = csv_row(path, lines, i, n_columns);
    for (std::size_t c = 0; c < n_columns; ++c)
      columns[c]->push_back(parse_csv_number(f[c], path, line, kTraceColumns[c], c >= 4));
    if (t.t_s.size() > 1 && t.t_s.back() <= t.t_s[t.t_s.size() - 2])
      throw RunFileError(path, line, "t_s must increase from row to row");
  }
  return t;
}

std::vector<SpikeRow> read_spikes(const std::string& path, const NetworkParams& network) {
  const NetworkParams params = network.scaled();  // the sizes at network.scale
  const auto lines = read_csv_lines(path);
  if (lines[0] != "t_s,population,neuron")
    throw RunFileError(path, 1, "header is '" + lines[0] + "', expected 't_s,population,neuron'");
  const int groups = 2 * params.cells_per_group;  // PC, IO and VN: agonist and antagonist
  const std::pair<Population, int> sizes[] = {{Population::kMf, params.mf.fibres},
                                              {Population::kGc, params.gc.cells},
                                              {Population::kPc, groups},
                                              {Population::kIo, groups},
                                              {Population::kVn, groups}};
  std::vector<SpikeRow> events;
  events.reserve(lines.size() - 1);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    const auto f = csv_row(path, lines, i, 3);
    const double t_s = parse_csv_number(f[0], path, line, "t_s", false);
    const auto* found = std::find_if(std::begin(sizes), std::end(sizes), [&](const auto& p) {
      return f[1] == population_name(p.first);
    });
    if (found == std::end(sizes))
      throw RunFileError(path, line,
                         "unknown population '" + f[1] + "', expected MF, GC, PC, IO or VN");
    const double neuron = parse_csv_number(f[2], path, line, "neuron", false);
    if (neuron < 0 || neuron >= found->second || neuron != std::floor(neuron))
      throw RunFileError(
          path, line,
          f[1] + " neuron '" + f[2] + "' outside 0.." + std::to_string(found->second - 1));
    events.push_back({t_s, found->first, static_cast<int>(neuron)});
  }
  return events;
}

std::vector<SupervisorLog::Sample> read_realtime(const std::string& path) {
  const auto lines = read_csv_lines(path);
  const std::string header = "wall_s,st_net_minus_rt_ms,level,speed";
  if (lines[0] != header)
    throw RunFileError(path, 1, "header is '" + lines[0] + "', expected '" + header + "'");
  std::vector<SupervisorLog::Sample> samples;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    const auto f = csv_row(path, lines, i, 4);
    SupervisorLog::Sample s{};
    s.wall_s = parse_csv_number(f[0], path, line, "wall_s", false);
    s.gap_ms = parse_csv_number(f[1], path, line, "st_net_minus_rt_ms", false);
    const double level = parse_csv_number(f[2], path, line, "level", false);
    if (level < 0 || level > 4 || level != std::floor(level))
      throw RunFileError(path, line, "column 'level' is '" + f[2] + "', expected 0..4");
    s.level = static_cast<int>(level);
    s.speed = parse_csv_number(f[3], path, line, "speed", false);
    if (!samples.empty() && s.wall_s < samples.back().wall_s)
      throw RunFileError(path, line, "wall_s must not decrease from row to row");
    samples.push_back(s);
  }
  return samples;
}

WeightMatrix read_npy(const std::string& path) {
  const std::string bytes = read_whole_file(path);
  auto bad = [&](const std::string& why) {
    return RunFileError(path, 0, "not a readable .npy weight matrix: " + why + " (truncated?)");
  };
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) throw bad("no NUMPY magic");
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) |
                 (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw bad("short header");
    for (int i = 0; i < 4; ++i)
      header_len |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    offset = 12;
  } else {
    throw bad("format version " + std::to_string(major));
  }
  if (offset + header_len > bytes.size()) throw bad("header runs past the end");
  const std::string header = bytes.substr(offset, header_len);
  const bool f4 = header.find("'descr': '<f4'") != std::string::npos;
  const bool f8 = header.find("'descr': '<f8'") != std::string::npos;
  if (!f4 && !f8) throw bad("dtype is not little-endian float32/float64 (header " + header + ")");
  if (header.find("'fortran_order': False") == std::string::npos) throw bad("not in C order");
  const std::size_t shape_at = header.find("'shape': (");
  if (shape_at == std::string::npos) throw bad("no shape");
  WeightMatrix m;
  if (std::sscanf(header.c_str() + shape_at, "'shape': (%zu, %zu)", &m.rows, &m.cols) != 2)
    throw bad("shape is not two-dimensional");
  if (m.rows == 0 || m.cols == 0)
    throw bad("shape " + std::to_string(m.rows) + " x " + std::to_string(m.cols) +
              " has no weights (a run writes GC x PC and MF x VN matrices)");
  const std::size_t data_at = offset + header_len;
  const std::size_t item = f4 ? 4 : 8;
  // rows x cols x item must not wrap: a declared shape larger than any file is refused here.
  if (m.rows > bytes.size() / m.cols / item)
    throw bad("shape " + std::to_string(m.rows) + " x " + std::to_string(m.cols) +
              " does not fit in the file's " + std::to_string(bytes.size()) + " bytes");
  const std::size_t count = m.rows * m.cols;
  if (bytes.size() - data_at != count * item)
    throw bad(std::to_string(bytes.size() - data_at) + " data bytes for a " +
              std::to_string(m.rows) + " x " + std::to_string(m.cols) + " matrix");
  m.values.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    double v;
    if (f4) {
      float x;
      std::memcpy(&x, bytes.data() + data_at + i * 4, 4);
      v = x;
    } else {
      std::memcpy(&v, bytes.data() + data_at + i * 8, 8);
    }
    if (!std::isfinite(v))
      throw RunFileError(path, 0,
                         "weight " + std::to_string(i / m.cols) + "," + std::to_string(i % m.cols) +
                             " is not a finite number (the run diverged or the file is damaged)");
    m.values[i] = static_cast<float>(v);
  }
  return m;
}

RunSummary read_run_summary(const std::string& dir, RunStatus* status) {
  const fs::path summary = fs::path(dir) / run_file::kSummary;
  const fs::path running = fs::path(dir) / run_file::kRunning;
  const bool incomplete = fs::exists(running);
  RunSummary s = read_summary((incomplete && !fs::exists(summary) ? running : summary).string());
  if (status)
    *status = incomplete                  ? RunStatus::kIncomplete
              : !s.interrupted_by.empty() ? RunStatus::kInterrupted
              : s.error.empty()           ? RunStatus::kComplete
                                          : RunStatus::kFailed;
  return s;
}

RunData read_run(const std::string& dir) {
  if (!fs::is_directory(dir))
    throw RunFileError(dir, 0, "not a directory (give a run directory written by `vorbench run`)");
  auto path = [&](const char* file) { return (fs::path(dir) / file).string(); };
  RunData r;
  r.dir = dir;
  r.summary = read_run_summary(dir, &r.status);
  // Another schema version is read as far as it goes; compare refuses it unless forced.
  if (r.summary.schema_version != kRunSchemaVersion)
    r.notes.push_back(path(run_file::kSummary) + ": schema_version " +
                      std::to_string(r.summary.schema_version) + ", this vorbench writes " +
                      std::to_string(kRunSchemaVersion));
  if (r.status == RunStatus::kIncomplete)
    r.notes.push_back(path(run_file::kRunning) +
                      ": the run is incomplete (still being written, or interrupted); what it "
                      "wrote so far is read");
  if (r.status == RunStatus::kFailed)
    r.notes.push_back(path(run_file::kSummary) + ": the run failed (" + r.summary.error +
                      "); what it wrote before is read");
  if (r.status == RunStatus::kInterrupted)
    r.notes.push_back(path(run_file::kSummary) + ": the run was interrupted by " +
                      r.summary.interrupted_by + " after " +
                      std::to_string(r.summary.trials_done.value_or(0)) +
                      " trials; what it wrote before is read");
  // A complete run has every file; an unfinished one whatever it got to.
  auto present = [&](const char* file) {
    if (r.status == RunStatus::kComplete || fs::exists(path(file))) return true;
    r.notes.push_back(path(file) + ": missing (the run did not get that far)");
    return false;
  };
  if (present(run_file::kTrials)) {
    r.trials = read_trials(path(run_file::kTrials), &r.has_slip_column);
    if (static_cast<int>(r.trials.size()) != r.summary.trials)
      r.notes.push_back(path(run_file::kTrials) + ": " + std::to_string(r.trials.size()) +
                        " trials (last at line " + std::to_string(r.trials.size() + 1) +
                        "), but summary.json says " + std::to_string(r.summary.trials) +
                        ": the run was cut short");
  }
  if (present(run_file::kTraceFirst)) r.trace_first = read_trace(path(run_file::kTraceFirst));
  if (present(run_file::kTraceLast)) r.trace_last = read_trace(path(run_file::kTraceLast));
  if (r.summary.network) {
    if (present(run_file::kWeightsPfpcStart))
      r.pfpc_start = read_npy(path(run_file::kWeightsPfpcStart));
    if (present(run_file::kWeightsPfpcEnd)) r.pfpc_end = read_npy(path(run_file::kWeightsPfpcEnd));
    if (present(run_file::kWeightsMfvnStart))
      r.mfvn_start = read_npy(path(run_file::kWeightsMfvnStart));
    if (present(run_file::kWeightsMfvnEnd)) r.mfvn_end = read_npy(path(run_file::kWeightsMfvnEnd));
  }
  return r;
}

namespace {

bool is_temporary(const std::string& name) { return name.find(".tmp.") != std::string::npos; }

// What a directory's run is, for the refusal: "a complete run of h30 (300 trials, seed 1)".
std::string describe_run(const std::string& dir) {
  RunStatus status;
  try {
    const RunSummary s = read_run_summary(dir, &status);
    std::string what =
        std::string(status == RunStatus::kIncomplete || status == RunStatus::kInterrupted ? "an "
                                                                                          : "a ") +
        run_status_name(status) + " run of " + s.scenario + " (" + std::to_string(s.trials) +
        " trials, seed " + (s.seed.empty() ? "none" : s.seed);
    if (status == RunStatus::kFailed || status == RunStatus::kInterrupted)
      what += ", " + std::to_string(s.trials_done.value_or(0)) + " done";
    return what + ")";
  } catch (const std::exception&) {
    return "the files of a run (no readable summary.json or RUNNING)";
  }
}

}  // namespace

int claim_dir_lock(const std::string& dir) {
  const std::string lock = (fs::path(dir) / kRunLockFile).string();
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0)
    throw RunFileError(lock, 0,
                       std::string("cannot be created (") + std::strerror(errno) +
                           "). Fix: check that the folder is writable, or give another --out");
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    // The holder writes its pid right after it takes the lock: wait a little for it.
    std::string pid;
    for (int attempt = 0; attempt < 50 && pid.empty(); ++attempt) {
      char buf[32] = {};
      const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
      if (n > 0) pid.assign(buf, static_cast<std::size_t>(n));
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      if (pid.empty()) ::usleep(20 * 1000);
    }
    ::close(fd);
    if (error != EWOULDBLOCK)
      throw RunFileError(lock, 0, std::string("cannot be locked (") + std::strerror(error) + ")");
    throw RunFileError(dir, 0,
                       "is being written by another vorbench (pid " +
                           (pid.empty() ? std::string("unknown") : pid) +
                           "). Fix: wait for it or give another --out");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 ||
      ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    // The pid is only for the other writer's message; the lock holds without it.
  }
  return fd;
}

DirLock::DirLock(const std::string& dir) {
  fs::create_directories(dir);
  fd_ = claim_dir_lock(dir);
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);
}

RunDirWriter::RunDirWriter(std::string dir, const RunSummary& start, bool force)
    : dir_(std::move(dir)) {
  std::error_code ec;
  if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec))
    throw RunFileError(dir_, 0, "is a file, not a run directory. Fix: give another --out");
  fs::create_directories(dir_);
  // A folder that is not a run's gets nothing, not even the lock file (checked again under the
  // lock).
  auto refuse_foreign = [&] {
    std::string foreign;
    for (const auto& entry : fs::directory_iterator(dir_))
      if (entry.path().filename() != kRunLockFile && !belongs_to_a_run(entry))
        foreign += (foreign.empty() ? "" : ", ") + entry.path().filename().string();
    if (!foreign.empty())
      throw RunFileError(dir_, 0,
                         "holds files that are not a run's (" + foreign +
                             "): not a run directory, so nothing was written there. Fix: give "
                             "another --out (a new or empty folder, or an earlier run's "
                             "directory with --force)");
  };
  refuse_foreign();
  // The lock first: nothing is cleared while another writer may be at work.
  lock_fd_ = claim_dir_lock(dir_);
  try {
    refuse_foreign();
    std::vector<fs::path> previous, temporaries;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (name == kRunLockFile) continue;
      if (is_temporary(name) && !entry.is_directory())
        temporaries.push_back(entry.path());
      else
        previous.push_back(entry.path());
    }
    if (!previous.empty() && !force)
      throw RunFileError(
          dir_, 0,
          "holds " + describe_run(dir_) + ". Fix: give another --out, or --force to replace it");
    // The previous run's files go before anything is written: old and new never mix. Its
    // summary.json and RUNNING first: killed while clearing, the directory no longer claims to
    // hold that run (it holds files of a run, which the next run clears with --force).
    std::stable_partition(previous.begin(), previous.end(), [](const fs::path& p) {
      return p.filename() == run_file::kSummary || p.filename() == run_file::kRunning;
    });
    for (const auto& p : temporaries) fs::remove(p);
    for (const auto& p : previous) fs::remove_all(p);
    write_file_atomically(path(run_file::kRunning), summary_json(start));
  } catch (...) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw;
  }
}

bool run_dir_locked(const std::string& dir) {
  const std::string lock = (fs::path(dir) / kRunLockFile).string();
  const int fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;  // no lock file: no writer ever claimed it
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // releases the shared lock taken when it was free
  return held;
}

RunDirWriter::~RunDirWriter() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

std::string RunDirWriter::path(const char* file) const { return (fs::path(dir_) / file).string(); }

void RunDirWriter::write_config(const std::string& yaml) const {
  write_file_atomically(path(run_file::kConfig), yaml);
}

void RunDirWriter::write_trials(const std::vector<TrialSummary>& rows,
                                const std::vector<double>* slips, bool motion_columns,
                                bool eye_columns) const {
  write_file_atomically(path(run_file::kTrials),
                        trials_csv(rows, slips, motion_columns, eye_columns));
}

void RunDirWriter::write_trace(const char* file, const TrialTrace& trace) const {
  write_file_atomically(path(file), trace_csv(trace));
}

void RunDirWriter::write_spikes(const char* file, const std::vector<SpikeEvent>& events) const {
  write_file_atomically(path(file), spikes_csv(events));
}

void RunDirWriter::write_realtime(const SupervisorLog& log) const {
  write_file_atomically(path(run_file::kRealtime), realtime_csv(log));
}

void RunDirWriter::finish(const RunSummary& summary) const {
  write_file_atomically(path(run_file::kSummary), summary_json(summary));
  fs::remove(path(run_file::kRunning));
}

}  // namespace vorbench::experiment
