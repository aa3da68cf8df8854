#include "experiment/sweep.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "common/atomic_file.h"
#include "common/number_format.h"
#include "engine/state_io.h"
#include "experiment/paradigm.h"
#include "experiment/yaml_reader.h"

namespace vorbench::experiment {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTopKeys[] = {"name",  "scenarios", "paradigms", "trials", "backend",
                                    "seeds", "set",       "grid",      "zip",    "slurm"};
constexpr const char* kSlurmKeys[] = {"partition",    "time",          "mem",  "account",
                                      "max_parallel", "cpus_per_task", "extra"};
constexpr const char* kManifest = "manifest.tsv";
constexpr const char* kSpecCopy = "spec.yaml";
constexpr const char* kRunsDir = "runs";
constexpr const char* kLogsDir = "logs";
constexpr const char* kSlurmDir = "slurm";
constexpr const char* kCsv = "sweep.csv";
constexpr const char* kParadigmsCsv = "sweep_paradigms.csv";

// What a value written into the manifest (tab-separated, sets joined by ';') may not contain.
void check_manifest_text(const Reader& r, const YAML::Node& at, const std::string& key,
                         const std::string& text) {
  if (text.empty() || text.find_first_of("\t\n\r;") != std::string::npos)
    r.fail(at, key,
           "invalid value '" + text.substr(0, 64) +
               "': a swept or fixed value must be non-empty, without tabs, line breaks or ';'. "
               "Fix: write a plain value, e.g. 0.3");
}

std::vector<std::string> scalar_list(const Reader& r, const YAML::Node& node,
                                     const std::string& key, const std::string& example) {
  if (!node.IsSequence() || node.size() == 0)
    r.fail(node, key, "must be a non-empty list. Fix: write e.g. " + example);
  std::vector<std::string> values;
  std::set<std::string> seen;
  for (const auto& v : node) {
    const std::string text = r.scalar(v, key, "a value, e.g. " + example);
    check_manifest_text(r, v, key, text);
    if (!seen.insert(text).second)
      r.fail(v, key, "value '" + text + "' given twice. Fix: keep one");
    values.push_back(text);
  }
  return values;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string safe_name(const std::string& text) {
  std::string out;
  for (char c : text)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-' ||
            c == '=')
               ? c
               : '_';
  return out;
}

// The run's RunOptions: its scenario, every --set and its seed, the rest from `base`.
RunOptions run_options(const SweepRun& run, const RunOptions& base) {
  RunOptions o = base;
  o.scenario = run.scenario;
  o.sets = run.sets;
  o.seed = run.seed;
  return o;
}

std::string config_hash(const RunOptions& o) {
  ExperimentConfig config;
  ParamRegistry registry = make_registry(&config);
  const Scenario sc = resolve_scenario(o, &config, registry);
  const std::string yaml = scenario_config_yaml(sc, registry);
  return hex64(vorbench::fnv1a(yaml.data(), yaml.size()));
}

// The paradigm options of a paradigm line (out_dir: its folder).
ParadigmOptions paradigm_options(const SweepRun& run, const RunOptions& base,
                                 const std::string& out_dir) {
  ParadigmOptions p;
  p.file = run.paradigm;
  p.out_dir = out_dir;
  p.scenarios_dir = base.scenarios_dir;
  p.source_dir = base.source_dir;
  p.sets = run.sets;
  p.seed = run.seed;
  p.plots = base.plots;
  return p;
}

std::string line_hash(const SweepRun& run, const RunOptions& base) {
  if (run.paradigm.empty()) return config_hash(run_options(run, base));
  const std::string text = paradigm_config_text(paradigm_options(run, base, "paradigm"));
  return hex64(vorbench::fnv1a(text.data(), text.size()));
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!text.empty() && text.back() == sep) parts.emplace_back();
  return parts;
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string csv_number(double v) { return std::isfinite(v) ? vorbench::format_number(v, 10) : ""; }

}  // namespace

