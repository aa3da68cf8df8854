// `vorbench import`: a session recorded with yarpdatadumper (or by the yarp backend, which writes
// the same layout) becomes a run directory that `vorbench compare` sets against a simulated run.
//
// Input: the port folders of the session (robot/datadumper.h): `<robot>/head/state:o` (required;
// the six joint positions in deg, iCub order), optionally the head IMU
// (`<robot>/head/inertials/measures:o`, or the legacy `/inertial` Vector of 12) and the velocity
// commands `.../head/command:o` as the yarp backend records them. Folders are recognised by the
// source port their info.log names (or the folder name), or given explicitly.
//
// Processing: one clock for every port (the sender's tx stamp when the lines carry it, else rx);
// joint velocities by central differences of the encoder positions; the head velocity of the
// scenario's plane from the encoders, or from the gyro when an IMU folder is there (gyro axes in
// the iCub head IMU's frame, robot/icub_head.h, as the yarp backend reads them); trials cut at
// the head's cycles: each trial starts where the head velocity rises through zero (the head at
// one extreme, as a run's trials start), and lasts until the next such start (the last trial
// one scenario period, if the recording covers it); each trial resampled onto the control grid
// (step_ms) and measured by the engine's vor_metrics, exactly as runs measure their trials.
// Checks: a state:o line holds exactly 6 joint values within +-360 deg; a stamp that jumps out of
// the time line (and back, or back by more than a gap) is an error naming the line; a gap (a
// forward step > 5 median sample intervals and 0.1 s) is a note, and no trial spans a gap of
// the state or IMU stream; a head cycle that is not one period long (within 10%) or whose peak
// head velocity is below 50% of the scenario's (the head at rest after the run) is no trial and
// is left out with a note.
//
// Output (run_files.h, schema 1): summary.json with "source": "yarpdatadumper" and
// "network": false, trials.csv (network columns empty), trace_first.csv and trace_last.csv (the
// cerebellar-output column holds the recorded eye command when there is one, else it is empty;
// the IO-input columns are empty).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/vor_loop.h"
#include "robot/icub_head.h"

namespace vorbench::experiment {

struct ImportOptions {
  std::string session_dir;                      // searched (recursively) for the port folders
  std::string state_dir, imu_dir, command_dir;  // explicit port folders (override the search)
  bool use_imu = true;   // head velocity from the gyro when an IMU folder is found
  std::string scenario;  // name or path: the head motion (plane, peak, frequency)
  std::string scenarios_dir;
  std::string out_dir;
  bool force = false;          // replace a run already in out_dir (else refused, naming it)
  std::string stamp = "auto";  // tx | rx | auto (tx when every folder's lines carry it)
  double step_ms = 2.0;        // the grid the trials are resampled onto
  // The gyro's axes onto the neck's pitch, roll, yaw rates: rate[j] = gyro_sign[j] *
  // gyro[gyro_axis[j]]. Default: the iCub head IMU's frame (robot/icub_head.h), as the yarp
  // backend reads it; a robot with another IMU mounting gives its own (a permutation, signs +-1).
  std::array<int, 3> gyro_axis = robot::kGyroAxisForJoint;
  std::array<double, 3> gyro_sign = robot::kGyroSignForJoint;
};

struct ImportResult {
  std::string out_dir, state_dir, imu_dir, command_dir, stamp;
  std::string head_velocity_source;  // "encoders" or "imu"
  std::vector<TrialSummary> trials;
  double mean_cycle_s = 0;
  std::vector<std::string> notes;  // dropped lines, a partial last cycle, odd cycle lengths
};

// Throws (robot::DumperError / std::runtime_error) with the file, line and fix on bad input.
// The scenario's motion must be a sinusoid (trials are cut at its cycles).
ImportResult import_dumper_session(const ImportOptions& options);

// The head velocity of `plane` in a session, read exactly as import reads it (the same folders,
// stamps and checks; session_dir, state_dir, imu_dir, use_imu, stamp and the gyro axes of
// `options` count): from the neck joint's encoders, or from the gyro when use_imu and an IMU
// folder is there (`source` says which: "encoders" or "imu"). Times from the first sample.
std::vector<RecordedSample> read_session_head_velocity(const ImportOptions& options, Plane plane,
                                                       std::string* source);

}  // namespace vorbench::experiment
