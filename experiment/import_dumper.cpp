#include "experiment/import_dumper.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "experiment/run.h"
#include "experiment/run_dir.h"
#include "experiment/scenario.h"
#include "robot/datadumper.h"
#include "robot/icub_head.h"
#include "robot/imu_message.h"

namespace vorbench::experiment {

namespace fs = std::filesystem;
using robot::DumperEntry;
using robot::DumperError;
using robot::DumperLog;

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// What a port folder records, by the source its info.log names (else by the folder's name).
std::string port_kind(const std::string& dir) {
  std::string source = fs::path(dir).lexically_normal().string();
  try {
    const DumperLog log = robot::read_dumper_folder(dir);
    if (!log.sources.empty()) source = log.sources.front();
  } catch (const DumperError&) {
    // classified by its name; reading it for real reports the problem
  }
  for (char& c : source)
    if (c == '_') c = ':';
  if (ends_with(source, "/head/state:o") || ends_with(source, "head/state:o")) return "state";
  if (ends_with(source, "/inertials/measures:o") || ends_with(source, "/inertial")) return "imu";
  if (ends_with(source, "/head/command:o") || ends_with(source, "/head/command:i"))
    return "command";
  return "";
}

struct Series {
  std::vector<double> t_s;
  std::vector<std::array<double, 6>> values;  // joints, or gyro in [0..2]
  std::vector<bool> gap_after;                // a gap in the stamps between sample j and j + 1
};

// A gap in a recording's time stamps: from one line's stamp to the next's.
struct Gap {
  double from_s = 0, to_s = 0;
  std::string where;  // "data.log:LINE"
};

// A gap is a forward step of the stamps longer than kGapPeriods median sample intervals and
// kMinGap_s; a step back longer than that is a damaged stamp.
constexpr double kGapPeriods = 5.0;
constexpr double kMinGap_s = 0.1;

// The time of an entry on the chosen clock.
double entry_time(const DumperEntry& e, bool tx, const std::string& data_log) {
  const double t = tx ? e.tx_s : e.rx_s;
  if (!std::isfinite(t))
    throw DumperError(data_log, e.line,
                      std::string("the line carries no ") + (tx ? "tx" : "rx") +
                          " stamp; import with --stamp " + (tx ? "rx" : "tx"));
  return t;
}

double number(const robot::Value& v, const std::string& data_log, int line, const char* what) {
  if (!v.is_number())
    throw DumperError(data_log, line,
                      std::string(what) + " is '" + robot::to_text({v}) + "', not a number");
  const double x = v.as_double(what);
  if (!std::isfinite(x))
    throw DumperError(data_log, line, std::string(what) + " is not a finite number");
  return x;
}

// The stamps of a data.log in file order: a stamp that jumps away from its neighbours (or back
// in time by more than a gap) is an error naming the line; a forward gap is a note and (unless
// `gaps` is null: a stream trials are not measured from) a Gap.
void check_stamps(const DumperLog& log, bool tx, const std::string& data_log,
                  std::vector<Gap>* gaps, std::vector<std::string>* notes) {
  const auto& e = log.entries;
  std::vector<double> t;
  for (const DumperEntry& x : e) t.push_back(entry_time(x, tx, data_log));
  std::vector<double> steps;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] > t[i - 1]) steps.push_back(t[i] - t[i - 1]);
  if (steps.empty()) return;
  std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2), steps.end());
  const double median = steps[steps.size() / 2];
  const double limit = std::max(kGapPeriods * median, kMinGap_s);
  const std::string fix = "; fix or delete the damaged line and import again";
  auto at = [&](std::size_t i) {
    return "line " + std::to_string(e[i].line) + " (" + format_number(t[i], 16) + " s)";
  };
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double step = t[i] - t[i - 1];
    const bool back_next = i + 1 < t.size() && t[i + 1] - t[i] < -limit;
    if (step > limit && (back_next || i + 1 == t.size()))
      throw DumperError(data_log, e[i].line,
                        std::string(tx ? "tx" : "rx") + " time stamp " + format_number(t[i], 16) +
                            " jumps " + format_number(step) + " s from " + at(i - 1) +
                            (back_next ? " and back at " + at(i + 1) : " at the last line") +
                            ": out of the session's time line, a damaged stamp" + fix);
    if (step < -limit)
      throw DumperError(data_log, e[i].line,
                        std::string(tx ? "tx" : "rx") + " time stamp " + format_number(t[i], 16) +
                            " goes back " + format_number(-step) + " s from " + at(i - 1) +
                            ": the stamps jump (a damaged stamp on one of the two lines)" + fix);
    if (step > limit) {
      if (gaps) gaps->push_back({t[i - 1], t[i], data_log + ":" + std::to_string(e[i].line)});
      notes->push_back(data_log + ":" + std::to_string(e[i].line) + ": GAP of " +
                       format_number(step) + " s in the time stamps (from " + at(i - 1) +
                       "; more than " + format_number(kGapPeriods) + " sample intervals of " +
                       format_number(median) + " s and " + format_number(kMinGap_s) +
                       " s): the recording paused or lost messages; " +
                       (gaps ? "no trial spans it"
                             : "the commands are not what trials are measured from, so the "
                               "trials around it are kept"));
    }
  }
}