SweepSpec load_sweep_spec(const std::string& path, const std::string& scenarios_dir,
                          const std::string& paradigms_dir) {
  const YAML::Node root =
      load_yaml_map(path, "sweep", "scenarios, seeds, grid or zip", "sweeps/example.yaml");
  const Reader r{path};
  r.check_keys(root, "", {std::begin(kTopKeys), std::end(kTopKeys)});
  if (!root["seeds"])
    throw ScenarioError(path, 1, "seeds", "missing. Fix: add `seeds:` (see sweeps/example.yaml)");
  if (!root["scenarios"] && !root["paradigms"])
    throw ScenarioError(path, 1, "scenarios",
                        "missing (and no paradigms). Fix: add `scenarios:` or `paradigms:` (see "
                        "sweeps/example.yaml, sweeps/paradigm_example.yaml)");
  SweepSpec spec;
  spec.file = path;
  spec.name = root["name"] ? r.file_name(root["name"], "name") : fs::path(path).stem().string();

  // Scenarios: names in scenarios/, or paths relative to the SPEC's folder.
  const YAML::Node scenarios = root["scenarios"];
  for (const std::string& given : scenarios ? scalar_list(r, scenarios, "scenarios", "[h30, h150]")
                                            : std::vector<std::string>{}) {
    std::string s = given;
    const bool is_path =
        s.find('/') != std::string::npos || s.ends_with(".yaml") || s.ends_with(".yml");
    if (is_path && !fs::path(s).is_absolute())
      s = fs::absolute(fs::path(path).parent_path() / s).lexically_normal().string();
    ExperimentConfig config;
    ParamRegistry registry = make_registry(&config);
    try {
      load_scenario(s, scenarios_dir, registry);
    } catch (const std::exception& e) {
      r.fail(scenarios, "scenarios", "'" + given + "' does not load: " + e.what());
    }
    spec.scenarios.push_back(s);
  }

  // Paradigms: names in paradigms/, or paths relative to the SPEC's folder. Each one's base
  // scenario (what a value is checked against) and the keys its blocks set themselves.
  std::vector<std::string> check_scenarios = spec.scenarios;
  std::map<std::string, std::string> block_keys;  // key -> "paradigm 'NAME' block N"
  std::string stateful;                           // the first paradigm from a saved state
  const YAML::Node paradigms = root["paradigms"];
  const std::string pdir = paradigms_dir.empty()
                               ? (fs::path(scenarios_dir).parent_path() / "paradigms").string()
                               : paradigms_dir;
  for (const std::string& given :
       paradigms ? scalar_list(r, paradigms, "paradigms", "[gain_down_up, mine.yaml]")
                 : std::vector<std::string>{}) {
    const bool is_path =
        given.find('/') != std::string::npos || given.ends_with(".yaml") || given.ends_with(".yml");
    std::string file = is_path ? given : (fs::path(pdir) / (given + ".yaml")).string();
    if (!fs::path(file).is_absolute())
      file = fs::absolute(fs::path(path).parent_path() / file).lexically_normal().string();
    if (!fs::exists(file))
      r.fail(paradigms, "paradigms",
             "'" + given + "': no paradigm file " + file +
                 ". Fix: give a name of paradigms/ (e.g. gain_down_up) or a path to a paradigm "
                 "file (relative to the SPEC's folder)");
    ExperimentConfig config;
    ParamRegistry registry = make_registry(&config);
    Paradigm p;
    try {
      p = load_paradigm(file, scenarios_dir, registry);
    } catch (const std::exception& e) {
      r.fail(paradigms, "paradigms", "'" + given + "' does not load: " + e.what());
    }
    if (!p.state.empty() && stateful.empty()) stateful = "'" + p.name + "' continues " + p.state;
    const Scenario base = load_scenario(p.scenario, scenarios_dir, registry);
    for (std::size_t i = 0; i < p.blocks.size(); ++i) {
      std::vector<std::string> sets = block_sets(p.blocks[i], base);
      sets.push_back("trials=");
      for (const auto& kv : sets)
        block_keys.emplace(kv.substr(0, kv.find('=')), "paradigm '" + p.name + "' (" + file +
                                                           ") block " + std::to_string(i + 1) +
                                                           " (line " +
                                                           std::to_string(p.blocks[i].line) + ")");
    }
    check_scenarios.push_back(p.scenario);
    spec.paradigms.push_back(file);
  }
  auto refuse_block_key = [&](const YAML::Node& at, const std::string& key,
                              const std::string& where) {
    const auto it = block_keys.find(key);
    if (it != block_keys.end())
      r.fail(at, where + key,
             "is set by " + it->second +
                 " itself (every block gives its trials, visual_gain, dark and learning), so "
                 "this value would not reach it. Fix: change it in the paradigm's blocks, or "
                 "put the paradigms in a SPEC of their own without this key");
  };

  if (const YAML::Node t = root["trials"]) refuse_block_key(t, "trials", "");
  if (const YAML::Node t = root["trials"])
    spec.sets.push_back("trials=" + std::to_string(r.whole(t, "trials", 1, 100000, "trials")));
  if (const YAML::Node b = root["backend"])
    spec.sets.push_back("backend=" + r.scalar(b, "backend", "kinematic, sim or yarp"));

  // Seeds: a list, or {first: S, count: N}.
  const YAML::Node seeds = root["seeds"];
  if (seeds.IsMap()) {
    r.check_keys(seeds, "seeds.", {"first", "count"});
    if (!seeds["count"]) r.fail(seeds, "seeds.count", "missing. Fix: add `count: N`");
    const int first = seeds["first"]
                          ? r.whole(seeds["first"], "seeds.first", 0, 2000000000, "the first seed")
                          : 1;
    const int count = r.whole(seeds["count"], "seeds.count", 1, 100000, "the number of seeds");
    for (int i = 0; i < count; ++i) spec.seeds.push_back(static_cast<std::uint64_t>(first) + i);
  } else {
    for (const std::string& text :
         scalar_list(r, seeds, "seeds", "[1, 2, 3] or {first: 1, count: 8}")) {
      std::uint64_t v = 0;
      const bool ok = !text.empty() && text.size() <= 19 &&
                      text.find_first_not_of("0123456789") == std::string::npos;
      if (!ok)
        r.fail(seeds, "seeds",
               "invalid seed '" + text.substr(0, 64) +
                   "'. Fix: write whole numbers in [0, 9999999999999999999]");
      v = std::stoull(text);
      spec.seeds.push_back(v);
    }
  }

  if (!stateful.empty() && spec.seeds.size() > 1)
    r.fail(seeds, "seeds",
           "paradigm " + stateful +
               ", a saved state whose random streams go on: every seed would run the same. "
               "Fix: give one seed, or a paradigm that starts from a fresh network (no state:)");

  std::map<std::string, int> key_line;  // every key set or swept, where
  auto claim = [&](const YAML::Node& key_node, const std::string& key, const std::string& where) {
    if (key == "seed" || key == "name" || key == "load_state")
      r.fail(key_node, where + key,
             "cannot be set or swept here (seeds: gives the seeds; a run's name and state are "
             "its own). Fix: remove it");
    refuse_block_key(key_node, key, where);
    const int line = key_node.Mark().line + 1;
    const auto [at, inserted] = key_line.emplace(key, line);
    if (!inserted)
      r.fail(key_node, where + key,
             "is also given at line " + std::to_string(at->second) +
                 " (set, grid and zip keys must differ). Fix: keep one");
  };
  if (root["trials"]) key_line.emplace("trials", root["trials"].Mark().line + 1);
  if (root["backend"]) key_line.emplace("backend", root["backend"].Mark().line + 1);

  // Each value is tried with the first scenario, so that a bad key or value is named here.
  auto check_value = [&](const YAML::Node& at, const std::string& where, const std::string& key,
                         const std::string& value) {
    ExperimentConfig config;
    ParamRegistry registry = make_registry(&config);
    try {
      Scenario sc = load_scenario(check_scenarios.front(), scenarios_dir, registry);
      apply_set(sc, key + "=" + value, registry, where);
    } catch (const ScenarioError& e) {
      // Its message without the "SOURCE: key 'KEY': " it starts with: this error names them.
      const std::string m = e.what();
      const std::size_t start = e.key().empty() ? std::string::npos : m.find("': ");
      r.fail(at, where + key, start == std::string::npos ? m : m.substr(start + 3));
    } catch (const std::exception& e) {
      r.fail(at, where + key, e.what());
    }
  };
  if (const YAML::Node set = root["set"]) {
    if (!set.IsMap()) r.fail(set, "set", "must be a map KEY: VALUE. Fix: e.g. `set: {trials: 50}`");
    for (auto it = set.begin(); it != set.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      claim(it->first, key, "set.");
      const std::string value = r.scalar(it->second, "set." + key, "a value");
      check_manifest_text(r, it->second, "set." + key, value);
      check_value(it->second, "set.", key, value);
      spec.sets.push_back(key + "=" + value);
    }
  }
  std::size_t zip_length = 0;
  for (const char* block : {"grid", "zip"}) {
    const YAML::Node node = root[block];
    if (!node) continue;
    const std::string where = std::string(block) + ".";
    if (!node.IsMap() || node.size() == 0)
      r.fail(node, block,
             "must be a map KEY: [VALUES]. Fix: e.g. `" + std::string(block) +
                 ": {calibration.teaching_w_nS: [0.2, 0.3]}`");
    for (auto it = node.begin(); it != node.end(); ++it) {
      SweepAxis axis;
      axis.key = it->first.as<std::string>();
      axis.zipped = std::string(block) == "zip";
      claim(it->first, axis.key, where);
      axis.values = scalar_list(r, it->second, where + axis.key, "[0.2, 0.3, 0.4]");
      for (std::size_t i = 0; i < axis.values.size(); ++i)
        check_value(it->second[i], where, axis.key, axis.values[i]);
      if (axis.zipped) {
        if (zip_length && axis.values.size() != zip_length)
          r.fail(it->second, where + axis.key,
                 "has " + std::to_string(axis.values.size()) + " values, the zip's first key " +
                     std::to_string(zip_length) +
                     " (zipped keys vary together). Fix: give every zip key as many values");
        zip_length = axis.values.size();
      }
      spec.axes.push_back(axis);
    }
  }
  if (const YAML::Node s = root["slurm"]) {
    if (!s.IsMap()) r.fail(s, "slurm", "must be a map. Fix: e.g. `slurm: {partition: debug}`");
    r.check_keys(s, "slurm.", {std::begin(kSlurmKeys), std::end(kSlurmKeys)});
    for (auto [key, field] : {std::pair{"partition", &spec.slurm.partition},
                              {"time", &spec.slurm.time},
                              {"mem", &spec.slurm.mem},
                              {"account", &spec.slurm.account}})
      if (s[key]) *field = r.scalar(s[key], std::string("slurm.") + key, "a value");
    if (s["max_parallel"])
      spec.slurm.max_parallel = r.whole(s["max_parallel"], "slurm.max_parallel", 0, 100000,
                                        "tasks at a time (0: no limit)");
    if (s["cpus_per_task"])
      spec.slurm.cpus_per_task =
          r.whole(s["cpus_per_task"], "slurm.cpus_per_task", 1, 1024, "cores per task");
    if (s["extra"]) spec.slurm.extra = scalar_list(r, s["extra"], "slurm.extra", "[--qos=low]");
  }
  return spec;
}

