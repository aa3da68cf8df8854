// State files: the complete dynamic state of a run (the network, the loop, the plant and, when it
// has one, the head backend's) after some trials, so that another run can continue from it
// (`vorbench run --save-state` / `--load-state`, VorLoop::save_state / load_state).
//
// Format (version kStateFormatVersion, little-endian; str = u32 length + bytes):
//   "VORBSTATE\0"            10 bytes of magic
//   u32 version
//   u64 structure hash       FNV-1a 64 of the structural parameters as "key=value\n" lines
//   u32 n, n x (str key, str value)   the structural parameters (structural_parameters())
//   u32 n, n x (str key, str value)   notes: trials done, backend, head motion, source run, ...
//   u32 n, n x section: str name, u32 m, m x (str field name, u64 length, bytes)
//   u64 checksum             FNV-1a 64 of every byte before it
// A field's bytes are its values as they are in memory (doubles bit for bit), so a continued
// run is bit-identical to an uninterrupted one. Files are written atomically.
//
// Structural parameters (population sizes, connectivity, the time grids, the plant's delay line)
// must match between the saved run and the loading one; every other parameter may differ (the
// loading run's value applies from its first step).
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/state_fields.h"

namespace vorbench {

struct ExperimentConfig;

inline constexpr std::uint32_t kStateFormatVersion = 1;

using StateNotes = std::vector<std::pair<std::string, std::string>>;  // key, value in order

// A refused state file. what() names the file, what is wrong and the fix.
class StateFileError : public std::runtime_error {
 public:
  StateFileError(const std::string& path, const std::string& message);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The parameter keys (`vorbench params`) whose values a state depends on structurally.
const std::vector<std::string>& structural_parameter_keys();
// Those keys with this configuration's values (as `vorbench params` and config.yaml write them).
StateNotes structural_parameters(const ExperimentConfig& config);
std::uint64_t structure_hash(const StateNotes& structure);
// FNV-1a 64 of SIZE bytes (the structure hash, the checksum; a sweep's config hash).
std::uint64_t fnv1a(const char* data, std::size_t size);

struct StateHeader {
  std::uint32_t version = kStateFormatVersion;
  std::uint64_t hash = 0;
  StateNotes structure;
  StateNotes notes;
  std::string note(const std::string& key) const;  // "" when absent
};

// A whole state file as read: the header and each section's fields as bytes.
struct StateFile {
  StateHeader header;
  std::map<std::string, std::map<std::string, std::string>> sections;
};

// Writes header (its hash recomputed from its structure) and the sections' saved fields to PATH
// atomically. Throws std::runtime_error naming the path when it cannot.
void write_state_file(const std::string& path, StateHeader header,
                      const std::vector<StateSection>& sections);

// Reads and checks a state file: that it exists, its magic, version, completeness (truncation)
// and checksum. Throws StateFileError.
StateFile read_state_file(const std::string& path);

// Throws StateFileError naming the first structural parameter whose value differs between the
// file and `current` (this run), with both values and the fix.
void check_structure(const std::string& path, const StateHeader& header, const StateNotes& current);

// Loads every field of `sections` from the file's sections of the same names. Throws
// StateFileError naming the section and field that is missing or does not fit.
void restore_sections(const std::string& path, const StateFile& file,
                      const std::vector<StateSection>& sections);

}  // namespace vorbench
