// The files of a run directory, written and read by one piece of code: `vorbench run` writes
// them, the dumper importer writes them for a recorded session, `vorbench compare` reads them.
// Nothing else names a run's files or assembles its summary.json.
//
// Layout (schema_version 1, run_file:: below): summary.json, config.yaml (the resolved
// configuration, `vorbench run` only), trials.csv, trace_first.csv, trace_last.csv,
// weights_{pfpc,mfvn}_{start,end}.npy (float32 2-D, GC x PC and MF x VN), spikes_*.csv, an
// optional realtime.csv, state_end.bin (--save-state, engine/state_io.h), a yarp backend's
// recording yarp_session/ and RUNNING while the run is being written. trials.csv may carry a last column slip_flow_deg_s. A run imported from a
// recording has no network: summary.json says "network": false, its network columns in
// trials.csv (and the output / IO-input columns of its traces) are empty and it has no weights
// or spikes.
//
// Status: RunDirWriter writes RUNNING (the summary known at the start) before any other file and
// removes it only after the final summary.json, so a run that is being written or was killed
// says it is incomplete; a failed run's summary.json has "error" (and "trials_done").
//
// Readers are strict: every problem is a RunFileError whose message names the file, the line
// (when there is one) and what to do about it. An empty field means "not measured" (NaN) where a
// column allows it; a field that says nan or inf is an error.
#pragma once

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/number_format.h"
#include "engine/vor_loop.h"

namespace vorbench::experiment {

constexpr int kRunSchemaVersion = 1;

// The file names of the layout.
namespace run_file {
inline constexpr const char* kSummary = "summary.json";
inline constexpr const char* kRunning = "RUNNING";
inline constexpr const char* kConfig = "config.yaml";
inline constexpr const char* kTrials = "trials.csv";
inline constexpr const char* kTraceFirst = "trace_first.csv";
inline constexpr const char* kTraceLast = "trace_last.csv";
inline constexpr const char* kSpikesFirst = "spikes_first.csv";
inline constexpr const char* kSpikesLast = "spikes_last.csv";
inline constexpr const char* kRealtime = "realtime.csv";
inline constexpr const char* kWeightsPfpcStart = "weights_pfpc_start.npy";
inline constexpr const char* kWeightsPfpcEnd = "weights_pfpc_end.npy";
inline constexpr const char* kWeightsMfvnStart = "weights_mfvn_start.npy";
inline constexpr const char* kWeightsMfvnEnd = "weights_mfvn_end.npy";
inline constexpr const char* kYarpSession = "yarp_session";  // a folder (the yarp backend's)
inline constexpr const char* kStateEnd = "state_end.bin";    // --save-state (engine/state_io.h)
}  // namespace run_file

class RunFileError : public std::runtime_error {
 public:
  RunFileError(const std::string& file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }                       // 0: the whole file
  const std::string& message() const { return message_; }  // without the file and line