std::vector<SweepRun> expand_sweep(const SweepSpec& spec, const std::string& scenarios_dir) {
  // The points: the grid's product (first axis outermost), each with every zip index.
  std::vector<std::vector<std::pair<std::string, std::string>>> points{{}};
  std::vector<const SweepAxis*> zipped;
  for (const auto& axis : spec.axes) {
    if (axis.zipped) {
      zipped.push_back(&axis);
      continue;
    }
    std::vector<std::vector<std::pair<std::string, std::string>>> next;
    for (const auto& p : points)
      for (const auto& v : axis.values) {
        next.push_back(p);
        next.back().emplace_back(axis.key, v);
      }
    points = std::move(next);
  }
  if (!zipped.empty()) {
    std::vector<std::vector<std::pair<std::string, std::string>>> next;
    for (const auto& p : points)
      for (std::size_t i = 0; i < zipped.front()->values.size(); ++i) {
        next.push_back(p);
        for (const SweepAxis* a : zipped) next.back().emplace_back(a->key, a->values[i]);
      }
    points = std::move(next);
  }
  // A directory label per key: its last dotted part, unless two axes share it.
  std::map<std::string, std::string> label_of;
  std::map<std::string, int> last_count;
  auto last_part = [](const std::string& k) { return k.substr(k.rfind('.') + 1); };
  for (const auto& a : spec.axes) ++last_count[last_part(a.key)];
  for (const auto& a : spec.axes)
    label_of[a.key] = last_count[last_part(a.key)] > 1 ? a.key : last_part(a.key);

  const std::size_t total =
      (spec.scenarios.size() + spec.paradigms.size()) * points.size() * spec.seeds.size();
  const int width = std::max<int>(4, static_cast<int>(std::to_string(total - 1).size()));
  std::vector<SweepRun> runs;
  RunOptions base;
  base.scenarios_dir = scenarios_dir;
  // The lines of one scenario (paradigm: its file) named `label` in the directory names.
  auto add_lines = [&](const std::string& scenario, const std::string& paradigm,
                       const std::string& label) {
    for (const auto& point : points)
      for (std::uint64_t seed : spec.seeds) {
        SweepRun run;
        run.index = static_cast<int>(runs.size());
        run.scenario = scenario;
        run.paradigm = paradigm;
        run.swept = point;
        run.seed = seed;
        run.sets = spec.sets;
        for (const auto& [k, v] : point) run.sets.push_back(k + "=" + v);
        try {
          run.config_hash = line_hash(run, base);
        } catch (const std::exception& e) {
          std::string sets;
          for (const auto& s : run.sets) sets += " --set " + s;
          throw ScenarioError(spec.file, 0, "",
                              "run " + std::to_string(run.index) + " (" +
                                  (paradigm.empty() ? "" : "paradigm ") + label + sets +
                                  " --seed " + std::to_string(seed) +
                                  ") does not resolve: " + e.what());
        }
        std::string index = std::to_string(run.index);
        index.insert(0, static_cast<std::size_t>(width) - index.size(), '0');
        run.dir = index + "_" + label;
        for (const auto& [k, v] : point) run.dir += "_" + label_of[k] + "=" + v;
        run.dir = safe_name(run.dir + "_seed" + std::to_string(seed));
        runs.push_back(std::move(run));
      }
  };
  for (const auto& scenario : spec.scenarios) {
    ExperimentConfig config;
    ParamRegistry registry = make_registry(&config);
    add_lines(scenario, "", load_scenario(scenario, scenarios_dir, registry).name);
  }
  for (const auto& file : spec.paradigms) {
    ExperimentConfig config;
    ParamRegistry registry = make_registry(&config);
    const Paradigm p = load_paradigm(file, scenarios_dir, registry);
    add_lines(p.scenario, file, p.name);
  }
  return runs;
}

