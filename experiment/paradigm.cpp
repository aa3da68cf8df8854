#include "experiment/paradigm.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "common/atomic_file.h"
#include "common/closest_word.h"
#include "common/markdown.h"
#include "common/number_format.h"
#include "engine/state_io.h"
#include "experiment/dir_lock.h"
#include "experiment/yaml_reader.h"

namespace vorbench::experiment {

namespace {

namespace fs = std::filesystem;

constexpr const char* kTopKeys[] = {"name",      "scenario",         "state",
                                    "criterion", "criterion_trials", "blocks"};
constexpr const char* kBlockKeys[] = {"trials",   "name",         "visual_gain",        "dark",
                                      "learning", "frequency_hz", "peak_velocity_deg_s"};

std::string num(double v) { return vorbench::format_number(v, 6); }

// Exact text of a number for a --set (read back to the same double).
std::string exact(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// A path the paradigm file gives: as written when absolute, else relative to the file's folder.
std::string beside(const std::string& paradigm_file, const std::string& path) {
  if (fs::path(path).is_absolute()) return path;
  return (fs::path(paradigm_file).parent_path() / path).lexically_normal().string();
}

}  // namespace

Paradigm load_paradigm(const std::string& path, const std::string& scenarios_dir,
                       const vorbench::ParamRegistry& registry) {
  const YAML::Node root =
      load_yaml_map(path, "paradigm", "name, scenario, blocks", "paradigms/gain_down_up.yaml");
  const Reader r{path};
  r.check_keys(root, "", {std::begin(kTopKeys), std::end(kTopKeys)});
  for (const char* key : {"name", "scenario", "blocks"})
    if (!root[key])
      throw ScenarioError(path, 1, key,
                          std::string("missing. Fix: add `") + key +
                              ":` (every paradigm gives name, scenario and blocks; see "
                              "paradigms/gain_down_up.yaml)");
  Paradigm p;
  p.file = path;
  p.name = r.file_name(root["name"], "name");

  const YAML::Node scenario_node = root["scenario"];
  const std::string scenario_text =
      r.scalar(scenario_node, "scenario", "a scenario name (e.g. h90) or a path");
  const bool looks_like_path = scenario_text.find('/') != std::string::npos ||
                               fs::path(scenario_text).extension() == ".yaml" ||
                               fs::path(scenario_text).extension() == ".yml";
  Scenario base;
  try {
    p.scenario = resolve_scenario_path(
        looks_like_path ? beside(path, scenario_text) : scenario_text, scenarios_dir);
    base = load_scenario(p.scenario, scenarios_dir, registry);
  } catch (const ScenarioError& e) {
    r.fail(scenario_node, "scenario", std::string("the base scenario is refused: ") + e.what());
  }
  if (root["state"])
    p.state = beside(path, r.scalar(root["state"], "state", "a state file or a run directory"));
  if (root["criterion"])
    p.criterion =
        r.number(root["criterion"], "criterion", 0, 10, true, "the largest |gain - visual_gain|");
  if (root["criterion_trials"])
    p.criterion_trials = r.whole(root["criterion_trials"], "criterion_trials", 1, 100000,
                                 "the consecutive trials within the criterion");

  const YAML::Node blocks = root["blocks"];
  if (!blocks.IsSequence() || blocks.size() == 0)
    r.fail(blocks, "blocks",
           "must be a list of blocks. Fix: write one `- trials: N` line per block (with "
           "visual_gain, dark, learning, frequency_hz, peak_velocity_deg_s as needed)");
  std::set<std::string> names;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const YAML::Node b = blocks[i];
    const std::string prefix = "blocks[" + std::to_string(i + 1) + "].";
    if (!b.IsMap())
      r.fail(b, prefix.substr(0, prefix.size() - 1),
             "a block must be a map. Fix: write `- trials: N` and the block's keys under it");
    r.check_keys(b, prefix, {std::begin(kBlockKeys), std::end(kBlockKeys)});
    ParadigmBlock block;
    block.line = b.Mark().line + 1;
    if (!b["trials"]) r.fail(b, prefix + "trials", "missing. Fix: add `trials: N` to the block");
    block.trials = r.whole(b["trials"], prefix + "trials", 1, 100000, "the block's trials");
    block.name =
        b["name"] ? r.file_name(b["name"], prefix + "name") : "block" + std::to_string(i + 1);
    if (!names.insert(block.name).second)
      r.fail(b["name"] ? b["name"] : b, prefix + "name",
             "'" + block.name + "' names an earlier block too. Fix: give each block its own name");
    if (b["visual_gain"])
      block.visual_gain = r.number(b["visual_gain"], prefix + "visual_gain", -3, 4, false,
                                   "the gain the visual world demands");
    if (b["dark"]) block.dark = r.boolean(b["dark"], prefix + "dark");
    if (b["learning"]) block.learning = r.boolean(b["learning"], prefix + "learning");
    if (b["frequency_hz"])
      block.frequency_hz =
          r.number(b["frequency_hz"], prefix + "frequency_hz", 0, 5, true, "a frequency in Hz");
    if (b["peak_velocity_deg_s"])
      block.peak_velocity_deg_s = r.number(b["peak_velocity_deg_s"], prefix + "peak_velocity_deg_s",
                                           0, 1e4, true, "a head peak velocity in deg/s");
    // The block's head amplitude against the neck (as the scenario's own).
    const double f = block.frequency_hz.value_or(base.frequency_hz);
    const double v = block.peak_velocity_deg_s.value_or(base.peak_velocity_deg_s);
    const NeckRange range = neck_range(base.plane);
    const double limit = std::min(-range.min_deg, range.max_deg);
    const double amplitude = v / (2 * std::numbers::pi * f);
    if (amplitude > limit)
      r.fail(b, prefix + (block.peak_velocity_deg_s ? "peak_velocity_deg_s" : "frequency_hz"),
             "head amplitude " + num(v) + " / (2 pi " + num(f) + ") = " + num(amplitude) +
                 " deg exceeds " + range.joint + "'s +-" + num(limit) +
                 " deg. Fix: lower peak_velocity_deg_s to at most " +
                 num(limit * 2 * std::numbers::pi * f) + " or raise frequency_hz");
    p.blocks.push_back(block);
  }
  return p;
}

std::vector<std::string> block_sets(const ParadigmBlock& b, const Scenario& base) {
  std::vector<std::string> sets = {"loop.visual_gain=" + exact(b.visual_gain),
                                   std::string("loop.dark=") + (b.dark ? "true" : "false")};
  if (!b.learning) {
    sets.push_back("plasticity.pfpc=false");
    sets.push_back("plasticity.mfvn=false");
  }
  // Each --set is checked against the neck on its own: the change that shrinks the amplitude
  // goes first, so that no intermediate motion is refused when the block's own fits.
  std::vector<std::string> motion;
  if (b.frequency_hz) motion.push_back("frequency_hz=" + exact(*b.frequency_hz));
  if (b.peak_velocity_deg_s) {
    const std::string peak = "peak_velocity_deg_s=" + exact(*b.peak_velocity_deg_s);
    if (*b.peak_velocity_deg_s < base.peak_velocity_deg_s)
      motion.insert(motion.begin(), peak);
    else
      motion.push_back(peak);
  }
  sets.insert(sets.end(), motion.begin(), motion.end());
  return sets;
}

std::optional<int> trials_to_criterion(const std::vector<double>& gains, double target,
                                       double criterion, int run) {
  int streak = 0;
  for (std::size_t i = 0; i < gains.size(); ++i) {
    streak = std::fabs(gains[i] - target) <= criterion ? streak + 1 : 0;
    if (streak >= run) return static_cast<int>(i) - run + 2;
  }
  return std::nullopt;
}

std::vector<BlockMeasures> measure_blocks(const Paradigm& p,
                                          const std::vector<std::vector<TrialSummary>>& rows) {
  std::vector<BlockMeasures> out;
  for (std::size_t i = 0; i < rows.size() && i < p.blocks.size(); ++i) {
    const ParadigmBlock& b = p.blocks[i];
    const auto& r = rows[i];
    BlockMeasures m;
    if (r.empty()) {
      out.push_back(m);
      continue;
    }
    m.first_trial = r.front().trial;
    m.gain_first = r.front().gain;
    m.gain_last = r.back().gain;
    std::vector<double> gains;
    double sum = 0;
    m.min_abs_error = INFINITY;
    for (const TrialSummary& s : r) {
      gains.push_back(s.gain);
      const double e = std::fabs(s.gain - b.visual_gain);
      sum += e;
      m.min_abs_error = std::min(m.min_abs_error, e);
    }
    m.mean_abs_error = sum / static_cast<double>(r.size());
    m.trials_to_criterion =
        trials_to_criterion(gains, b.visual_gain, p.criterion, p.criterion_trials);
    m.cf_first_hz = r.front().cf_rate_hz;
    m.cf_last_hz = r.back().cf_rate_hz;
    m.pfpc_last_nS = r.back().mean_pfpc_nS;
    m.mfvn_last_nS = r.back().mean_mfvn_nS;
    auto exposure = [&](std::size_t j) {
      const ParadigmBlock& x = p.blocks[j];
      // Before the first block the world was a normal one (G = 1): a trained state's or none.
      const double before = j > 0 ? p.blocks[j - 1].visual_gain : 1.0;
      return x.learning && !x.dark && x.visual_gain != before;
    };
    if (exposure(i)) {
      for (std::size_t j = i; j-- > 0;) {
        if (!exposure(j) || p.blocks[j].visual_gain != b.visual_gain) continue;
        m.exposure_of = static_cast<int>(j) + 1;
        const BlockMeasures& first = out[j];
        if (m.trials_to_criterion && first.trials_to_criterion)
          m.savings_ttc_ratio =
              static_cast<double>(*m.trials_to_criterion) / *first.trials_to_criterion;
        if (first.mean_abs_error > 0)
          m.savings_error_ratio = m.mean_abs_error / first.mean_abs_error;
        break;
      }
    }
    out.push_back(m);
  }
  return out;
}

namespace {
std::string opt_int(const std::optional<int>& v) { return v ? std::to_string(*v) : ""; }
std::string opt_num(const std::optional<double>& v) { return v ? num(*v) : ""; }
}  // namespace

std::string paradigm_csv(const Paradigm& p, const std::vector<std::string>& dirs,
                         const std::vector<BlockMeasures>& ms) {
  std::ostringstream os;
  os << "block,name,run_dir,first_trial,trials,visual_gain,dark,learning,frequency_hz,"
        "peak_velocity_deg_s,gain_first,gain_last,trials_to_criterion,min_abs_gain_error,"
        "mean_abs_gain_error,cf_first_hz,cf_last_hz,mean_pfpc_last_nS,mean_mfvn_last_nS,"
        "exposure_of,savings_ttc_ratio,savings_error_ratio,criterion\n";
  for (std::size_t i = 0; i < ms.size(); ++i) {
    const ParadigmBlock& b = p.blocks[i];
    const BlockMeasures& m = ms[i];
    os << i + 1 << "," << b.name << "," << dirs[i] << "," << m.first_trial << "," << b.trials << ","
       << num(b.visual_gain) << "," << (b.dark ? 1 : 0) << "," << (b.learning ? 1 : 0) << ","
       << opt_num(b.frequency_hz) << "," << opt_num(b.peak_velocity_deg_s) << ","
       << num(m.gain_first) << "," << num(m.gain_last) << "," << opt_int(m.trials_to_criterion)
       << "," << num(m.min_abs_error) << "," << num(m.mean_abs_error) << "," << num(m.cf_first_hz)
       << "," << num(m.cf_last_hz) << "," << num(m.pfpc_last_nS) << "," << num(m.mfvn_last_nS)
       << "," << (m.exposure_of ? std::to_string(m.exposure_of) : "") << ","
       << opt_num(m.savings_ttc_ratio) << "," << opt_num(m.savings_error_ratio) << ","
       << num(p.criterion) << "\n";
  }
  return os.str();
}

std::string paradigm_markdown(const Paradigm& p, const std::vector<std::string>& dirs,
                              const std::vector<BlockMeasures>& ms) {
  std::ostringstream os;
  os << "# Paradigm " << markdown_cell(p.name) << "\n\n"
     << "Base scenario `" << markdown_cell(p.scenario) << "`"
     << (p.state.empty() ? ", from a fresh network"
                         : ", from the state `" + markdown_cell(p.state) + "`")
     << ". Trials to criterion: the block's trial that begins the first run of "
     << p.criterion_trials << " consecutive trials with |gain - G| <= " << num(p.criterion)
     << ". Savings: a later exposure to the same G over the earlier one (trials to criterion, "
        "and mean |gain - G| over the block; below 1 = faster the second time).\n\n"
     << "| block | G | dark | learning | trials | gain first | gain last | trials to criterion | "
        "min / mean abs(gain - G) | CF first / last (Hz) | savings (ttc, error) | run |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < ms.size(); ++i) {
    const ParadigmBlock& b = p.blocks[i];
    const BlockMeasures& m = ms[i];
    std::string savings = "-";
    if (m.exposure_of)
      savings = "vs block " + std::to_string(m.exposure_of) + ": " +
                (m.savings_ttc_ratio ? num(*m.savings_ttc_ratio) : std::string("n/a")) + ", " +
                (m.savings_error_ratio ? num(*m.savings_error_ratio) : std::string("n/a"));
    std::string motion;
    if (b.frequency_hz || b.peak_velocity_deg_s)
      motion = " (" + (b.peak_velocity_deg_s ? num(*b.peak_velocity_deg_s) + " deg/s" : "") +
               (b.frequency_hz
                    ? std::string(b.peak_velocity_deg_s ? " " : "") + num(*b.frequency_hz) + " Hz"
                    : "") +
               ")";
    os << "| " << i + 1 << " " << markdown_cell(b.name) << motion << " | " << num(b.visual_gain)
       << " | " << (b.dark ? "yes" : "no") << " | " << (b.learning ? "on" : "off") << " | "
       << m.first_trial << ".." << m.first_trial + b.trials - 1 << " | "
       << vorbench::format_number(m.gain_first, 3) << " | "
       << vorbench::format_number(m.gain_last, 3) << " | "
       << (m.trials_to_criterion
               ? std::to_string(*m.trials_to_criterion)
               : "not reached (closest " + vorbench::format_number(m.min_abs_error, 3) + ")")
       << " | " << vorbench::format_number(m.min_abs_error, 3) << " / "
       << vorbench::format_number(m.mean_abs_error, 3) << " | "
       << vorbench::format_number(m.cf_first_hz, 3) << " / "
       << vorbench::format_number(m.cf_last_hz, 3) << " | " << savings << " | "
       << markdown_cell(dirs[i]) << " |\n";
  }
  return os.str();
}

