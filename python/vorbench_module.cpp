// vorbench._core: the C++ side of the Python package (python/vorbench/__init__.py wraps it).
// The readers are experiment/run_dir.h's (one format definition for the program and the
// package), the engine is engine/network.h's Network, the loop the stepped run of
// experiment/stepped_run.h. Arrays are handed to numpy without a copy: a reader's vectors are
// moved into the array's owner, the network's weights are views of its own storage.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "common/param_registry.h"
#include "engine/network.h"
#include "engine/state_io.h"
#include "engine/vor_loop.h"
#include "experiment/backend_registry.h"
#include "experiment/frequency_sweep.h"
#include "experiment/run.h"
#include "experiment/run_dir.h"
#include "experiment/scenario.h"
#include "experiment/stepped_run.h"
#include "experiment/sweep.h"
#if VORBENCH_WITH_SIM
#include "sim/sim_backend.h"
#endif

namespace py = pybind11;

namespace vorbench::python {
namespace {

using experiment::RunFileError;

#if VORBENCH_WITH_SIM
// The program registers its backends in apps/; the package registers the ones it links.
const experiment::BackendRegistration kSimBackend{
    "sim", [](const experiment::BackendOptions& o) { return sim::make_sim_backend(o); }};
#endif

// A numpy array owning `values` (moved, not copied).
template <typename T>
py::array_t<T> owned_array(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owner = new std::vector<T>(std::move(values));
  py::capsule free_owner(owner, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owner->data(), free_owner);
}

template <typename T>
py::array_t<T> owned_array(std::vector<T>&& values) {
  const auto n = static_cast<py::ssize_t>(values.size());
  return owned_array(std::move(values), {n});
}

// A read-only view of `size` doubles at `data` with element strides, kept alive by `owner`.
py::array double_view(const double* data, std::vector<py::ssize_t> shape,
                      std::vector<py::ssize_t> element_strides, py::handle owner) {
  std::vector<py::ssize_t> strides;
  for (auto s : element_strides) strides.push_back(s * static_cast<py::ssize_t>(sizeof(double)));
  py::array a(py::dtype::of<double>(), shape, strides, data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::dict trace_dict(TrialTrace t) {
  py::dict d;
  d["t_s"] = owned_array(std::move(t.t_s));
  d["head_vel_deg_s"] = owned_array(std::move(t.head_vel_deg_s));
  d["eye_vel_deg_s"] = owned_array(std::move(t.eye_vel_deg_s));
  d["error_deg_s"] = owned_array(std::move(t.error_deg_s));
  d["cerebellar_output_deg_s"] = owned_array(std::move(t.output_deg_s));
  d["io_ag_input"] = owned_array(std::move(t.io_ag_input));
  d["io_ant_input"] = owned_array(std::move(t.io_ant_input));
  if (!t.eye_pos_deg.empty()) {
    d["eye_pos_deg"] = owned_array(std::move(t.eye_pos_deg));
    d["quick_phase"] = owned_array(std::move(t.quick_phase));
  }
  return d;
}

// Spikes as columns: t_s (float), population (str objects, as the CSV names them), neuron (int).
template <typename Event>
py::dict spikes_dict(const std::vector<Event>& events) {
  std::vector<double> t_s;
  std::vector<std::int32_t> neuron;
  py::list population;
  for (const Event& e : events) {
    if constexpr (std::is_same_v<Event, SpikeEvent>)
      t_s.push_back(e.t_ms * 1e-3);  // as spikes_*.csv writes it
    else
      t_s.push_back(e.t_s);
    population.append(population_name(e.population));
    neuron.push_back(e.neuron);
  }
  py::dict d;
  d["t_s"] = owned_array(std::move(t_s));
  d["population"] = py::module_::import("numpy").attr("array")(population, "object");
  d["neuron"] = owned_array(std::move(neuron));
  return d;
}

py::array weight_array(experiment::WeightMatrix&& m) {
  const auto rows = static_cast<py::ssize_t>(m.rows), cols = static_cast<py::ssize_t>(m.cols);
  return owned_array(std::move(m.values), {rows, cols});
}

// trials.csv's rows as columns, in the file's order and with its names (the header decides which
// optional columns there are: the optical-flow slip, the eye columns, the motion columns).
py::dict trial_columns(const std::vector<experiment::TrialRow>& rows,
                       const std::vector<std::string>& header) {
  py::dict d;
  auto column = [&](const std::string& name, auto get) {
    std::vector<double> v;
    v.reserve(rows.size());
    for (const auto& r : rows) v.push_back(get(r));
    d[py::str(name)] = owned_array(std::move(v));
  };
  using Row = experiment::TrialRow;
  for (const std::string& name : header) {
    if (name == "trial") {
      std::vector<std::int32_t> v;
      for (const auto& r : rows) v.push_back(r.trial);
      d["trial"] = owned_array(std::move(v));
    } else if (name == "mae_deg_s") {
      column(name, [](const Row& r) { return r.mae_deg_s; });
    } else if (name == "gain") {
      column(name, [](const Row& r) { return r.gain; });
    } else if (name == "phase_deg") {
      column(name, [](const Row& r) { return r.phase_deg; });
    } else if (name == "cf_rate_hz") {
      column(name, [](const Row& r) { return r.cf_rate_hz; });
    } else if (name == "pc_rate_hz") {
      column(name, [](const Row& r) { return r.pc_rate_hz; });
    } else if (name == "vn_rate_hz") {
      column(name, [](const Row& r) { return r.vn_rate_hz; });
    } else if (name == "mean_pfpc_nS") {
      column(name, [](const Row& r) { return r.mean_pfpc_nS; });
    } else if (name == "mean_mfvn_nS") {
      column(name, [](const Row& r) { return r.mean_mfvn_nS; });
    } else if (name == "slip_flow_deg_s") {
      column(name, [](const Row& r) { return r.slip_flow_deg_s; });
    } else if (name == "quick_phases") {
      column(name, [](const Row& r) { return r.quick_phases; });
    } else if (name == "eye_limit_fraction") {
      column(name, [](const Row& r) { return r.eye_limit_fraction; });
    } else if (name == "slip_ratio") {
      column(name, [](const Row& r) { return r.slip_ratio; });
    } else if (name.rfind("gain_c", 0) == 0 || name.rfind("phase_c", 0) == 0) {
      const bool gain = name[0] == 'g';
      const std::size_t k = std::stoul(name.substr(gain ? 6 : 7)) - 1;
      column(name, [&](const Row& r) {
        return k < r.components.size() ? (gain ? r.components[k].first : r.components[k].second)
                                       : NAN;
      });
    }
  }
  return d;
}

std::vector<std::string> csv_header(const std::string& text) {
  std::vector<std::string> names;
  const std::string line = text.substr(0, text.find('\n'));
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = line.find(',', begin);
    names.push_back(line.substr(begin, comma == std::string::npos ? comma : comma - begin));
    if (comma == std::string::npos) return names;
    begin = comma + 1;
  }
}

// The first line of a file (trials.csv's header, already checked by read_trials).
std::string first_line(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw RunFileError(path, 0, "cannot be opened");
  std::string line;
  for (int c; (c = std::fgetc(f)) != EOF && c != '\n';) line.push_back(static_cast<char>(c));
  std::fclose(f);
  return line;
}

py::dict read_trials_columns(const std::string& path) {
  bool has_slip = false;
  const auto rows = experiment::read_trials(path, &has_slip);
  return trial_columns(rows, csv_header(first_line(path)));
}

// A parameter's value as Python: bool, int or float by its kind; strings stay strings.
py::object param_value(const ParamRegistry& registry, const ParamField& f) {
  const std::string text = registry.value_string(f);
  switch (f.kind) {
    case ParamField::Kind::kBool:
      return py::bool_(text == "true");
    case ParamField::Kind::kInt:
      return py::int_(std::stoll(text));
    case ParamField::Kind::kDouble:
      return py::float_(std::stod(text));
    default:
      return py::str(text);
  }
}

py::dict parameters_dict(const ParamRegistry& registry) {
  py::dict d;
  for (const ParamField& f : registry.fields()) d[py::str(f.key)] = param_value(registry, f);
  return d;
}

// The scenario file (a run's config.yaml, or any scenario) as the run resolves it: the scenario's
// own keys and every parameter by its dotted key.
py::dict read_config(const std::string& path, const std::vector<std::string>& sets) {
  ExperimentConfig config;
  ParamRegistry registry = experiment::make_registry(&config);
  experiment::Scenario sc = experiment::load_scenario(path, "", registry);
  for (const auto& s : sets) experiment::apply_set(sc, s, registry);
  experiment::apply_overrides(sc, registry);
  py::dict d;
  d["scenario"] = sc.name;
  d["plane"] = plane_name(sc.plane);
  d["trials"] = sc.trials;
  d["seed"] = sc.seed;
  d["backend"] = sc.backend;
  d["motion"] = sc.motion().describe();
  if (!sc.load_state.empty()) d["load_state"] = sc.load_state;
  d.attr("update")(parameters_dict(registry));
  return d;
}

py::dict counts_dict(const SpikeCounts& c) {
  py::dict d;
  d["mf"] = c.mf;
  d["gc"] = c.gc;
  d["pc"] = py::make_tuple(c.pc[0], c.pc[1]);
  d["io"] = py::make_tuple(c.io[0], c.io[1]);
  d["vn"] = py::make_tuple(c.vn[0], c.vn[1]);
  return d;
}

py::dict trial_dict(const TrialSummary& s) {
  py::dict d;
  d["trial"] = s.trial;
  d["mae_deg_s"] = s.mae_deg_s;
  d["gain"] = s.gain;
  d["phase_deg"] = s.phase_deg;
  d["cf_rate_hz"] = s.cf_rate_hz;
  d["pc_rate_hz"] = s.pc_rate_hz;
  d["vn_rate_hz"] = s.vn_rate_hz;
  d["mf_rate_hz"] = s.mf_rate_hz;
  d["mean_pfpc_nS"] = s.mean_pfpc_nS;
  d["mean_mfvn_nS"] = s.mean_mfvn_nS;
  d["quick_phases"] = s.quick_phases;
  d["eye_limit_fraction"] = s.eye_limit_fraction;
  d["slip_ratio"] = s.slip_ratio;
  d["wall_s"] = s.wall_s;
  return d;
}

experiment::RunOptions run_options(const std::string& scenario, const std::string& scenarios_dir,
                                   const std::vector<std::string>& sets, const std::string& backend,
                                   std::optional<int> trials, std::optional<std::uint64_t> seed,
                                   const std::string& load_state,
                                   const experiment::BackendOptions& backend_options) {
  experiment::RunOptions o;
  o.scenario = scenario;
  o.scenarios_dir = scenarios_dir;
  o.sets = sets;
  o.backend = backend;
  o.trials = trials;
  o.seed = seed;
  o.load_state = load_state;
  o.backend_options = backend_options;
  return o;
}

// The engine alone: a Network of a scenario's parameters (and overrides), driven by hand.
class PyNetwork {
 public:
  explicit PyNetwork(const experiment::RunOptions& o)
      : prepared_(experiment::prepare_run(o)),
        network_(prepared_.config->network, prepared_.scenario.seed) {}
  Network& net() { return network_; }
  const experiment::PreparedRun& prepared() const { return prepared_; }

 private:
  experiment::PreparedRun prepared_;
  Network network_;
};

// The weights of a network as read-only views of its storage: PF-PC as GC x PC (the storage is a
// row per PC), MF-VN as MF x VN (a row per VN).
py::array pfpc_view(const Network& n, py::handle owner) {
  const PfPcPlasticity& p = n.pfpc();
  return double_view(p.weights().data(), {p.n_pf(), p.n_pc()}, {1, p.n_pf()}, owner);
}
py::array mfvn_view(const Network& n, py::handle owner) {
  const MfVnPlasticity& m = n.mfvn();
  return double_view(m.mf_weights(0), {m.n_mf(), m.n_vn()}, {1, m.n_mf()}, owner);
}

// A sweep's manifest (experiment/sweep.h) as a list of dicts, one per line.
py::list sweep_manifest(const std::string& sweep_dir) {
  const experiment::SweepManifest m = experiment::read_manifest(sweep_dir);
  py::list lines;
  for (const auto& run : m.runs) {
    py::dict d;
    d["index"] = run.index;
    d["scenario"] = run.scenario;
    d["paradigm"] = run.paradigm;  // empty: a scenario run
    d["seed"] = run.seed;
    py::dict swept;
    for (const auto& [key, value] : run.swept) swept[py::str(key)] = value;
    d["swept"] = swept;
    d["sets"] = run.sets;
    d["config_hash"] = run.config_hash;
    d["run_dir"] = run.dir;
    lines.append(d);
  }
  return lines;
}

// A column of strings as a numpy array of floats when every value is a number, else of str.
py::object text_column(const std::vector<std::string>& values) {
  std::vector<double> numbers;
  for (const auto& v : values) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size()) return py::array(py::cast(values));
    numbers.push_back(x);
  }
  return owned_array(std::move(numbers));
}

// sweep.csv (experiment/sweep.h's reader; built from the runs when absent or `fresh`) as
// {column: array}, in the file's column order.
py::dict sweep_table_columns(const std::string& sweep_dir, bool fresh) {
  const experiment::SweepTable t = experiment::read_sweep_table(sweep_dir, fresh);
  std::vector<std::int64_t> index;
  std::vector<std::uint64_t> seed;
  std::vector<std::string> scenario, paradigm, status, hash, run_dir;
  std::vector<std::vector<std::string>> swept(t.keys.size());
  std::vector<std::vector<double>> metrics(experiment::kSweepCsvMetricCount);
  for (const auto& r : t.rows) {
    index.push_back(r.index);
    scenario.push_back(r.scenario);
    paradigm.push_back(r.paradigm);
    status.push_back(r.status);
    seed.push_back(r.seed);
    for (std::size_t k = 0; k < t.keys.size(); ++k) swept[k].push_back(r.swept[k]);
    for (int k = 0; k < experiment::kSweepCsvMetricCount; ++k)
      metrics[static_cast<std::size_t>(k)].push_back(r.metrics[k]);
    hash.push_back(r.config_hash);
    run_dir.push_back(r.run_dir);
  }
  py::dict d;
  d["index"] = owned_array(std::move(index));
  d["scenario"] = py::array(py::cast(scenario));
  if (t.paradigms) d["paradigm"] = py::array(py::cast(paradigm));
  d["status"] = py::array(py::cast(status));
  d["seed"] = owned_array(std::move(seed));
  for (std::size_t k = 0; k < t.keys.size(); ++k) d[py::str(t.keys[k])] = text_column(swept[k]);
  for (int k = 0; k < experiment::kSweepCsvMetricCount; ++k)
    d[experiment::kSweepCsvMetrics[k]] =
        owned_array(std::move(metrics[static_cast<std::size_t>(k)]));
  d["config_hash"] = py::array(py::cast(hash));
  d["run_dir"] = py::array(py::cast(run_dir));
  return d;
}

// A frequency sweep's bode.csv (experiment/frequency_sweep.h's reader) as a list of dicts, a row
// each, keyed by the file's column names: plain Python values, no numpy needed.
py::list bode_points(const std::string& path) {
  py::list rows;
  for (const experiment::BodePoint& b : experiment::read_bode_csv(path)) {
    py::dict d;
    d["condition"] = b.condition;
    d["state"] = b.state;
    d["frequency_hz"] = b.frequency_hz;
    d["peak_velocity_deg_s"] = b.peak_velocity_deg_s;
    d["peak_lowered"] = b.peak_lowered;
    d["head_amplitude_deg"] = b.head_amplitude_deg;
    d["settle_trials"] = b.settle_trials;
    d["measured_trials"] = b.measured_trials;
    d["gain"] = b.gain;
    d["gain_sd"] = b.gain_sd;
    d["phase_deg"] = b.phase_deg;
    d["eye_lead_deg"] = b.eye_lead_deg;
    d["gain_last"] = b.gain_last;
    d["phase_last_deg"] = b.phase_last_deg;
    d["run_dir"] = b.run_dir;
    rows.append(d);
  }
  return rows;
}

}  // namespace
}  // namespace vorbench::python