std::string manifest_tsv(const SweepSpec& spec, const std::vector<SweepRun>& runs) {
  const bool paradigms = !spec.paradigms.empty();
  std::ostringstream os;
  os << "index\tscenario" << (paradigms ? "\tparadigm" : "") << "\tseed";
  for (const auto& a : spec.axes) os << '\t' << a.key;
  os << "\tsets\tconfig_hash\trun_dir\n";
  for (const auto& run : runs) {
    os << run.index << '\t' << run.scenario;
    if (paradigms) os << '\t' << run.paradigm;
    os << '\t' << run.seed;
    for (const auto& kv : run.swept) os << '\t' << kv.second;
    std::string sets;
    for (const auto& s : run.sets) sets += (sets.empty() ? "" : ";") + s;
    os << '\t' << sets << '\t' << run.config_hash << '\t' << run.dir << '\n';
  }
  return os.str();
}

SweepManifest read_manifest(const std::string& sweep_dir) {
  const std::string path = (fs::path(sweep_dir) / kManifest).string();
  std::ifstream in(path);
  if (!in)
    throw RunFileError(path, 0,
                       "not found: not a sweep folder. Fix: give the --out of a `vorbench sweep`");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line, '\t');
  const bool paradigms = header.size() > 2 && header[2] == "paradigm";
  const std::size_t first_key = paradigms ? 4 : 3;  // the seed's column + 1
  if (header.size() < first_key + 3 || header[0] != "index" || header[1] != "scenario" ||
      header[first_key - 1] != "seed" || header[header.size() - 3] != "sets" ||
      header[header.size() - 2] != "config_hash" || header.back() != "run_dir")
    throw RunFileError(path, 1,
                       "is not a sweep manifest's header. Fix: expand the sweep again into a new "
                       "--out");
  SweepManifest m;
  m.paradigms = paradigms;
  m.keys.assign(header.begin() + static_cast<std::ptrdiff_t>(first_key), header.end() - 3);
  for (int n = 2; std::getline(in, line); ++n) {
    const std::vector<std::string> f = split(line, '\t');
    SweepRun run;
    const std::string& seed = f.size() == header.size() ? f[first_key - 1] : line;
    bool ok = f.size() == header.size() && f[0] == std::to_string(m.runs.size()) && !seed.empty() &&
              seed.find_first_not_of("0123456789") == std::string::npos && seed.size() <= 20 &&
              !f.back().empty() && f.back().find('/') == std::string::npos && f.back() != "..";
    if (ok) {
      run.index = static_cast<int>(m.runs.size());
      run.scenario = f[1];
      if (paradigms) run.paradigm = f[2];
      run.seed = std::stoull(seed);
      for (std::size_t k = 0; k < m.keys.size(); ++k)
        run.swept.emplace_back(m.keys[k], f[first_key + k]);
      const std::string& sets = f[f.size() - 3];
      if (!sets.empty()) run.sets = split(sets, ';');
      run.config_hash = f[f.size() - 2];
      run.dir = f.back();
    }
    if (!ok)
      throw RunFileError(
          path, n,
          "is not a manifest line (index " + std::to_string(m.runs.size()) + ", " +
              std::to_string(header.size()) +
              " tab-separated fields). Fix: expand the sweep again into a new --out");
    m.runs.push_back(std::move(run));
  }
  return m;
}

