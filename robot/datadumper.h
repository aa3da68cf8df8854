// The folder layout of yarpdatadumper, YARP's standard recorder (and what yarpdataplayer
// replays), read and written here so that sessions recorded with YARP's tools and sessions
// recorded by vorbench are the same kind of data.
//
// One folder per recorded port:
//   info.log   "Type: Bottle;"
//              "Stamp: tx;" | "Stamp: rx;" | "Stamp: tx+rx;"   which time stamps each line carries
//              "[<time>] <source port> [connected]" (and "[disconnected]") per connection
//   data.log   one message per line: "<packet id> <stamp(s)> <bottle in text form>", the
//              stamps as fixed-point seconds with 6 decimals, tx (the sender's envelope time)
//              before rx (the recorder's clock) when both are there
// The dumper writes "Stamp: rx;" also when it recorded the sender's time for want of --rxTime;
// either way a line carries one stamp unless the line says tx+rx.
#pragma once

#include <cmath>
#include <cstdint>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "robot/bottle.h"

namespace vorbench::robot {

// Bad dumper data; what() is "FILE:LINE: message" (no line for a whole-file problem).
class DumperError : public std::runtime_error {
 public:
  DumperError(const std::string& file, int line, const std::string& message);
};

enum class DumperStamp { kTx, kRx, kTxRx };
const char* dumper_stamp_name(DumperStamp stamp);  // "tx", "rx", "tx+rx"

struct DumperEntry {
  std::int64_t packet_id = 0;
  double tx_s = NAN, rx_s = NAN;  // NaN when the line does not carry it
  List content;
  int line = 0;  // in data.log
};

struct DumperLog {
  std::string dir;
  std::string type;  // "Bottle", ...
  DumperStamp stamp = DumperStamp::kRx;
  std::vector<std::string> sources;  // ports seen connecting, in order
  std::vector<DumperEntry> entries;
};

// Reads info.log and data.log of one port folder. Throws DumperError naming the file and line.
DumperLog read_dumper_folder(const std::string& dir, const WireLimits& limits = {});

// The port folders (holding an info.log) in `dir` and below, sorted.
std::vector<std::string> find_dumper_folders(const std::string& dir);

// The folder a port is recorded in, relative to the session folder: the port name without its
// leading '/', with the characters yarpdatadumper replaces in folder names (":*?|><") as '_'.
std::string dumper_folder_for_port(const std::string& port);

// Records one port's messages in the dumper layout. data.log is written as data.log.partial and
// renamed when closed, so a reader never sees a half-written data.log (an interrupted session
// leaves the .partial file); info.log is rewritten atomically on open and close.
// Thread-safe: write() may be called from the port's reader thread.
class DumperWriter {
 public:
  DumperWriter(const std::string& session_dir, const std::string& source_port, DumperStamp stamp);
  ~DumperWriter();
  DumperWriter(const DumperWriter&) = delete;
  DumperWriter& operator=(const DumperWriter&) = delete;

  void write(std::int64_t packet_id, double tx_s, double rx_s, const List& content);
  void close();
  const std::string& dir() const { return dir_; }
  std::int64_t written() const;

 private:
  void write_info(bool closed);

  std::string dir_, source_;
  DumperStamp stamp_;
  double opened_s_;
  mutable std::mutex mutex_;
  std::ofstream data_;
  std::int64_t written_ = 0;
  bool closed_ = false;
};

// The recorder's clock, as yarpdatadumper's rx stamp: seconds since the Unix epoch.
double dumper_wall_time_s();

}  // namespace vorbench::robot
