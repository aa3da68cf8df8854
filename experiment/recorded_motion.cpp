#include "experiment/recorded_motion.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "experiment/scenario.h"
#if VORBENCH_WITH_ROBOT
#include "experiment/import_dumper.h"
#endif

namespace vorbench::experiment {

namespace {

bool parse_number(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text.c_str(), &end);
  return *end == '\0' && errno == 0 && std::isfinite(out);
}

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

}  // namespace

std::vector<RecordedSample> read_motion_csv(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  if (!in)
    throw ScenarioError(path, 0, key,
                        "cannot read the recorded motion. Fix: check the path (relative to the "
                        "scenario's folder) and its permissions");
  std::string line;
  if (!std::getline(in, line) || trimmed(line) != "t_s,velocity_deg_s")
    throw ScenarioError(path, 1, key,
                        "the header is '" + trimmed(line).substr(0, 64) +
                            "'. Fix: make the first line `t_s,velocity_deg_s`");
  std::vector<RecordedSample> samples;
  for (int number = 2; std::getline(in, line); ++number) {
    const std::string text = trimmed(line);
    if (text.empty()) continue;
    const auto comma = text.find(',');
    RecordedSample s;
    if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos ||
        !parse_number(trimmed(text.substr(0, comma)), s.t_s) ||
        !parse_number(trimmed(text.substr(comma + 1)), s.velocity_deg_s))
      throw ScenarioError(path, number, key,
                          "'" + text.substr(0, 64) +
                              "' is not two finite numbers. Fix: write `T_S,VELOCITY_DEG_S`");
    if (!samples.empty() && !(s.t_s > samples.back().t_s))
      throw ScenarioError(path, number, key,
                          "the time " + text.substr(0, comma) +
                              " does not increase. Fix: sort the samples by time, one per time");
    samples.push_back(s);
  }
  if (samples.size() < 2)
    throw ScenarioError(path, 0, key,
                        "fewer than two samples. Fix: give at least two lines after the header");
  const double t0 = samples.front().t_s;
  for (auto& s : samples) s.t_s -= t0;
  return samples;
}

std::string motion_csv(const std::vector<RecordedSample>& samples) {
  std::ostringstream os;
  os.precision(17);
  os << "t_s,velocity_deg_s\n";
  for (const auto& s : samples) os << s.t_s << ',' << s.velocity_deg_s << '\n';
  return os.str();
}

std::vector<RecordedSample> read_motion_session(const std::string& session_dir, Plane plane,
                                                const std::string& signal,
                                                const std::string& scenario_file, int line,
                                                const std::string& key) {
#if VORBENCH_WITH_ROBOT
  ImportOptions o;
  o.session_dir = session_dir;
  o.use_imu = signal == "gyro";
  std::string source;
  std::vector<RecordedSample> samples;
  try {
    samples = read_session_head_velocity(o, plane, &source);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::exception& e) {
    // The dumper's own errors name its file and line; say which scenario key led there.
    throw ScenarioError(scenario_file, line, key, std::string(e.what()));
  }
  if (signal == "gyro" && source != "imu")
    throw ScenarioError(scenario_file, line, key,
                        session_dir +
                            " has no IMU folder (inertials/measures:o) to read the gyro from. "
                            "Fix: write `signal: joint` or record the IMU");
  return samples;
#else
  (void)session_dir;
  (void)plane;
  (void)signal;
  throw ScenarioError(scenario_file, line, key,
                      "reading a yarpdatadumper session needs the robot module, which this build "
                      "leaves out. Fix: build with robot/, or give a CSV (t_s,velocity_deg_s)");
#endif
}

}  // namespace vorbench::experiment