SweepManifest prepare_sweep(const SweepSpec& spec, const std::string& scenarios_dir,
                            const std::string& sweep_dir) {
  const std::vector<SweepRun> runs = expand_sweep(spec, scenarios_dir);
  const std::string text = manifest_tsv(spec, runs);
  const fs::path dir(sweep_dir);
  const fs::path manifest = dir / kManifest;
  std::error_code ec;
  if (fs::exists(manifest)) {
    std::ifstream in(manifest);
    const std::string old((std::istreambuf_iterator<char>(in)), {});
    if (old != text) {
      int line = 1;
      for (std::size_t i = 0; i < std::min(old.size(), text.size()) && old[i] == text[i]; ++i)
        line += old[i] == '\n';
      throw RunFileError(manifest.string(), line,
                         "holds another sweep (its manifest differs from " + spec.file +
                             "'s from this line on: other scenarios, values, seeds or "
                             "resolved configuration), so nothing was run. Fix: give another "
                             "--out, or the SPEC that made this sweep");
    }
  } else if (fs::exists(dir) && !fs::is_empty(dir, ec)) {
    throw RunFileError(sweep_dir, 0,
                       "holds files but no manifest.tsv: not a sweep folder, so nothing was "
                       "written there. Fix: give a new or empty folder as --out");
  }
  for (const char* sub : {kRunsDir, kLogsDir, kSlurmDir}) fs::create_directories(dir / sub);
  std::ifstream spec_in(spec.file, std::ios::binary);
  write_file_atomically((dir / kSpecCopy).string(),
                        std::string((std::istreambuf_iterator<char>(spec_in)), {}));
  if (!fs::exists(manifest)) write_file_atomically(manifest.string(), text);
  return read_manifest(sweep_dir);
}

const char* sweep_run_state_name(SweepRunState state) {
  switch (state) {
    case SweepRunState::kDone:
      return "done";
    case SweepRunState::kRunning:
      return "running";
    case SweepRunState::kFailed:
      return "failed";
    case SweepRunState::kPending:
      return "pending";
  }
  return "?";
}

std::string sweep_run_dir(const std::string& sweep_dir, const SweepRun& run) {
  return (fs::path(sweep_dir) / kRunsDir / run.dir).string();
}

SweepRunState sweep_run_state(const std::string& run_dir) {
  const fs::path d(run_dir);
  if (!fs::exists(d / run_file::kSummary) && !fs::exists(d / run_file::kRunning))
    return run_dir_locked(run_dir) ? SweepRunState::kRunning : SweepRunState::kPending;
  RunStatus status = RunStatus::kIncomplete;
  try {
    read_run_summary(run_dir, &status);
  } catch (const std::exception&) {
    return SweepRunState::kFailed;  // unreadable: run again
  }
  if (status == RunStatus::kComplete) return SweepRunState::kDone;
  if (status == RunStatus::kIncomplete && run_dir_locked(run_dir)) return SweepRunState::kRunning;
  return SweepRunState::kFailed;
}

SweepRunState paradigm_folder_state(const std::string& dir) {
  if (run_dir_locked(dir)) return SweepRunState::kRunning;
  std::error_code ec;
  bool empty = true;
  if (fs::is_directory(dir, ec))
    for (const auto& e : fs::directory_iterator(dir, ec))
      empty = empty && e.path().filename() == kRunLockFile;
  if (empty) return SweepRunState::kPending;
  try {
    const ParadigmRecord r = read_paradigm_record(dir);
    bool done = r.status == "complete" && r.blocks > 0 &&
                r.block_dirs.size() == static_cast<std::size_t>(r.blocks);
    for (const auto& b : r.block_dirs)
      done = done && sweep_run_state((fs::path(dir) / b).string()) == SweepRunState::kDone;
    return done ? SweepRunState::kDone : SweepRunState::kFailed;
  } catch (const std::exception&) {
    return SweepRunState::kFailed;  // no paradigm.json: killed, or half written
  }
}

SweepRunState sweep_run_state(const std::string& sweep_dir, const SweepRun& run) {
  const std::string dir = sweep_run_dir(sweep_dir, run);
  return run.paradigm.empty() ? sweep_run_state(dir) : paradigm_folder_state(dir);
}

