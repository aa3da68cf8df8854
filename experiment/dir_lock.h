// The lock of a folder written by one process at a time (experiment/run_dir.h's RunDirWriter
// holds it in each run directory; a paradigm's folder, experiment/paradigm.h, has one too). The
// lock file is DIR/.lock (kRunLockFile); run_dir_locked(DIR) tells whether a process holds it.
#pragma once

#include <string>

namespace vorbench::experiment {

// Takes the exclusive flock on DIR/.lock (DIR must exist; the file is created) and writes the
// caller's pid into it; returns its descriptor, whose close releases it. Throws RunFileError
// ("DIR is being written by another vorbench (pid N)") when another process holds it.
int claim_dir_lock(const std::string& dir);

// That lock held for the object's life (DIR created first): a folder that is not one run
// directory but is written by one process, a paradigm's (experiment/paradigm.h). While it is
// held, run_dir_locked(DIR) is true.
class DirLock {
 public:
  explicit DirLock(const std::string& dir);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace vorbench::experiment