PYBIND11_MODULE(_core, m) {
  using namespace vorbench;
  using namespace vorbench::python;
  namespace ex = vorbench::experiment;
  m.doc() = "vorbench's C++ readers, engine and loop (use the vorbench package, not this module)";

  // C++ errors as Python exceptions with the same messages.
  static py::exception<ex::RunFileError> run_file_error(m, "RunFileError", PyExc_ValueError);
  static py::exception<ex::ScenarioError> scenario_error(m, "ScenarioError", PyExc_ValueError);
  static py::exception<StateFileError> state_file_error(m, "StateFileError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ex::RunFileError& e) {
      py::object err = py::handle(run_file_error.ptr())(e.what());
      err.attr("file") = e.file();
      err.attr("line") = e.line();
      PyErr_SetObject(run_file_error.ptr(), err.ptr());
    } catch (const ex::ScenarioError& e) {
      py::object err = py::handle(scenario_error.ptr())(e.what());
      err.attr("file") = e.file();
      err.attr("line") = e.line();
      err.attr("key") = e.key();
      PyErr_SetObject(scenario_error.ptr(), err.ptr());
    } catch (const StateFileError& e) {
      py::object err = py::handle(state_file_error.ptr())(e.what());
      err.attr("file") = e.path();
      PyErr_SetObject(state_file_error.ptr(), err.ptr());
    }
  });

  m.attr("RUN_SCHEMA_VERSION") = ex::kRunSchemaVersion;
  py::dict files;
  files["summary"] = ex::run_file::kSummary;
  files["running"] = ex::run_file::kRunning;
  files["config"] = ex::run_file::kConfig;
  files["trials"] = ex::run_file::kTrials;
  files["trace_first"] = ex::run_file::kTraceFirst;
  files["trace_last"] = ex::run_file::kTraceLast;
  files["spikes_first"] = ex::run_file::kSpikesFirst;
  files["spikes_last"] = ex::run_file::kSpikesLast;
  files["realtime"] = ex::run_file::kRealtime;
  files["weights_pfpc_start"] = ex::run_file::kWeightsPfpcStart;
  files["weights_pfpc_end"] = ex::run_file::kWeightsPfpcEnd;
  files["weights_mfvn_start"] = ex::run_file::kWeightsMfvnStart;
  files["weights_mfvn_end"] = ex::run_file::kWeightsMfvnEnd;
  files["state_end"] = ex::run_file::kStateEnd;
  m.attr("RUN_FILES") = files;

  // Readers.
  m.def(
      "read_run_summary",
      [](const std::string& dir) {
        ex::RunStatus status = ex::RunStatus::kComplete;
        const ex::RunSummary s = ex::read_run_summary(dir, &status);
        return py::make_tuple(ex::summary_json(s), ex::run_status_name(status));
      },
      "summary.json of a run directory (or what RUNNING says) as the C++ reader checks it, "
      "written again as JSON text, and the run's status");
  m.def(
      "read_summary",
      [](const std::string& path) { return ex::summary_json(ex::read_summary(path)); },
      "a summary.json file, checked, as JSON text");
  m.def("read_trials", &read_trials_columns, "trials.csv as {column: array}");
  m.def(
      "read_trace", [](const std::string& path) { return trace_dict(ex::read_trace(path)); },
      "trace_*.csv as {column: array}");
  m.def(
      "read_spikes", [](const std::string& path) { return spikes_dict(ex::read_spikes(path)); },
      "spikes_*.csv as {t_s, population, neuron}");
  m.def(
      "read_realtime",
      [](const std::string& path) {
        std::vector<double> wall_s, gap_ms, level, speed;
        for (const auto& r : ex::read_realtime(path)) {
          wall_s.push_back(r.wall_s);
          gap_ms.push_back(r.gap_ms);
          level.push_back(r.level);
          speed.push_back(r.speed);
        }
        py::dict d;
        d["wall_s"] = owned_array(std::move(wall_s));
        d["st_net_minus_rt_ms"] = owned_array(std::move(gap_ms));
        d["level"] = owned_array(std::move(level));
        d["speed"] = owned_array(std::move(speed));
        return d;
      },
      "realtime.csv as {column: array}");
  m.def(
      "read_state_header",
      [](const std::string& path) {
        const StateFile f = read_state_file(path);  // checks magic, version, length, checksum
        py::dict d;
        d["version"] = f.header.version;
        d["structure"] = f.header.structure;
        d["notes"] = f.header.notes;
        std::vector<std::string> sections;
        for (const auto& [name, fields] : f.sections) sections.push_back(name);
        d["sections"] = sections;
        return d;
      },
      "a state file (state_end.bin), checked: its header and the names of its sections");
  m.def(
      "read_npy", [](const std::string& path) { return weight_array(ex::read_npy(path)); },
      "a float32 or float64 2-D .npy as a float32 array");
  m.def(
      "read_run_notes", [](const std::string& dir) { return ex::read_run(dir).notes; },
      "what the C++ reader of the whole directory finds wrong but readable (cut short, ...)");
  m.def("read_config", &read_config, py::arg("path"), py::arg("sets") = std::vector<std::string>{},
        "a scenario or config.yaml as the run resolves it: its keys and every parameter");
  m.def("backend_names", &ex::backend_names);
  m.def("read_sweep_manifest", &sweep_manifest, py::arg("sweep_dir"),
        "a sweep folder's manifest.tsv as a list of dicts, one per line");
  m.def(
      "sweep_run_states",
      [](const std::string& sweep_dir) {
        const ex::SweepManifest m = ex::read_manifest(sweep_dir);
        std::vector<std::string> states;
        for (const auto& run : m.runs)
          states.emplace_back(ex::sweep_run_state_name(ex::sweep_run_state(sweep_dir, run)));
        return states;
      },
      py::arg("sweep_dir"), "each manifest line's state (done, running, failed, pending)");
  m.def("read_sweep_table", &sweep_table_columns, py::arg("sweep_dir"), py::arg("fresh") = false,
        "sweep.csv as {column: array} (built from the runs when absent, or fresh=True)");
  m.def(
      "sweep_csv", [](const std::string& sweep_dir) { return ex::sweep_csv(sweep_dir); },
      py::arg("sweep_dir"), "the text `vorbench sweep report` writes into sweep.csv now");

  std::vector<std::string> bode_columns(std::begin(ex::kBodeCsvColumns),
                                        std::end(ex::kBodeCsvColumns));
  m.attr("BODE_COLUMNS") = bode_columns;
  m.attr("BODE_CSV") = ex::kBodeCsv;
  m.def("read_bode_csv", &bode_points, py::arg("path"),
        "a frequency sweep's bode.csv (the file or its folder), checked, as a list of dicts");

  // The engine.
  py::class_<PyNetwork>(m, "Network")
      .def(py::init([](const std::string& scenario, const std::string& scenarios_dir,
                       const std::vector<std::string>& sets, std::optional<std::uint64_t> seed) {
             return std::make_unique<PyNetwork>(
                 run_options(scenario, scenarios_dir, sets, "", std::nullopt, seed, "", {}));
           }),
           py::arg("scenario"), py::arg("scenarios_dir"), py::arg("sets"), py::arg("seed"))
      .def(
          "set_inputs",
          [](PyNetwork& n, double head, double ag, double ant) {
            n.net().set_inputs(head, ag, ant);
          },
          py::arg("head_velocity_deg_s"), py::arg("eps_agonist"), py::arg("eps_antagonist"))
      .def(
          "set_gc_state",
          [](PyNetwork& n, int state, bool plastic) { n.net().set_gc_state(state, plastic); },
          py::arg("state"), py::arg("plastic") = true)
      .def(
          "advance_to",
          [](PyNetwork& n, double t_ms) {
            if (!(t_ms >= n.net().time_ms()))
              throw std::invalid_argument("advance_to(" + std::to_string(t_ms) +
                                          "): the network is at " +
                                          std::to_string(n.net().time_ms()) +
                                          " ms and does not go back. Fix: give a later time");
            SpikeCounts c;
            {
              py::gil_scoped_release release;
              c = n.net().advance_to(t_ms);
            }
            return counts_dict(c);
          },
          py::arg("t_ms"))
      .def_property_readonly("time_ms", [](PyNetwork& n) { return n.net().time_ms(); })
      .def_property_readonly("dt_ms", [](PyNetwork& n) { return n.net().params().dt_ms; })
      .def_property_readonly("cells_per_group",
                             [](PyNetwork& n) { return n.net().params().cells_per_group; })
      .def(
          "set_recording", [](PyNetwork& n, bool on) { n.net().set_recording(on); }, py::arg("on"))
      .def("spikes", [](PyNetwork& n) { return spikes_dict(n.net().raster()); })
      .def("clear_spikes", [](PyNetwork& n) { n.net().clear_raster(); })
      .def("parameters", [](const PyNetwork& n) { return parameters_dict(*n.prepared().registry); })
      .def_property_readonly(
          "pfpc_weights",
          [](py::object self) { return pfpc_view(self.cast<PyNetwork&>().net(), self); })
      .def_property_readonly(
          "mfvn_weights",
          [](py::object self) { return mfvn_view(self.cast<PyNetwork&>().net(), self); })
      .def("set_pfpc_weight", [](PyNetwork& n, int gc, int pc,
                                 double w) { n.net().pfpc_mutable().set_weight(gc, pc, w); })
      .def("set_mfvn_weight", [](PyNetwork& n, int mf, int vn, double w) {
        n.net().mfvn_mutable().set_weight(mf, vn, w);
      });

  // The loop, one trial at a time.
  py::class_<ex::SteppedRun>(m, "SteppedRun")
      .def(py::init([](const std::string& scenario, const std::string& scenarios_dir,
                       const std::vector<std::string>& sets, const std::string& backend,
                       std::optional<int> trials, std::optional<std::uint64_t> seed,
                       const std::string& load_state, const ex::BackendOptions& backend_options) {
             const ex::RunOptions o = run_options(scenario, scenarios_dir, sets, backend, trials,
                                                  seed, load_state, backend_options);
             py::gil_scoped_release release;  // a MuJoCo head loads its model here
             return std::make_unique<ex::SteppedRun>(o);
           }),
           py::arg("scenario"), py::arg("scenarios_dir"), py::arg("sets"), py::arg("backend"),
           py::arg("trials"), py::arg("seed"), py::arg("load_state"), py::arg("backend_options"))
      .def(
          "run_trial",
          [](ex::SteppedRun& r) {
            const TrialSummary* s = nullptr;
            {
              py::gil_scoped_release release;
              s = &r.run_trial();
            }
            return trial_dict(*s);
          },
          "runs the next trial without the interpreter lock; returns its metrics")
      .def("trials_csv", &ex::SteppedRun::trials_csv)
      .def("trials",
           [](const ex::SteppedRun& r) {
             const std::string csv = r.trials_csv();
             // The rows as trials.csv has them, through its own reader.
             std::vector<ex::TrialRow> rows;
             for (const TrialSummary& s : r.rows()) {
               ex::TrialRow row;
               row.trial = s.trial;
               row.mae_deg_s = s.mae_deg_s;
               row.gain = s.gain;
               row.phase_deg = s.phase_deg;
               row.cf_rate_hz = s.cf_rate_hz;
               row.pc_rate_hz = s.pc_rate_hz;
               row.vn_rate_hz = s.vn_rate_hz;
               row.mean_pfpc_nS = s.mean_pfpc_nS;
               row.mean_mfvn_nS = s.mean_mfvn_nS;
               row.quick_phases = s.quick_phases;
               row.eye_limit_fraction = s.eye_limit_fraction;
               row.slip_ratio = s.slip_ratio;
               for (const auto& c : s.components) row.components.emplace_back(c.gain, c.phase_deg);
               rows.push_back(std::move(row));
             }
             return trial_columns(rows, csv_header(csv));
           })
      .def("trials_done", [](const ex::SteppedRun& r) { return static_cast<int>(r.rows().size()); })
      .def("first_trial", &ex::SteppedRun::first_trial)
      .def("scenario_trials", [](const ex::SteppedRun& r) { return r.scenario().trials; })
      .def("scenario_name", [](const ex::SteppedRun& r) { return r.scenario().name; })
      .def("backend", [](const ex::SteppedRun& r) { return r.scenario().backend; })
      .def("config_yaml",
           [](const ex::SteppedRun& r) {
             return ex::scenario_config_yaml(r.scenario(), r.registry());
           })
      .def("parameters", [](const ex::SteppedRun& r) { return parameters_dict(r.registry()); })
      .def("trace_last", [](const ex::SteppedRun& r) { return trace_dict(r.trace_last()); })
      .def("trace_first", [](const ex::SteppedRun& r) { return trace_dict(r.trace_first()); })
      .def("spikes_first", [](ex::SteppedRun& r) { return spikes_dict(r.loop().raster_first()); })
      .def("spikes_last", [](ex::SteppedRun& r) { return spikes_dict(r.loop().raster_last()); })
      .def("pfpc_weights",
           [](py::object self) {
             return pfpc_view(self.cast<ex::SteppedRun&>().loop().network(), self);
           })
      .def("mfvn_weights",
           [](py::object self) {
             return mfvn_view(self.cast<ex::SteppedRun&>().loop().network(), self);
           })
      .def("save_state", &ex::SteppedRun::save_state, py::arg("path"), py::arg("run_dir") = "",
           py::call_guard<py::gil_scoped_release>())
      .def("write", &ex::SteppedRun::write, py::arg("dir"), py::arg("force") = false,
           py::arg("save_state") = false, py::call_guard<py::gil_scoped_release>());
}