RunResult run_sweep_task(const std::string& sweep_dir, int index, const RunOptions& base,
                         const ProgressFn& progress) {
  const SweepManifest m = read_manifest(sweep_dir);
  if (index < 0 || index >= static_cast<int>(m.runs.size()))
    throw std::invalid_argument("sweep task: index " + std::to_string(index) +
                                " is not a line of " + sweep_dir + "/manifest.tsv (0.." +
                                std::to_string(m.runs.size() - 1) +
                                "). Fix: give an index of the manifest");
  const SweepRun& run = m.runs[static_cast<std::size_t>(index)];
  RunOptions o = run_options(run, base);
  o.out_dir = sweep_run_dir(sweep_dir, run);
  o.plots = base.plots;
  RunResult result;
  result.scenario = run.dir;
  result.out_dir = o.out_dir;
  const SweepRunState state = sweep_run_state(sweep_dir, run);
  if (state == SweepRunState::kDone) {
    result.ok = true;
    result.error = "already complete";
    return result;
  }
  try {
    const std::string hash = line_hash(run, base);
    if (hash != run.config_hash) {
      result.error = "run " + std::to_string(index) + " now resolves to config hash " + hash +
                     ", the manifest says " + run.config_hash + " (its " +
                     (run.paradigm.empty() ? "scenario file" : "paradigm file, its scenario") +
                     " or the parameters' defaults changed since the sweep "
                     "was expanded), so it was not run. Fix: expand the sweep again into a new "
                     "--out";
      return result;
    }
  } catch (const std::exception& e) {
    result.error = e.what();
    return result;
  }
  o.force = state == SweepRunState::kFailed;  // a failed or killed run is replaced
  if (run.paradigm.empty()) return run_scenario(o, progress);
  ParadigmOptions p = paradigm_options(run, base, o.out_dir);
  p.force = o.force;
  try {
    const ParadigmResult r =
        run_paradigm(p, [&](int, int, int, int, int all_done, int all, double wall_s) {
          if (progress) progress(run.dir, all_done, all, wall_s);
        });
    result.ok = r.ok();
    result.error = r.error;
    result.interrupted_by = r.interrupted_by;
    if (!r.runs.empty()) result.first = r.runs.front().first, result.last = r.runs.back().last;
  } catch (const std::exception& e) {
    result.error = e.what();
  }
  return result;
}

namespace {
// sweep.csv's header for manifest `m`.
std::vector<std::string> sweep_csv_header(const SweepManifest& m) {
  std::vector<std::string> h(std::begin(kSweepCsvFirst), std::end(kSweepCsvFirst));
  if (m.paradigms) h.insert(h.begin() + 2, "paradigm");
  h.insert(h.end(), m.keys.begin(), m.keys.end());
  h.insert(h.end(), std::begin(kSweepCsvMetrics), std::end(kSweepCsvMetrics));
  h.push_back("config_hash");
  h.push_back("run_dir");
  return h;
}
}  // namespace

std::string sweep_csv(const std::string& sweep_dir, int* complete_runs) {
  const SweepManifest m = read_manifest(sweep_dir);
  std::ostringstream os;
  for (const std::string& c : sweep_csv_header(m)) os << (c == "index" ? "" : ",") << c;
  os << '\n';
  int complete = 0;
  for (const auto& run : m.runs) {
    const std::string dir = sweep_run_dir(sweep_dir, run);
    const SweepRunState state = sweep_run_state(sweep_dir, run);
    std::string scenario = run.scenario;
    std::optional<RunSummary> summary;
    if (!run.paradigm.empty()) {
      // A paradigm line: its base scenario and name; its measures are per block
      // (sweep_paradigms.csv).
      scenario = fs::path(run.scenario).stem().string();
      const std::string name = state == SweepRunState::kDone
                                   ? read_paradigm_record(dir).name
                                   : fs::path(run.paradigm).stem().string();
      complete += state == SweepRunState::kDone;
      os << run.index << ',' << scenario << ',' << name << ',' << sweep_run_state_name(state) << ','
         << run.seed;
      for (const auto& kv : run.swept) os << ',' << kv.second;
      os << ",,,,,,," << ',' << run.config_hash << ',' << run.dir << '\n';
      continue;
    }
    if (state == SweepRunState::kDone) {
      RunStatus status;
      summary = read_run_summary(dir, &status);
      scenario = summary->scenario;
    } else {
      scenario = fs::path(run.scenario).stem().string();  // a name, or a path's file stem
    }
    os << run.index << ',' << scenario << (m.paradigms ? "," : "") << ','
       << sweep_run_state_name(state) << ',' << run.seed;
    for (const auto& kv : run.swept) os << ',' << kv.second;
    if (summary && summary->first && summary->last) {
      ++complete;
      const TrialMetrics &f = *summary->first, &l = *summary->last;
      os << ',' << csv_number(f.mae_deg_s) << ',' << csv_number(l.mae_deg_s) << ','
         << csv_number(f.mae_deg_s > 0 ? l.mae_deg_s / f.mae_deg_s : NAN) << ','
         << csv_number(l.gain) << ',' << csv_number(l.phase_deg) << ',' << csv_number(f.cf_rate_hz)
         << ',' << csv_number(l.cf_rate_hz);
    } else {
      os << ",,,,,,,";
    }
    os << ',' << run.config_hash << ',' << run.dir << '\n';
  }
  if (complete_runs) *complete_runs = complete;
  return os.str();
}