 private:
  std::string file_;
  int line_;
  std::string message_;
};

// JSON values as every writer writes them (numbers by format_number, null for NaN/inf).
std::string json_number(double v);
std::string json_string(const std::string& s);

// trials.csv; `slips` (mean |slip| by optical flow per trial, NaN when not measured) adds a
// column. A NaN network column (imported runs) is written as an empty field. `motion_columns`
// (a motion other than one sinusoid) appends slip_ratio, and for more than one sine component
// gain_c1,phase_c1_deg,gain_c2,... (docs/run-directory.md); sinusoid runs leave them out, so
// their trials.csv is what it always was. `eye_columns` (runs of the loop; not imports) adds
// quick_phases,eye_limit_fraction before them.
std::string trials_csv(const std::vector<TrialSummary>& rows, const std::vector<double>* slips,
                       bool motion_columns = false, bool eye_columns = false);
std::string trace_csv(const TrialTrace& trace);

// A trial's metrics as summary.json states them (its "first" and "last").
struct TrialMetrics {
  double mae_deg_s = NAN, gain = NAN, phase_deg = NAN, cf_rate_hz = NAN;
  bool operator==(const TrialMetrics&) const = default;
};
TrialMetrics trial_metrics(const TrialSummary& s);

struct SlipFlow {  // mean |slip| by optical flow, first and last trial, deg/s
  double first = NAN, last = NAN;
  bool operator==(const SlipFlow&) const = default;
};

// Where a run's learned state came from and where it went (`--load-state`, `--save-state`):
// summary.json's "state". Empty strings: none.
struct StateProvenance {
  std::string loaded_from;  // the state file the run started from
  std::string source_run;   // the run directory that saved it (as the file says)
  int first_trial = 1;      // the run's first trial number (trials done in the state + 1)
  std::string saved;        // the state file the run wrote at its end (kStateEnd)
  bool operator==(const StateProvenance&) const = default;
};

struct ImportedFrom {  // where an imported session came from
  std::string session, state, imu, command, stamp, head_velocity;
  double mean_cycle_s = NAN;
  bool operator==(const ImportedFrom&) const = default;
};

// Everything summary.json says, in its key order. The optional members are written only when they
// have a value (a run's own summary has no imported_from, an import's no overrides, a failed run's
// no results); a NaN number is written as null. A run's summary leaves out source and network
// (their defaults "run" and true).
struct RunSummary {
  int schema_version = kRunSchemaVersion;
  std::string scenario, plane;
  double peak_velocity_deg_s = NAN, frequency_hz = NAN;
  int trials = 0;       // as the summary says (trials.csv may hold fewer when cut short)
  std::string seed;     // as written (empty: none, null)
  std::string backend;  // empty when the summary does not say
  bool realtime = false;
  std::string source = "run";  // "run" or "yarpdatadumper"
  bool network = true;         // false: no weights, spikes or network rates (an imported session)
  std::optional<double> error_full_scale_deg_s, decoder_deg_s_per_spike;
  std::optional<TrialMetrics> first, last;
  std::optional<double> realtime_factor, wall_s;
  std::optional<std::vector<double>> contingency_percent;  // empty: null (not a realtime run)
  // The head motion as a JSON object ({"kind": ..., "description": ..., its parameters}), as
  // motion_json() writes it and read_summary reads it back (absent in older runs); written last.
  std::optional<std::string> motion;
  std::optional<SlipFlow> slip_flow_deg_s;
  std::optional<std::string> error_source;
  std::optional<double> steps_within_rt_bounds;
  // The bound on ST_net - RT the RT supervisor applied (realtime runs; VorLoop::effective_supervisor).
  std::optional<double> rtgap_ms;
  std::optional<std::vector<std::pair<std::string, std::string>>> overrides;  // key, value
  std::optional<ImportedFrom> imported_from;
  std::optional<StateProvenance> state;
  std::optional<int> trials_done;  // a failed or interrupted run: the trials it finished
  std::string error;               // a failed run says why (written when not empty)
  // An interrupted run (SIGINT, SIGTERM): the signal's name; written as "status": "interrupted"
  // and "interrupted_by" when not empty.
  std::string interrupted_by;
  bool operator==(const RunSummary&) const = default;
};

// summary.json's text.
std::string summary_json(const RunSummary& summary);

// The head motion as summary.json's "motion" object: kind, describe(), trial_s, period_s (null
// when it does not repeat) and the kind's parameters (components, segments, the noise's band,
// rms, seed and period; a recording's source, samples and duration).
std::string motion_json(const HeadMotion& motion);

// The run's head motion in words: its motion object's description, or (runs before it, imports)
// "PLANE sinusoid PEAK deg/s at F Hz" from peak_velocity_deg_s and frequency_hz.
std::string motion_description(const RunSummary& summary);

struct TrialRow {
  int trial = 0;
  double mae_deg_s = NAN, gain = NAN, phase_deg = NAN, cf_rate_hz = NAN, pc_rate_hz = NAN,
         vn_rate_hz = NAN, mean_pfpc_nS = NAN, mean_mfvn_nS = NAN, slip_flow_deg_s = NAN;
  double quick_phases = NAN, eye_limit_fraction = NAN;  // eye columns (NaN: none)
  double slip_ratio = NAN;                              // motion columns (NaN: none)
  std::vector<std::pair<double, double>> components;    // gain, phase_deg per sine (c1, c2, ...)
};

struct WeightMatrix {
  std::size_t rows = 0, cols = 0;
  std::vector<float> values;  // row-major
  bool empty() const { return values.empty(); }
};

// complete: summary.json without an error and no RUNNING; incomplete: RUNNING is there (being
// written, or killed: kill -9, power loss); failed: summary.json names an error; interrupted:
// summary.json says "status": "interrupted" (SIGINT or SIGTERM stopped it between trials).
enum class RunStatus { kComplete, kIncomplete, kFailed, kInterrupted };
const char* run_status_name(RunStatus status);

struct RunData {
  std::string dir;
  RunStatus status = RunStatus::kComplete;
  RunSummary summary;
  std::vector<TrialRow> trials;
  bool has_slip_column = false;
  TrialTrace trace_first, trace_last;
  WeightMatrix pfpc_start, pfpc_end, mfvn_start, mfvn_end;  // empty without a network
  std::vector<std::string> notes;  // what was found wrong but readable (e.g. cut short)
};

// The rules every reader of the program's CSV tables shares (trials.csv, trace_*.csv, spikes,
// realtime.csv, a frequency sweep's bode.csv): a file of lines each with its line end (a last
// line without one is truncated; `fix` says how to write the file again), comma-separated fields,
// each row exactly as many fields as the header, numbers finite. Every error is a RunFileError
// naming the file and the line.
std::vector<std::string> read_csv_lines(const std::string& path,
                                        const std::string& fix = "rerun the scenario");
std::vector<std::string> split_csv(const std::string& line);
// Row i of a file's `lines` (line i + 1 of the file) as exactly `count` fields.
std::vector<std::string> csv_row(const std::string& path, const std::vector<std::string>& lines,
                                 std::size_t i, std::size_t count);
// A finite number, or NaN for an empty field when `may_be_empty`.
double parse_csv_number(const std::string& field, const std::string& path, int line,
                        const std::string& column, bool may_be_empty);

RunSummary read_summary(const std::string& path);
// trials.csv: the header, trial numbers 1, 2, ..., every row complete.
std::vector<TrialRow> read_trials(const std::string& path, bool* has_slip_column);
TrialTrace read_trace(const std::string& path);
// spikes_first.csv, spikes_last.csv: t_s,population,neuron; populations by population_name
// (engine/network.h), neurons within the population's size for the network of `params`.
struct SpikeRow {
  double t_s;  // as the file says (not through milliseconds)
  Population population;
  int neuron;
};
std::vector<SpikeRow> read_spikes(const std::string& path, const NetworkParams& params = {});
// realtime.csv: wall_s,st_net_minus_rt_ms,level,speed; levels 0..4, wall_s increasing.
std::vector<SupervisorLog::Sample> read_realtime(const std::string& path);
// A float32 or float64 2-D .npy (little-endian, C order) as float32.
WeightMatrix read_npy(const std::string& path);
// The summary of the run directory DIR: summary.json, or while RUNNING is there and summary.json
// is not, the summary the run started with. `status` (optional) receives the run's status.
RunSummary read_run_summary(const std::string& dir, RunStatus* status);
// The whole directory (weights only when summary.json says it has a network). A complete run must
// have every file; of an incomplete or failed run, whatever it wrote is read and what is missing
// is a note.
RunData read_run(const std::string& dir);

// The only writer of run directories. Its constructor claims DIR for a new run:
//  1. creates it and takes an exclusive flock on DIR/.lock (kept; held until the writer is
//     destroyed, released by the OS when the process dies): a second writer is refused at once
//     ("DIR is being written by another vorbench (pid N)");
//  2. refuses it (RunFileError) when it holds anything that is not a run's, even with `force`;
//  3. refuses a directory that holds a run (complete, failed, interrupted or incomplete), naming
//     it and its status, unless `force`; with `force` removes the previous run's files (the layout
//     above, the figures results/plot_run.py makes: *.png, video.mp4, snapshot.png, the results
//     page results/report.py writes: index.html, comparisons
//     `vorbench compare` left in it: compare_vs_*/) so old and new files never mix. Temporaries
//     of atomic writes a killed run left (NAME.tmp.PID.N) are removed either way;
//  4. writes RUNNING. Every file is written atomically.
class RunDirWriter {
 public:
  RunDirWriter(std::string dir, const RunSummary& start, bool force = false);
  ~RunDirWriter();
  RunDirWriter(const RunDirWriter&) = delete;
  RunDirWriter& operator=(const RunDirWriter&) = delete;
  const std::string& dir() const { return dir_; }
  std::string path(const char* file) const;  // file: one of run_file::

  void write_config(const std::string& yaml) const;
  void write_trials(const std::vector<TrialSummary>& rows, const std::vector<double>* slips,
                    bool motion_columns = false, bool eye_columns = false) const;
  void write_trace(const char* file, const TrialTrace& trace) const;
  void write_spikes(const char* file, const std::vector<SpikeEvent>& events) const;
  void write_realtime(const SupervisorLog& log) const;
  // summary.json, then RUNNING goes: the directory is complete (or failed, when summary.error).
  void finish(const RunSummary& summary) const;

 private:
  std::string dir_;
  int lock_fd_ = -1;
};

// True while a RunDirWriter (of any process) holds DIR's lock: its run is being written. A
// RUNNING without the lock held is a run that was killed.
bool run_dir_locked(const std::string& dir);

// The lock file RunDirWriter holds in a run directory (not part of a run: readers ignore it, the
// clearing of a directory keeps it).
inline constexpr const char* kRunLockFile = ".lock";

}  // namespace vorbench::experiment