std::vector<RunOptions> paradigm_block_runs(const Paradigm& p, const ParadigmOptions& o,
                                            const Scenario& base) {
  std::vector<RunOptions> runs;
  std::string previous_dir = p.state;
  for (std::size_t i = 0; i < p.blocks.size(); ++i) {
    const ParadigmBlock& b = p.blocks[i];
    const std::string number = std::to_string(i + 1);
    RunOptions r;
    r.scenario = p.scenario;
    r.scenarios_dir = o.scenarios_dir;
    r.source_dir = o.source_dir;
    r.backend = o.backend;
    r.trials = b.trials;
    r.seed = o.seed;
    r.sets = o.sets;
    for (const auto& s : block_sets(b, base)) r.sets.push_back(s);
    r.out_dir =
        (fs::path(o.out_dir) / (std::string(number.size() < 2 ? "0" : "") + number + "_" + b.name))
            .string();
    r.plots = o.plots;
    r.force = o.force;
    r.save_state = true;
    r.load_state = previous_dir;
    previous_dir = r.out_dir;
    runs.push_back(std::move(r));
  }
  return runs;
}

std::string paradigm_config_text(const ParadigmOptions& o) {
  ExperimentConfig config;
  ParamRegistry registry = make_registry(&config);
  Paradigm p = load_paradigm(o.file, o.scenarios_dir, registry);
  if (!o.load_state.empty()) p.state = o.load_state;
  Scenario base = load_scenario(p.scenario, o.scenarios_dir, registry);
  for (const auto& s : o.sets) apply_set(base, s, registry);
  std::ostringstream os;
  os << "paradigm: " << p.name << "\ncriterion: " << exact(p.criterion)
     << "\ncriterion_trials: " << p.criterion_trials << "\n";
  std::vector<RunOptions> runs = paradigm_block_runs(p, o, base);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    RunOptions r = runs[i];
    if (i > 0) r.load_state.clear();  // the previous block's: it lies in this paradigm's folder
    ExperimentConfig block_config;
    ParamRegistry block_registry = make_registry(&block_config);
    const Scenario sc = resolve_scenario(r, &block_config, block_registry);
    os << "block: " << fs::path(r.out_dir).filename().string() << "\n"
       << scenario_config_yaml(sc, block_registry);
  }
  if (!p.state.empty()) {
    fs::path state = fs::absolute(p.state);
    if (fs::is_directory(state)) state /= run_file::kStateEnd;
    std::ifstream in(state, std::ios::binary);
    if (!in)
      throw std::invalid_argument(p.file + ": state: '" + state.string() +
                                  "' does not exist, so the paradigm cannot start from it. Fix: "
                                  "save it first (vorbench run SCENARIO --save-state --out DIR) "
                                  "or give another state");
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx",
                  static_cast<unsigned long long>(vorbench::fnv1a(bytes.data(), bytes.size())));
    os << "state_fnv1a: " << hex << "\n";
  }
  return os.str();
}