SweepTable parse_sweep_csv(const std::string& text, const std::string& path,
                           const SweepManifest& manifest) {
  const std::string fix = ". Fix: write it again with `vorbench sweep report`";
  const std::vector<std::string> header = sweep_csv_header(manifest);
  const std::size_t p = manifest.paradigms ? 1 : 0;  // the paradigm column shifts the rest
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || split(line, ',') != header)
    throw RunFileError(path, 1,
                       "is not the header of this sweep's sweep.csv (its manifest's keys)" + fix);
  SweepTable table;
  table.keys = manifest.keys;
  table.paradigms = manifest.paradigms;
  const std::size_t first_metric = 4 + p + manifest.keys.size();
  int n = 1;
  for (; std::getline(in, line); ++n) {
    if (in.eof() && !text.empty() && text.back() != '\n')
      throw RunFileError(path, n + 1, "truncated: the last line has no line end" + fix);
    const std::vector<std::string> f = split(line, ',');
    const std::size_t i = table.rows.size();
    if (i >= manifest.runs.size())
      throw RunFileError(path, n + 1, "has more rows than the manifest has runs" + fix);
    const SweepRun& run = manifest.runs[i];
    const auto bad = [&](const std::string& what) {
      return RunFileError(path, n + 1, what + " (manifest line " + std::to_string(i) + ")" + fix);
    };
    if (f.size() != header.size())
      throw bad("has " + std::to_string(f.size()) + " fields, the header " +
                std::to_string(header.size()));
    if (f[0] != std::to_string(i) || f.back() != run.dir || f[3 + p] != std::to_string(run.seed))
      throw bad("does not match the manifest (index, seed or run_dir)");
    SweepRow row;
    row.index = static_cast<int>(i);
    row.scenario = f[1];
    if (p) row.paradigm = f[2];
    row.status = f[2 + p];
    bool known = false;
    for (auto s : {SweepRunState::kDone, SweepRunState::kRunning, SweepRunState::kFailed,
                   SweepRunState::kPending})
      known = known || row.status == sweep_run_state_name(s);
    if (!known) throw bad("status '" + row.status + "' is not done, running, failed or pending");
    row.seed = run.seed;
    row.swept.assign(f.begin() + 4 + static_cast<std::ptrdiff_t>(p),
                     f.begin() + static_cast<std::ptrdiff_t>(first_metric));
    for (int k = 0; k < kSweepCsvMetricCount; ++k) {
      const std::string& v = f[first_metric + static_cast<std::size_t>(k)];
      row.metrics[k] = NAN;
      if (v.empty()) continue;
      char* end = nullptr;
      row.metrics[k] = std::strtod(v.c_str(), &end);
      if (end != v.c_str() + v.size())
        throw bad(std::string(kSweepCsvMetrics[k]) + " '" + v + "' is not a number");
    }
    row.config_hash = f[f.size() - 2];
    row.run_dir = f.back();
    table.rows.push_back(std::move(row));
  }
  if (table.rows.size() != manifest.runs.size())
    throw RunFileError(path, n,
                       "has " + std::to_string(table.rows.size()) + " rows, the manifest " +
                           std::to_string(manifest.runs.size()) + " runs" + fix);
  return table;
}

SweepTable read_sweep_table(const std::string& sweep_dir, bool fresh) {
  const SweepManifest m = read_manifest(sweep_dir);
  const fs::path path = fs::path(sweep_dir) / kCsv;
  if (fresh || !fs::exists(path)) return parse_sweep_csv(sweep_csv(sweep_dir), path.string(), m);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RunFileError(path.string(), 0, "cannot be opened");
  return parse_sweep_csv(std::string((std::istreambuf_iterator<char>(in)), {}), path.string(), m);
}

std::string sweep_paradigms_csv(const std::string& sweep_dir) {
  const SweepManifest m = read_manifest(sweep_dir);
  std::ostringstream os;
  for (const char* c : kSweepParadigmFirst) os << (c == kSweepParadigmFirst[0] ? "" : ",") << c;
  for (const auto& k : m.keys) os << ',' << k;
  for (const char* c : kSweepParadigmBlockColumns) os << ',' << c;
  os << '\n';
  for (const auto& run : m.runs) {
    if (run.paradigm.empty() || sweep_run_state(sweep_dir, run) != SweepRunState::kDone) continue;
    const std::string dir = sweep_run_dir(sweep_dir, run);
    const ParadigmRecord record = read_paradigm_record(dir);
    // The paradigm's own table: each block's name, visual gain and trials to criterion.
    const std::string table_path = (fs::path(dir) / "paradigm.csv").string();
    std::ifstream in(table_path);
    std::string line;
    std::getline(in, line);
    const std::vector<std::string> header = split(line, ',');
    auto column = [&](const char* name) {
      const auto it = std::find(header.begin(), header.end(), name);
      if (it == header.end())
        throw RunFileError(table_path, 1,
                           std::string("has no column ") + name +
                               ". Fix: run the paradigm again (delete its folder, then resume "
                               "the sweep)");
      return static_cast<std::size_t>(it - header.begin());
    };
    const std::size_t c_name = column("name"), c_dir = column("run_dir"),
                      c_gain = column("visual_gain"), c_ttc = column("trials_to_criterion"),
                      c_criterion = column("criterion");
    for (std::size_t b = 0; b < record.block_dirs.size(); ++b) {
      std::vector<std::string> f;
      if (std::getline(in, line)) f = split(line, ',');
      if (f.size() != header.size() || f[c_dir] != record.block_dirs[b])
        throw RunFileError(table_path, static_cast<int>(b) + 2,
                           "is not the row of block " + record.block_dirs[b] +
                               " that paradigm.json lists. Fix: run the paradigm again (delete "
                               "its folder, then resume the sweep)");
      const std::string block_dir = (fs::path(dir) / record.block_dirs[b]).string();
      RunStatus status;
      const RunSummary summary = read_run_summary(block_dir, &status);
      if (!summary.last)
        throw RunFileError(block_dir + "/" + run_file::kSummary, 0,
                           "has no last trial. Fix: run the paradigm again");
      os << run.index << ',' << record.name << ',' << run.seed;
      for (const auto& kv : run.swept) os << ',' << kv.second;
      os << ',' << b + 1 << ',' << f[c_name] << ',' << summary.trials << ',' << f[c_gain] << ','
         << csv_number(summary.last->gain) << ',' << csv_number(summary.last->mae_deg_s) << ','
         << f[c_ttc] << ',' << f[c_criterion] << ',' << run.dir << '/' << record.block_dirs[b]
         << '\n';
    }
  }
  return os.str();
}