// Entries in time order; a line whose time does not advance is left out (and counted).
template <typename Parse>
Series read_series(const DumperLog& log, bool tx, Parse parse, std::vector<Gap>* gaps,
                   std::vector<std::string>* notes) {
  const std::string data_log = (fs::path(log.dir) / "data.log").string();
  // A bad line is said first, then the time line is checked.
  std::vector<std::array<double, 6>> values;
  for (const DumperEntry& e : log.entries) values.push_back(parse(e, data_log));
  std::vector<Gap> own;
  check_stamps(log, tx, data_log, gaps ? &own : nullptr, notes);
  Series s;
  int dropped = 0, first_dropped = 0;
  std::size_t next_gap = 0;
  for (std::size_t i = 0; i < log.entries.size(); ++i) {
    const DumperEntry& e = log.entries[i];
    const double t = entry_time(e, tx, data_log);
    const auto& v = values[i];
    if (!s.t_s.empty() && t <= s.t_s.back()) {
      if (dropped++ == 0) first_dropped = e.line;
      continue;
    }
    const bool gap = next_gap < own.size() && t >= own[next_gap].to_s && !s.t_s.empty();
    if (gap) {
      s.gap_after.back() = true;
      ++next_gap;
    }
    s.t_s.push_back(t);
    s.values.push_back(v);
    s.gap_after.push_back(false);
  }
  if (gaps) gaps->insert(gaps->end(), own.begin(), own.end());
  if (dropped)
    notes->push_back(data_log + ": " + std::to_string(dropped) +
                     " lines whose time stamp does not advance were left out (first at line " +
                     std::to_string(first_dropped) + ")");
  if (s.t_s.size() < 3) throw DumperError(data_log, 0, "fewer than three messages in time order");
  return s;
}

// No head joint turns further than this (deg): a value beyond it is not a joint position.
constexpr double kMaxJoint_deg = 360.0;

std::array<double, 6> parse_state(const DumperEntry& e, const std::string& data_log) {
  const std::string stamp_hint =
      " (is a time stamp read as a joint value? info.log's Stamp line must say which stamps each "
      "line carries: tx, rx or tx+rx)";
  if (e.content.size() != static_cast<std::size_t>(robot::kHeadAxes))
    throw DumperError(
        data_log, e.line,
        "holds " + std::to_string(e.content.size()) +
            " values; a head state:o message has exactly the 6 joint positions (deg)" +
            (e.content.size() > static_cast<std::size_t>(robot::kHeadAxes) ? stamp_hint : ""));
  std::array<double, 6> q{};
  for (int j = 0; j < robot::kHeadAxes; ++j) {
    q[j] = number(e.content[j], data_log, e.line, robot::kHeadJointNames[j]);
    if (std::fabs(q[j]) > kMaxJoint_deg)
      throw DumperError(data_log, e.line,
                        std::string(robot::kHeadJointNames[j]) + " is " + format_number(q[j]) +
                            " deg, outside any joint's range (|q| <= " +
                            format_number(kMaxJoint_deg) + " deg)" + stamp_hint);
  }
  return q;
}

