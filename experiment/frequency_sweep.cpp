#include "experiment/frequency_sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <sstream>

#include "common/atomic_file.h"
#include "common/markdown.h"
#include "common/number_format.h"
#include "experiment/scenario.h"

namespace vorbench::experiment {

namespace {

namespace fs = std::filesystem;

std::string num(double v) { return vorbench::format_number(v, 6); }

std::string exact(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// A folder name for a state: its run directory's name (or the file's stem), letters, digits,
// '_', '-', '.' only.
std::string state_label(const std::string& state) {
  fs::path p = fs::absolute(state).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  std::string name = fs::is_directory(p) || p.filename() != "state_end.bin"
                         ? (fs::is_directory(p) ? p.filename().string() : p.stem().string())
                         : p.parent_path().filename().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
  if (name.empty() || name == "." || name == ".." || name == "untrained") name = "state_" + name;
  return name.substr(0, 48);
}

double wrap_lead(double phase_deg) {
  double lead = std::fmod(phase_deg - 180.0, 360.0);
  if (lead <= -180.0) lead += 360.0;
  if (lead > 180.0) lead -= 360.0;
  return lead;
}

std::vector<BodePoint> parse_bode_lines(const std::string& path,
                                        const std::vector<std::string>& lines,
                                        const std::string& fix) {
  const std::vector<std::string> header(std::begin(kBodeCsvColumns), std::end(kBodeCsvColumns));
  if (split_csv(lines[0]) != header) {
    std::string expected;
    for (const std::string& h : header) expected += (expected.empty() ? "" : ",") + h;
    throw RunFileError(path, 1,
                       "header is '" + lines[0] + "', expected '" + expected +
                           "' (not a frequency sweep's bode.csv). Fix: " + fix);
  }
  std::vector<BodePoint> points;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    const std::vector<std::string> f = csv_row(path, lines, i, header.size());
    const auto number = [&](int c) {
      return parse_csv_number(f[static_cast<std::size_t>(c)], path, line, kBodeCsvColumns[c],
                              false);
    };
    const auto whole = [&](int c, double min) {
      const double v = number(c);
      if (v != std::floor(v) || v < min)
        throw RunFileError(path, line,
                           std::string("column '") + kBodeCsvColumns[c] + "' is '" +
                               f[static_cast<std::size_t>(c)] +
                               "', not a whole number >= " + num(min) + ". Fix: " + fix);
      return static_cast<int>(v);
    };
    BodePoint b;
    b.condition = f[0];
    b.state = f[1];
    b.run_dir = f[14];
    if (b.condition.empty() || b.run_dir.empty())
      throw RunFileError(path, line, "condition or run_dir is empty (malformed). Fix: " + fix);
    b.frequency_hz = number(2);
    if (!(b.frequency_hz > 0 && b.frequency_hz <= 5))
      throw RunFileError(path, line,
                         "frequency_hz is " + f[2] + ", outside (0, 5] Hz. Fix: " + fix);
    b.peak_velocity_deg_s = number(3);
    const int lowered = whole(4, 0);
    if (lowered > 1)
      throw RunFileError(path, line, "peak_lowered is " + f[4] + ", not 0 or 1. Fix: " + fix);
    b.peak_lowered = lowered == 1;
    b.head_amplitude_deg = number(5);
    b.settle_trials = whole(6, 0);
    b.measured_trials = whole(7, 1);
    b.gain = number(8);
    b.gain_sd = number(9);
    b.phase_deg = number(10);
    b.eye_lead_deg = number(11);
    b.gain_last = number(12);
    b.phase_last_deg = number(13);
    points.push_back(std::move(b));
  }
  return points;
}

}  // namespace

double sweep_peak_velocity_deg_s(Plane plane, double f, double requested, bool* lowered) {
  const NeckRange range = neck_range(plane);
  const double limit_deg = std::min(-range.min_deg, range.max_deg);
  const double allowed = 0.95 * limit_deg * 2.0 * std::numbers::pi * f;
  *lowered = requested > allowed;
  return *lowered ? allowed : requested;
}

std::string bode_csv(const std::vector<BodePoint>& points) {
  std::ostringstream os;
  for (int c = 0; c < kBodeCsvColumnCount; ++c)
    os << kBodeCsvColumns[c] << (c + 1 < kBodeCsvColumnCount ? "," : "\n");
  for (const BodePoint& b : points) {
    std::string state = b.state;
    std::replace(state.begin(), state.end(), ',', ';');
    os << b.condition << "," << state << "," << num(b.frequency_hz) << ","
       << num(b.peak_velocity_deg_s) << "," << (b.peak_lowered ? 1 : 0) << ","
       << num(b.head_amplitude_deg) << "," << b.settle_trials << "," << b.measured_trials << ","
       << num(b.gain) << "," << num(b.gain_sd) << "," << num(b.phase_deg) << ","
       << num(b.eye_lead_deg) << "," << num(b.gain_last) << "," << num(b.phase_last_deg) << ","
       << b.run_dir << "\n";
  }
  return os.str();
}

std::vector<BodePoint> read_bode_csv(const std::string& given) {
  const std::string path = fs::is_directory(given) ? (fs::path(given) / kBodeCsv).string() : given;
  const std::string fix = "write it again with `vorbench sweep-frequency ... --out DIR --force`";
  try {
    return parse_bode_lines(path, read_csv_lines(path, fix), fix);
  } catch (const RunFileError& e) {
    // The shared CSV rules' errors (fields, numbers) get the sweep's fix, if they have none.
    if (e.message().find(fix) != std::string::npos) throw;
    throw RunFileError(e.file(), e.line(), e.message() + ". Fix: " + fix);
  }
}

std::string bode_markdown(const SweepOptions& o, const std::vector<BodePoint>& points) {
  std::ostringstream os;
  os << "# VOR frequency response\n\n"
     << "Base scenario `" << markdown_cell(o.scenario) << "`, in the dark with both plasticity "
     << "rules off; at each frequency " << num(o.settle_s) << " s of unmeasured motion, then "
     << o.trials_per_frequency << " measured trials (mean gain +- sd, circular mean phase). "
     << "Phase: 180 deg = compensatory; eye lead = phase - 180. Requested peak "
     << num(o.peak_velocity_deg_s) << " deg/s; * = lowered to 95 % of the neck's range.\n\n"
     << "| condition | f (Hz) | peak (deg/s) | gain | phase (deg) | eye lead (deg) | run |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const BodePoint& b : points)
    os << "| " << markdown_cell(b.condition) << " | " << num(b.frequency_hz) << " | "
       << vorbench::format_number(b.peak_velocity_deg_s, 3) << (b.peak_lowered ? " *" : "") << " | "
       << vorbench::format_number(b.gain, 3) << " +- " << vorbench::format_number(b.gain_sd, 2)
       << " | " << vorbench::format_number(b.phase_deg, 4) << " | "
       << vorbench::format_number(b.eye_lead_deg, 3) << " | " << markdown_cell(b.run_dir) << " |\n";
  return os.str();
}

SweepResult run_frequency_sweep(const SweepOptions& o, const SweepProgress& progress) {
  if (o.out_dir.empty())
    throw std::invalid_argument("--out: the sweep needs an output folder. Fix: give --out DIR");
  if (o.frequencies_hz.empty())
    throw std::invalid_argument("--frequencies: no frequency. Fix: e.g. --frequencies 0.5,1,2");
  for (double f : o.frequencies_hz)
    if (!(f > 0 && f <= 5))
      throw std::invalid_argument("--frequencies: " + num(f) +
                                  " Hz is outside (0, 5]. Fix: give frequencies in (0, 5] Hz");
  if (!(o.peak_velocity_deg_s > 0))
    throw std::invalid_argument("--peak-velocity-deg-s: must be > 0. Fix: e.g. 30");
  ExperimentConfig config;
  ParamRegistry registry = make_registry(&config);
  Scenario base = load_scenario(o.scenario, o.scenarios_dir, registry);
  for (const auto& s : o.sets) apply_set(base, s, registry);
  const fs::path out(o.out_dir);
  if (fs::exists(out / "bode.csv") && !o.force)
    throw std::invalid_argument(o.out_dir +
                                " holds a sweep's results already (bode.csv). Fix: "
                                "give another --out, or --force to replace it");

  struct Condition {
    std::string label, state;
  };
  std::vector<Condition> conditions;
  if (o.compare_untrained || o.states.empty()) conditions.push_back({"untrained", ""});
  std::set<std::string> labels = {"untrained"};
  for (const std::string& s : o.states) {
    if (!fs::exists(s))
      throw std::invalid_argument("--state " + s +
                                  ": no such file or run directory. Fix: give a state_end.bin or "
                                  "the run directory of a run made with --save-state");
    std::string label = state_label(s);
    for (int n = 2; labels.count(label); ++n) label = state_label(s) + "_" + std::to_string(n);
    labels.insert(label);
    conditions.push_back({label, s});
  }
  fs::create_directories(out);

  struct Job {
    std::size_t condition;
    double f, peak;
    bool lowered;
    int settle;
  };
  std::vector<Job> jobs;
  int total = 0;
  for (std::size_t c = 0; c < conditions.size(); ++c)
    for (double f : o.frequencies_hz) {
      Job j{c, f, 0, false, static_cast<int>(std::ceil(o.settle_s * f - 1e-9))};
      j.peak = sweep_peak_velocity_deg_s(base.plane, f, o.peak_velocity_deg_s, &j.lowered);
      jobs.push_back(j);
      total += j.settle + o.trials_per_frequency;
    }

  SweepResult result;
  int done_before = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t n = 0; n < jobs.size(); ++n) {
    const Job& j = jobs[n];
    const Condition& c = conditions[j.condition];
    BodePoint b;
    b.condition = c.label;
    b.state = c.state;
    b.frequency_hz = j.f;
    b.peak_velocity_deg_s = j.peak;
    b.peak_lowered = j.lowered;
    b.head_amplitude_deg = j.peak / (2.0 * std::numbers::pi * j.f);
    b.settle_trials = j.settle;
    b.measured_trials = o.trials_per_frequency;
    b.run_dir = (fs::path(c.label) / ("f_" + num(j.f) + "Hz")).string();
    RunOptions r;
    r.scenario = base.file;
    r.scenarios_dir = o.scenarios_dir;
    r.source_dir = o.source_dir;
    r.backend = o.backend;
    r.trials = j.settle + o.trials_per_frequency;
    r.sets = o.sets;
    // In the dark (no slip reaches the olive) and with both rules off: the reflex as it is.
    for (const char* s :
         {"loop.dark=true", "loop.visual_gain=1", "plasticity.pfpc=false", "plasticity.mfvn=false"})
      r.sets.push_back(s);
    // The change that shrinks the amplitude first (each --set is checked against the neck).
    const std::string fs_ = "frequency_hz=" + exact(j.f),
                      ps = "peak_velocity_deg_s=" + exact(j.peak);
    if (j.peak < base.peak_velocity_deg_s) {
      r.sets.push_back(ps);
      r.sets.push_back(fs_);
    } else {
      r.sets.push_back(fs_);
      r.sets.push_back(ps);
    }
    r.out_dir = (out / b.run_dir).string();
    r.plots = false;
    r.force = o.force;
    r.load_state = c.state;
    std::vector<TrialSummary> rows;
    r.on_trial = [&](const TrialEvent& e) {
      rows.push_back(e.summary);
      if (progress)
        progress(static_cast<int>(n) + 1, static_cast<int>(jobs.size()), done_before + e.done,
                 total,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    };
    const RunResult run = run_scenario(r, nullptr);
    done_before += j.settle + o.trials_per_frequency;
    if (!run.ok || rows.size() < static_cast<std::size_t>(r.trials.value())) {
      result.interrupted_by = run.interrupted_by;
      result.error = "condition " + c.label + " at " + num(j.f) + " Hz: " + run.error;
      break;
    }
    const std::size_t from = rows.size() - static_cast<std::size_t>(o.trials_per_frequency);
    double sum = 0, sum2 = 0, cs = 0, sn = 0;
    for (std::size_t k = from; k < rows.size(); ++k) {
      sum += rows[k].gain;
      sum2 += rows[k].gain * rows[k].gain;
      cs += std::cos(rows[k].phase_deg * std::numbers::pi / 180.0);
      sn += std::sin(rows[k].phase_deg * std::numbers::pi / 180.0);
    }
    const double m = static_cast<double>(rows.size() - from);
    b.gain = sum / m;
    b.gain_sd = std::sqrt(std::max(0.0, sum2 / m - b.gain * b.gain));
    b.phase_deg = std::atan2(sn, cs) * 180.0 / std::numbers::pi;
    if (b.phase_deg < 0) b.phase_deg += 360.0;
    b.eye_lead_deg = wrap_lead(b.phase_deg);
    b.gain_last = rows.back().gain;
    b.phase_last_deg = rows.back().phase_deg;
    result.points.push_back(b);
  }
  result.csv_path = (out / "bode.csv").string();
  result.md_path = (out / "bode.md").string();
  write_file_atomically(result.csv_path, bode_csv(result.points));
  write_file_atomically(result.md_path, bode_markdown(o, result.points));
  if (o.plots && !result.points.empty()) {
    std::string message;
    if (run_results_script(o.source_dir, "plot_bode.py", {o.out_dir}, &message))
      result.figure_path = (out / "bode.png").string();
    else
      result.error += (result.error.empty() ? "" : "; ") + ("Bode figure failed: " + message);
  }
  return result;
}

}  // namespace vorbench::experiment