int write_sweep_csv(const std::string& sweep_dir) {
  int complete = 0;
  const std::string text = sweep_csv(sweep_dir, &complete);
  if (read_manifest(sweep_dir).paradigms)
    write_file_atomically((fs::path(sweep_dir) / kParadigmsCsv).string(),
                          sweep_paradigms_csv(sweep_dir));
  write_file_atomically((fs::path(sweep_dir) / kCsv).string(), text);
  return complete;
}

std::string slurm_array_spec(const std::vector<int>& indices, int max_parallel) {
  std::string spec;
  for (std::size_t i = 0; i < indices.size();) {
    std::size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    if (!spec.empty()) spec += ',';
    spec += std::to_string(indices[i]);
    if (j > i) spec.append(1, '-').append(std::to_string(indices[j]));
    i = j + 1;
  }
  if (max_parallel > 0) spec.append(1, '%').append(std::to_string(max_parallel));
  return spec;
}

std::string write_slurm_scripts(const std::string& sweep_dir, const SweepSpec& spec,
                                const std::vector<int>& indices, const std::string& binary) {
  const fs::path dir = fs::absolute(sweep_dir).lexically_normal();
  const fs::path slurm = dir / kSlurmDir;
  fs::create_directories(slurm);
  const SlurmOptions& s = spec.slurm;
  auto header = [&](const std::string& job, const std::string& log) {
    std::ostringstream os;
    os << "#!/bin/bash\n"
          "# Written by `vorbench sweep --executor slurm` for the sweep in "
       << dir.string() << ".\n#SBATCH --job-name=" << job
       << "\n#SBATCH --output=" << (dir / kLogsDir / log).string()
       << "\n#SBATCH --cpus-per-task=" << s.cpus_per_task << "\n";
    if (!s.partition.empty()) os << "#SBATCH --partition=" << s.partition << "\n";
    if (!s.time.empty()) os << "#SBATCH --time=" << s.time << "\n";
    if (!s.mem.empty()) os << "#SBATCH --mem=" << s.mem << "\n";
    if (!s.account.empty()) os << "#SBATCH --account=" << s.account << "\n";
    for (const auto& e : s.extra) os << "#SBATCH " << e << "\n";
    return os.str();
  };
  const std::string job = "vorbench-sweep-" + spec.name;
  // Each task is one run of the manifest: its line is the array index. A task that finds its run
  // complete ends at once; SIGTERM (scancel, the time limit) ends the run interrupted.
  write_file_atomically((slurm / "array.sbatch").string(),
                        header(job, "slurm-%A_%a.log") + "#SBATCH --array=" +
                            slurm_array_spec(indices, s.max_parallel) + "\nexec " + quoted(binary) +
                            " sweep task " + quoted(dir.string()) + " \"$SLURM_ARRAY_TASK_ID\"\n");
  write_file_atomically((slurm / "gather.sbatch").string(),
                        header(job + "-gather", "slurm-gather-%j.log") + "exec " + quoted(binary) +
                            " sweep report " + quoted(dir.string()) + "\n");
  const std::string submit = (slurm / "submit.sh").string();
  write_file_atomically(
      submit,
      "#!/bin/bash\n"
      "# Submits the sweep's job array and its gather job (the report, after every task whatever\n"
      "# its end). Written by `vorbench sweep --executor slurm`, which runs it; with --dry-run,\n"
      "# run it yourself: bash " +
          submit + "\nset -euo pipefail\ncd " + quoted(slurm.string()) +
          "\narray=$(sbatch --parsable array.sbatch)\narray=${array%%;*}\n"
          "gather=$(sbatch --parsable --dependency=afterany:\"$array\" gather.sbatch)\n"
          "gather=${gather%%;*}\necho \"array $array gather $gather\" | tee -a jobs\n");
  fs::permissions(submit, fs::perms::owner_exec, fs::perm_options::add);
  return submit;
}

}  // namespace vorbench::experiment
