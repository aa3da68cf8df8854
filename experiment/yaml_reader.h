// Reading a YAML file of the experiment (a paradigm, a sweep spec) key by key: every value is
// checked for its type and range, and every error is a ScenarioError naming the file, the line,
// the key and the fix.
#pragma once

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common/closest_word.h"
#include "common/number_format.h"
#include "experiment/scenario.h"

namespace vorbench::experiment {

struct Reader {
  std::string file;

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& message) const {
    throw ScenarioError(file, at.Mark().line >= 0 ? at.Mark().line + 1 : 1, key, message);
  }

  std::string scalar(const YAML::Node& value, const std::string& key,
                     const std::string& expectation) const {
    if (value.IsNull()) fail(value, key, "has no value. Fix: write " + expectation);
    if (!value.IsScalar())
      fail(value, key, "wrong type: not a single value. Fix: write " + expectation);
    return value.Scalar();
  }

  double number(const YAML::Node& value, const std::string& key, double min, double max,
                bool min_open, const std::string& what) const {
    const std::string expectation = what + ", a number in " + (min_open ? "(" : "[") +
                                    vorbench::format_number(min, 6) + ", " +
                                    vorbench::format_number(max, 6) + "]";
    const std::string text = scalar(value, key, expectation);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    const bool ok = !text.empty() && *end == '\0' && errno == 0 && std::isfinite(v) &&
                    value.Tag() != "!" && (min_open ? v > min : v >= min) && v <= max;
    if (!ok)
      fail(value, key, "invalid value '" + text.substr(0, 64) + "'. Fix: write " + expectation);
    return v;
  }

  int whole(const YAML::Node& value, const std::string& key, long min, long max,
            const std::string& what) const {
    const std::string expectation =
        what + ", a whole number in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
    const std::string text = scalar(value, key, expectation);
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno != 0 || value.Tag() == "!" || v < min || v > max)
      fail(value, key, "invalid value '" + text.substr(0, 64) + "'. Fix: write " + expectation);
    return static_cast<int>(v);
  }

  bool boolean(const YAML::Node& value, const std::string& key) const {
    const std::string text = scalar(value, key, "true or false");
    if (value.Tag() != "!" && text == "true") return true;
    if (value.Tag() != "!" && text == "false") return false;
    fail(value, key, "invalid value '" + text.substr(0, 64) + "'. Fix: write true or false");
  }

  std::string file_name(const YAML::Node& value, const std::string& key) const {
    const std::string text = scalar(value, key, "a file name");
    if (!is_valid_scenario_name(text))
      fail(value, key,
           "invalid value '" + text.substr(0, 64) + "'. Fix: write 1 to " +
               std::to_string(kMaxScenarioNameLength) +
               " letters, digits, '_', '-' or '.' (it names a folder), e.g. gain_down");
    return text;
  }

  // The keys of a map, each once and each known.
  void check_keys(const YAML::Node& map, const std::string& prefix,
                  const std::vector<std::string>& known) const {
    std::map<std::string, int> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node key_node = it->first;
      if (!key_node.IsScalar())
        fail(key_node, prefix, "keys must be plain names. Fix: write a name before ':'");
      const std::string key = key_node.Scalar();
      const int line = key_node.Mark().line + 1;
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        const std::string best = vorbench::closest_word(key, known);
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        fail(key_node, prefix + key,
             "unknown key. Fix: " +
                 (best.empty() ? "use one of " + list : "did you mean '" + prefix + best + "'?"));
      }
      const auto [at, inserted] = seen.emplace(key, line);
      if (!inserted)
        fail(key_node, prefix + key,
             "given twice (first at line " + std::to_string(at->second) + "). Fix: keep one");
    }
  }
};

// Loads PATH, a YAML map of keys: a missing file, a syntax error or another kind of document is a
// ScenarioError naming the file (and line) and the fix. `what` names the file's kind ("sweep"),
// `keys` the keys it expects, `example` a file to look at.
inline YAML::Node load_yaml_map(const std::string& path, const std::string& what,
                                const std::string& keys, const std::string& example) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ScenarioError(path, 0, "",
                        "no such " + what + " file. Fix: check the path (e.g. " + example + ")");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(path, e.mark.line + 1, "",
                        "YAML syntax error: " + e.msg + ". Fix: correct the syntax there");
  } catch (const YAML::BadFile&) {
    throw ScenarioError(path, 0, "", "cannot read the file. Fix: check its permissions");
  }
  if (!root.IsMap())
    throw ScenarioError(path, root.IsNull() ? 1 : root.Mark().line + 1, "",
                        "a " + what + " must be a map of keys (" + keys + "). Fix: see " + example);
  return root;
}

}  // namespace vorbench::experiment