std::array<double, 6> parse_imu(const DumperEntry& e, const std::string& data_log) {
  std::string why;
  const auto gyro = robot::imu_gyro_deg_s(e.content, &why);
  if (!gyro) throw DumperError(data_log, e.line, why);
  return {(*gyro)[0], (*gyro)[1], (*gyro)[2], 0.0, 0.0, 0.0};
}

std::array<double, 6> parse_command(const DumperEntry& e, const std::string& data_log) {
  // ([vmos]) (v0 .. v5): the velocities of the six joints.
  if (e.content.size() != 2 || !e.content[0].is_list() || e.content[0].list.empty() ||
      !e.content[0].list[0].is_vocab("vmos") || !e.content[1].is_list() ||
      e.content[1].list.size() != static_cast<std::size_t>(robot::kHeadAxes))
    throw DumperError(data_log, e.line, "not a ([vmos]) (6 velocities) command");
  std::array<double, 6> v{};
  for (int j = 0; j < robot::kHeadAxes; ++j)
    v[j] = number(e.content[1].list[j], data_log, e.line, "commanded velocity");
  return v;
}

double interpolate(const std::vector<double>& t, const std::vector<double>& y, double x) {
  if (x <= t.front()) return y.front();
  if (x >= t.back()) return y.back();
  const auto hi = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin());
  const std::size_t lo = hi - 1;
  const double w = (x - t[lo]) / (t[hi] - t[lo]);
  return y[lo] + w * (y[hi] - y[lo]);
}

// The held value (zero-order hold): commands act until the next one.
double hold(const std::vector<double>& t, const std::vector<double>& y, double x) {
  if (x < t.front()) return NAN;
  const auto hi = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin());
  return y[hi - 1];
}

// Starts of the head's cycles: where the velocity rises through zero, after having been below
// -10% of the peak (or at rest before the motion began).
std::vector<double> cycle_starts(const std::vector<double>& t, const std::vector<double>& v,
                                 double peak) {
  std::vector<double> starts;
  const double arm = -0.1 * peak, fire = 0.1 * peak;
  bool armed = true;  // the head may start from rest
  std::size_t last_non_positive = 0;
  bool seen_non_positive = false;
  for (std::size_t j = 0; j < v.size(); ++j) {
    if (v[j] < arm) armed = true;
    if (v[j] <= 0) {
      last_non_positive = j;
      seen_non_positive = true;
    }
    if (armed && v[j] > fire && seen_non_positive) {
      // The zero crossing between the last non-positive sample and the next one.
      const std::size_t a = last_non_positive, b = a + 1;
      const double w = v[b] != v[a] ? (0.0 - v[a]) / (v[b] - v[a]) : 0.0;
      starts.push_back(t[a] + std::clamp(w, 0.0, 1.0) * (t[b] - t[a]));
      armed = false;
    }
  }
  return starts;
}

// A head cycle is a trial when its length is within this fraction of the scenario's period ...
constexpr double kCycleLengthTolerance = 0.1;
// ... and its peak head velocity reaches this fraction of the scenario's peak.
constexpr double kMinPeakFraction = 0.5;

struct SessionHead {
  Series state;
  std::vector<Gap> gaps;
  bool tx = true;
  std::optional<DumperLog> command_log;
  std::vector<double> head, eye;  // at state.t_s
};