ParadigmRecord read_paradigm_record(const std::string& dir) {
  const std::string path = (fs::path(dir) / kParadigmJson).string();
  const std::string fix = ". Fix: run the paradigm again (a sweep does so when it is resumed)";
  ParadigmRecord r;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw RunFileError(path, 0, "not found: the paradigm did not end" + fix);
  } catch (const YAML::Exception& e) {
    throw RunFileError(path, e.mark.line + 1, "is not JSON: " + e.msg + fix);
  }
  try {
    r.name = root["paradigm"].as<std::string>();
    r.status = root["status"].as<std::string>();
    r.blocks = root["blocks"].as<int>();
    for (const auto& d : root["block_dirs"]) r.block_dirs.push_back(d.as<std::string>());
    r.error = root["error"].as<std::string>();
  } catch (const YAML::Exception&) {
    throw RunFileError(path, 0,
                       "lacks paradigm, status, blocks, block_dirs or error, or one is of "
                       "another type" +
                           fix);
  }
  for (const auto& d : r.block_dirs)
    if (d.empty() || d.find('/') != std::string::npos || d == "..")
      throw RunFileError(path, 0, "block_dirs: '" + d + "' is not a folder's name" + fix);
  return r;
}

ParadigmResult run_paradigm(const ParadigmOptions& o, const ParadigmProgress& progress) {
  if (o.out_dir.empty())
    throw std::invalid_argument("--out: a paradigm needs an output folder. Fix: give --out DIR");
  ParadigmResult result;
  ExperimentConfig config;
  ParamRegistry registry = make_registry(&config);
  Paradigm& p = result.paradigm;
  p = load_paradigm(o.file, o.scenarios_dir, registry);
  if (!o.load_state.empty()) p.state = o.load_state;
  // Every block's options are checked before anything runs: a --set or a block that the base
  // scenario refuses is reported with nothing written.
  Scenario base = load_scenario(p.scenario, o.scenarios_dir, registry);
  for (const auto& s : o.sets) apply_set(base, s, registry);
  for (const ParadigmBlock& b : p.blocks) {
    Scenario check = base;
    for (const auto& s : block_sets(b, base)) apply_set(check, s, registry, p.file);
  }
  const fs::path out(o.out_dir);
  if (fs::exists(out / "paradigm.csv") && !o.force)
    throw std::invalid_argument(o.out_dir +
                                " holds a paradigm's results already (paradigm.csv). "
                                "Fix: give another --out, or --force to replace it");
  fs::create_directories(out);
  // One writer at a time; paradigm.json goes first, so that a folder being written again never
  // claims the earlier paradigm's end.
  const DirLock lock(o.out_dir);
  fs::remove(out / kParadigmJson);

  int total = 0;
  for (const auto& b : p.blocks) total += b.trials;
  std::vector<std::vector<TrialSummary>> rows;
  std::vector<std::string> dirs;
  int done_before = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<RunOptions> block_runs = paradigm_block_runs(p, o, base);
  for (std::size_t i = 0; i < p.blocks.size(); ++i) {
    const ParadigmBlock& b = p.blocks[i];
    dirs.push_back(fs::path(block_runs[i].out_dir).filename().string());
    RunOptions& r = block_runs[i];
    rows.emplace_back();
    auto& block_rows = rows.back();
    r.on_trial = [&, i](const TrialEvent& e) {
      block_rows.push_back(e.summary);
      if (progress)
        progress(static_cast<int>(i) + 1, static_cast<int>(p.blocks.size()), e.done, e.total,
                 done_before + e.done, total,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    };
    result.runs.push_back(run_scenario(r, nullptr));
    const RunResult& run = result.runs.back();
    done_before += static_cast<int>(block_rows.size());
    if (!run.ok) {
      result.interrupted_by = run.interrupted_by;
      result.error = "block " + std::to_string(i + 1) + " (" + b.name + "): " + run.error;
      if (block_rows.size() != static_cast<std::size_t>(b.trials)) {
        rows.pop_back();
        dirs.pop_back();
        break;
      }
    }
  }
  result.measures = measure_blocks(p, rows);
  result.csv_path = (out / "paradigm.csv").string();
  result.md_path = (out / "paradigm.md").string();
  write_file_atomically(result.csv_path, paradigm_csv(p, dirs, result.measures));
  write_file_atomically(result.md_path, paradigm_markdown(p, dirs, result.measures));
  if (o.plots && !result.measures.empty()) {
    std::string message;
    if (run_results_script(o.source_dir, "plot_paradigm.py", {o.out_dir}, &message))
      result.figure_path = (out / "paradigm.png").string();
    else
      result.error += (result.error.empty() ? "" : "; ") + ("paradigm figure failed: " + message);
  }
  std::ostringstream json;
  json << "{\n  \"schema_version\": 1,\n  \"paradigm\": " << json_string(p.name)
       << ",\n  \"file\": " << json_string(p.file) << ",\n  \"status\": "
       << json_string(result.ok()             ? "complete"
                      : result.interrupted_by ? "interrupted"
                                              : "failed")
       << ",\n  \"blocks\": " << p.blocks.size() << ",\n  \"block_dirs\": [";
  for (std::size_t i = 0; i < dirs.size(); ++i) json << (i ? ", " : "") << json_string(dirs[i]);
  json << "],\n  \"error\": " << json_string(result.error) << "\n}\n";
  write_file_atomically((out / kParadigmJson).string(), json.str());
  return result;
}

}  // namespace vorbench::experiment
