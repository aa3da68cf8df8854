// Recorded head motions for scenarios (engine/head_motion.h's recorded kind; engine reads no
// files): a CSV of (t_s, velocity_deg_s) samples, or the head velocity of a yarpdatadumper
// session as `vorbench import` reads it (experiment/import_dumper.h).
//
// CSV: the header `t_s,velocity_deg_s`, then one sample a line, times increasing (the first may
// be other than 0: times are taken from the first sample). At least two samples; every number
// finite. Errors are ScenarioErrors naming the CSV file and line and the fix.
#pragma once

#include <string>
#include <vector>

#include "engine/head_motion.h"

namespace vorbench::experiment {

// `key` names the scenario key the file came from (for the error messages).
std::vector<RecordedSample> read_motion_csv(const std::string& path, const std::string& key);

// The CSV's text for these samples (17 significant digits: read back to the same doubles).
std::string motion_csv(const std::vector<RecordedSample>& samples);

// A session's head velocity of `plane`: from the neck joint's encoders (signal "joint") or the
// gyro ("gyro", which needs an IMU folder in the session). Throws ScenarioError naming
// `scenario_file`, `line` and `key` (or the dumper's file and line) on bad input, and when the
// build has no robot/ module.
std::vector<RecordedSample> read_motion_session(const std::string& session_dir, Plane plane,
                                                const std::string& signal,
                                                const std::string& scenario_file, int line,
                                                const std::string& key);

}  // namespace vorbench::experiment