// The session's head (and eye) velocity of `plane`: the folders found or given, their logs, the
// stamps chosen, the joint velocities by central differences and, with an IMU folder, the head
// velocity from the gyro. Fills r's folders, stamp, head-velocity source and notes.
SessionHead read_session_head(const ImportOptions& o, Plane plane, ImportResult* r) {
  SessionHead out;
  {
    std::array<bool, 3> used{};
    for (int j = 0; j < 3; ++j) {
      const int a = o.gyro_axis[j];
      if (a < 0 || a > 2 || used[a] || (o.gyro_sign[j] != 1.0 && o.gyro_sign[j] != -1.0))
        throw std::invalid_argument(
            "--gyro-axes must be a permutation of 0 1 2 and --gyro-signs three of 1 or -1 (the "
            "gyro axis and sign of the neck's pitch, roll and yaw rates; iCub head IMU: 1 0 2 and "
            "1 -1 1)");
      used[a] = true;
    }
  }

  r->state_dir = o.state_dir;
  r->imu_dir = o.imu_dir;
  r->command_dir = o.command_dir;
  if (!o.session_dir.empty()) {
    if (!fs::is_directory(o.session_dir))
      throw std::runtime_error(o.session_dir +
                               ": not a directory (give the folder the dumper "
                               "wrote, or the yarp backend's yarp_session)");
    std::map<std::string, std::vector<std::string>> found;
    for (const auto& dir : robot::find_dumper_folders(o.session_dir))
      found[port_kind(dir)].push_back(dir);
    const std::pair<const char*, std::string*> kinds[] = {
        {"state", &r->state_dir}, {"imu", &r->imu_dir}, {"command", &r->command_dir}};
    for (const auto& [kind, slot] : kinds) {
      const auto& dirs = found[kind];
      if (!slot->empty() || dirs.empty()) continue;
      if (dirs.size() > 1) {
        std::string list;
        for (const auto& d : dirs) list += "\n  " + d;
        throw std::runtime_error(o.session_dir + " holds " + std::to_string(dirs.size()) + " " +
                                 kind +
                                 " recordings (several sessions?); give the one to import "
                                 "with --" +
                                 kind + " DIR:" + list);
      }
      *slot = dirs.front();
    }
  }
  if (r->state_dir.empty())
    throw std::runtime_error(
        (o.session_dir.empty() ? std::string("no session folder") : o.session_dir) +
        ": no yarpdatadumper folder of a head's state:o (an info.log naming .../head/state:o); "
        "give it with --state DIR");
  if (!o.use_imu) r->imu_dir.clear();

  const DumperLog state_log = robot::read_dumper_folder(r->state_dir);
  std::optional<DumperLog> imu_log;
  std::optional<DumperLog>& command_log = out.command_log;
  if (!r->imu_dir.empty()) imu_log = robot::read_dumper_folder(r->imu_dir);
  if (!r->command_dir.empty()) command_log = robot::read_dumper_folder(r->command_dir);
  auto has_tx = [](const DumperLog& l) { return l.stamp != robot::DumperStamp::kRx; };
  bool& tx = out.tx;
  if (o.stamp == "tx") {
    tx = true;
  } else if (o.stamp == "rx") {
    tx = false;
  } else if (o.stamp == "auto") {
    tx = has_tx(state_log) && (!imu_log || has_tx(*imu_log)) &&
         (!command_log || has_tx(*command_log));
  } else {
    throw std::invalid_argument("--stamp must be tx, rx or auto, not '" + o.stamp + "'");
  }
  r->stamp = tx ? "tx" : "rx";

  std::vector<Gap>& gaps = out.gaps;
  out.state = read_series(state_log, tx, parse_state, &gaps, &r->notes);
  const Series& state = out.state;
  // Joint velocities by central differences (one-sided at the ends and at gaps).
  const std::size_t n = state.t_s.size();
  std::vector<double>& head = out.head;
  std::vector<double>& eye = out.eye;
  head.assign(n, 0.0);
  eye.assign(n, 0.0);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t a = j == 0 || state.gap_after[j - 1] ? j : j - 1;
    const std::size_t b = j + 1 == n || state.gap_after[j] ? j : j + 1;
    const double dt = state.t_s[b] - state.t_s[a];
    HeadState h;
    if (a == b) {  // a lone sample between gaps: no velocity
      head[j] = eye[j] = 0.0;
      continue;
    }
    for (int i = 0; i < 3; ++i) {
      h.neck_vel_deg_s[i] =
          (state.values[b][robot::kNeckPitch + i] - state.values[a][robot::kNeckPitch + i]) / dt;
      h.eyes_vel_deg_s[i] =
          (state.values[b][robot::kEyesTilt + i] - state.values[a][robot::kEyesTilt + i]) / dt;
    }
    head[j] = h.head_velocity_deg_s(plane);
    eye[j] = h.eye_velocity_deg_s(plane);
  }
  r->head_velocity_source = "encoders";
  if (imu_log) {
    const Series imu = read_series(*imu_log, tx, parse_imu, &gaps, &r->notes);
    std::vector<double> rate(imu.t_s.size());
    for (std::size_t j = 0; j < rate.size(); ++j) {
      HeadState h;
      // The head IMU's frame (options.gyro_axis / gyro_sign; default robot/icub_head.h's).
      for (int i = 0; i < 3; ++i)
        h.neck_vel_deg_s[i] = o.gyro_sign[i] * imu.values[j][o.gyro_axis[i]];
      rate[j] = h.head_velocity_deg_s(plane);
    }
    for (std::size_t j = 0; j < n; ++j) head[j] = interpolate(imu.t_s, rate, state.t_s[j]);
    r->head_velocity_source = "imu";
  }
  return out;
}

// The summary of an imported session: no network, no seed, the recording's own clock.
RunSummary import_summary(const Scenario& sc, const ImportResult& r, const std::string& session) {
  RunSummary s = scenario_summary(sc);
  s.trials = static_cast<int>(r.trials.size());
  s.seed.clear();
  s.backend = "yarp";
  s.realtime = true;
  s.source = "yarpdatadumper";
  s.network = false;
  s.first = trial_metrics(r.trials.front());
  s.last = trial_metrics(r.trials.back());
  s.realtime_factor = 1.0;
  s.wall_s = NAN;
  s.contingency_percent.emplace();
  s.imported_from = ImportedFrom{session,       r.state_dir, r.imu_dir,
                                 r.command_dir, r.stamp,     r.head_velocity_source,
                                 r.mean_cycle_s};
  return s;
}

}  // namespace

ImportResult import_dumper_session(const ImportOptions& o) {
  ImportResult r;
  ExperimentConfig config;
  const ParamRegistry registry = make_registry(&config);
  const Scenario sc = load_scenario(o.scenario, o.scenarios_dir, registry);
  if (!(o.step_ms > 0)) throw std::invalid_argument("--step-ms must be > 0");
  if (o.out_dir.empty()) throw std::invalid_argument("an output directory (--out) is needed");
  // Trials are cut at the head's cycles, so the scenario's motion must be one sinusoid.
  const HeadMotion motion = sc.motion();
  if (motion.kind != MotionKind::kSinusoid)
    throw std::invalid_argument(sc.file + ": the scenario's motion is a " + motion.describe() +
                                "; import cuts trials at the cycles of a sinusoid. Fix: import "
                                "with a sinusoid scenario (peak_velocity_deg_s, frequency_hz)");
  const double peak_deg_s = motion.sines.front().peak_velocity_deg_s;
  const double frequency_hz = motion.sines.front().frequency_hz;
  const Plane plane = sc.plane;
  const SessionHead session = read_session_head(o, plane, &r);
  const Series& state = session.state;
  const std::vector<double>& head = session.head;
  const std::vector<double>& eye = session.eye;
  const std::vector<Gap>& gaps = session.gaps;
  const std::size_t n = state.t_s.size();
  const bool tx = session.tx;
  const std::optional<DumperLog>& command_log = session.command_log;
  std::vector<double> command_t, command_eye;
  if (command_log) {
    const Series cmd = read_series(*command_log, tx, parse_command, nullptr, &r.notes);
    command_t = cmd.t_s;
    for (const auto& v : cmd.values)
      command_eye.push_back(plane == Plane::kHorizontal ? v[robot::kEyesVersion]
                                                        : v[robot::kEyesTilt]);
  }

  const std::string state_data = (fs::path(r.state_dir) / "data.log").string();
  const std::vector<double> starts = cycle_starts(state.t_s, head, peak_deg_s);
  const double period = 1.0 / frequency_hz;
  std::vector<std::pair<double, double>> cycles;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const double end = k + 1 < starts.size() ? starts[k + 1] : starts[k] + period;
    if (end > state.t_s.back() + 1e-9) {
      r.notes.push_back(state_data + ": the recording ends " +
                        format_number(state.t_s.back() - starts[k]) + " s into cycle " +
                        std::to_string(k + 1) + " (of " + format_number(period) +
                        " s); that partial cycle is left out");
      break;
    }
    // A trial is a cycle of the scenario's motion: one period long, at the scenario's peak, and
    // not across a gap in the recording. Any other cycle (the head at rest or homing before or
    // after the run, a motion cut by a gap) is left out, and said.
    char into[32];
    std::snprintf(into, sizeof into, "%.2f", starts[k] - state.t_s.front());
    const std::string cycle =
        "head cycle " + std::to_string(k + 1) + " (from " + into + " s into the recording)";
    const double length = end - starts[k];
    std::string why;
    for (const Gap& g : gaps)
      if (why.empty() && g.from_s < end && g.to_s > starts[k])
        why = "spans the gap in the time stamps at " + g.where;
    if (why.empty() && std::fabs(length - period) > kCycleLengthTolerance * period)
      why = "lasts " + format_number(length) + " s, the scenario's period is " +
            format_number(period) + " s (more than " + format_number(kCycleLengthTolerance * 100) +
            "% off)";
    if (why.empty()) {
      double peak = 0;
      for (std::size_t j = 0; j < n; ++j)
        if (state.t_s[j] >= starts[k] && state.t_s[j] < end)
          peak = std::max(peak, std::fabs(head[j]));
      if (peak < kMinPeakFraction * peak_deg_s)
        why = "has a peak head velocity of " + format_number(peak, 4) + " deg/s, below " +
              format_number(kMinPeakFraction * 100) + "% of the scenario's " +
              format_number(peak_deg_s) + " deg/s (the head at rest, or another motion)";
    }
    if (!why.empty()) {
      r.notes.push_back(state_data + ": " + cycle + " " + why + ": not a trial of scenario " +
                        sc.name + ", left out");
      continue;
    }
    cycles.emplace_back(starts[k], end);
  }
  if (cycles.empty())
    throw DumperError(
        state_data, 0,
        "no whole head cycle of the scenario found (the " + std::string(plane_name(plane)) +
            " head velocity never rises through zero to 10% of the scenario's " +
            format_number(peak_deg_s) + " deg/s peak and back in one period, at more than " +
            format_number(kMinPeakFraction * 100) +
            "% of that peak); is this a recording of scenario " + sc.name + "?");

  const double step_s = o.step_ms * 1e-3;
  TrialTrace first, last;
  double total = 0;
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    const auto [begin, end] = cycles[k];
    total += end - begin;
    TrialTrace tr;
    const auto samples = static_cast<long long>(std::llround((end - begin) / step_s));
    for (long long j = 0; j < samples; ++j) {
      const double t = begin + static_cast<double>(j) * step_s;
      const double hv = interpolate(state.t_s, head, t), ev = interpolate(state.t_s, eye, t);
      tr.t_s.push_back(static_cast<double>(j) * step_s);
      tr.head_vel_deg_s.push_back(hv);
      tr.eye_vel_deg_s.push_back(ev);
      tr.error_deg_s.push_back(hv + ev);
      tr.output_deg_s.push_back(command_t.empty() ? NAN : hold(command_t, command_eye, t));
      tr.io_ag_input.push_back(NAN);
      tr.io_ant_input.push_back(NAN);
    }
    TrialSummary s;
    s.trial = static_cast<int>(k) + 1;
    vor_metrics(tr, frequency_hz, &s.gain, &s.phase_deg, &s.mae_deg_s);
    s.slip_ratio = slip_ratio(tr);
    s.cf_rate_hz = s.pc_rate_hz = s.vn_rate_hz = s.mf_rate_hz = NAN;
    s.mean_pfpc_nS = s.mean_mfvn_nS = NAN;
    r.trials.push_back(s);
    if (k == 0) first = tr;
    if (k + 1 == cycles.size()) last = tr;
  }
  r.mean_cycle_s = total / static_cast<double>(cycles.size());
  r.out_dir = o.out_dir;
  const RunSummary summary =
      import_summary(sc, r, o.session_dir.empty() ? r.state_dir : o.session_dir);
  const RunDirWriter files(o.out_dir, summary, o.force);
  files.write_trials(r.trials, nullptr);
  files.write_trace(run_file::kTraceFirst, first);
  files.write_trace(run_file::kTraceLast, last);
  files.finish(summary);
  return r;
}

std::vector<RecordedSample> read_session_head_velocity(const ImportOptions& options, Plane plane,
                                                       std::string* source) {
  ImportResult r;
  const SessionHead session = read_session_head(options, plane, &r);
  if (source) *source = r.head_velocity_source;
  std::vector<RecordedSample> samples;
  const double t0 = session.state.t_s.front();
  for (std::size_t j = 0; j < session.head.size(); ++j)
    samples.push_back({session.state.t_s[j] - t0, session.head[j]});
  return samples;
}

}  // namespace vorbench::experiment
