#include "engine/state_io.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include "common/atomic_file.h"
#include "common/param_registry.h"
#include "engine/vor_loop.h"

namespace vorbench {

namespace {

constexpr char kMagic[10] = {'V', 'O', 'R', 'B', 'S', 'T', 'A', 'T', 'E', '\0'};
const char* const kFix =
    "Fix: give a state_end.bin that `vorbench run SCENARIO --save-state` wrote completely (or its "
    "run directory)";

void put_u32(std::string* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_u64(std::string* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_str(std::string* out, const std::string& s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  out->append(s);
}
void put_pairs(std::string* out, const StateNotes& pairs) {
  put_u32(out, static_cast<std::uint32_t>(pairs.size()));
  for (const auto& [k, v] : pairs) {
    put_str(out, k);
    put_str(out, v);
  }
}

// Reads the file's bytes in order; running past the end is a truncated file.
class Cursor {
 public:
  Cursor(const std::string& path, const std::string& bytes, std::size_t end)
      : path_(path), bytes_(bytes), end_(end) {}
  std::uint64_t uint(int size, const char* what) {
    need(static_cast<std::size_t>(size), what);
    std::uint64_t v = 0;
    for (int i = 0; i < size; ++i)
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    pos_ += static_cast<std::size_t>(size);
    return v;
  }
  std::string bytes(std::uint64_t size, const char* what) {
    need(size, what);
    std::string s = bytes_.substr(pos_, size);
    pos_ += size;
    return s;
  }
  std::string str(const char* what) { return bytes(uint(4, what), what); }
  StateNotes pairs(const char* what) {
    StateNotes out;
    const std::uint64_t n = uint(4, what);
    for (std::uint64_t i = 0; i < n; ++i) {
      std::string k = str(what);
      out.emplace_back(std::move(k), str(what));
    }
    return out;
  }
  std::size_t pos() const { return pos_; }

 private:
  void need(std::uint64_t size, const char* what) {
    if (size > end_ - pos_)
      throw StateFileError(path_, "is truncated or corrupt: " + std::string(what) + " at byte " +
                                      std::to_string(pos_) + " runs past the end (" +
                                      std::to_string(bytes_.size()) + " bytes). " + kFix);
  }
  const std::string& path_;
  const std::string& bytes_;
  std::size_t end_;
  std::size_t pos_ = 0;
};

std::string find_pair(const StateNotes& pairs, const std::string& key, bool* found) {
  for (const auto& [k, v] : pairs)
    if (k == key) {
      *found = true;
      return v;
    }
  *found = false;
  return "";
}

}  // namespace

StateFileError::StateFileError(const std::string& path, const std::string& message)
    : std::runtime_error("state file " + path + ": " + message), path_(path) {}

const std::vector<std::string>& structural_parameter_keys() {
  // Population sizes and connectivity (the arrays' lengths), the PC model (its state variables),
  // the GC pattern the PF-PC weights were learned against, and the time grids the counters and
  // delay lines count in.
  static const std::vector<std::string> keys = {"network.scale",
                                                "network.cells_per_group",
                                                "network.gc.cells",
                                                "network.gc.states",
                                                "network.gc.active_per_state",
                                                "network.gc.state_ms",
                                                "network.mf.fibres",
                                                "network.pc_full_model",
                                                "network.dt_ms",
                                                "loop.step_ms",
                                                "plant.delay_s"};
  return keys;
}

StateNotes structural_parameters(const ExperimentConfig& config) {
  ExperimentConfig copy = config;
  ParamRegistry registry;
  copy.register_params(registry);
  StateNotes out;
  for (const std::string& key : structural_parameter_keys()) {
    const ParamField* f = registry.find(key);
    if (!f) throw std::logic_error("structural parameter " + key + " is not registered");
    out.emplace_back(key, registry.value_string(*f));
  }
  return out;
}

std::uint64_t fnv1a(const char* data, std::size_t size) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

std::uint64_t structure_hash(const StateNotes& structure) {
  std::string text;
  for (const auto& [k, v] : structure) text += k + "=" + v + "\n";
  return fnv1a(text.data(), text.size());
}

std::string StateHeader::note(const std::string& key) const {
  bool found = false;
  return find_pair(notes, key, &found);
}

void write_state_file(const std::string& path, StateHeader header,
                      const std::vector<StateSection>& sections) {
  std::string out(kMagic, sizeof kMagic);
  put_u32(&out, kStateFormatVersion);
  put_u64(&out, structure_hash(header.structure));
  put_pairs(&out, header.structure);
  put_pairs(&out, header.notes);
  put_u32(&out, static_cast<std::uint32_t>(sections.size()));
  for (const StateSection& s : sections) {
    put_str(&out, s.name);
    put_u32(&out, static_cast<std::uint32_t>(s.fields.fields().size()));
    for (const StateField& f : s.fields.fields()) {
      put_str(&out, f.name);
      const std::string bytes = f.save();
      put_u64(&out, bytes.size());
      out.append(bytes);
    }
  }
  put_u64(&out, fnv1a(out.data(), out.size()));
  write_file_atomically(path, out);
}

StateFile read_state_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw StateFileError(path,
                         "cannot be read (" + std::string(std::strerror(errno)) + "). " + kFix);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < sizeof kMagic || bytes.compare(0, sizeof kMagic, kMagic, sizeof kMagic) != 0)
    throw StateFileError(path, "is not a vorbench state file (it does not start with VORBSTATE). " +
                                   std::string(kFix));
  Cursor c(path, bytes, bytes.size() < sizeof kMagic + 8 ? bytes.size() : bytes.size() - 8);
  c.bytes(sizeof kMagic, "the magic");
  StateFile file;
  file.header.version = static_cast<std::uint32_t>(c.uint(4, "the format version"));
  if (file.header.version != kStateFormatVersion)
    throw StateFileError(path, "has format version " + std::to_string(file.header.version) +
                                   "; this vorbench reads version " +
                                   std::to_string(kStateFormatVersion) +
                                   ". Fix: save the state again with this vorbench "
                                   "(`vorbench run SCENARIO --save-state`)");
  file.header.hash = c.uint(8, "the structure hash");
  file.header.structure = c.pairs("the structural parameters");
  file.header.notes = c.pairs("the notes");
  const std::uint64_t n_sections = c.uint(4, "the section count");
  for (std::uint64_t i = 0; i < n_sections; ++i) {
    const std::string name = c.str("a section name");
    auto& fields = file.sections[name];
    const std::uint64_t n_fields = c.uint(4, "a field count");
    for (std::uint64_t j = 0; j < n_fields; ++j) {
      const std::string field = c.str("a field name");
      const std::uint64_t size = c.uint(8, "a field length");
      fields[field] = c.bytes(size, ("field " + name + "." + field).c_str());
    }
  }
  if (bytes.size() < sizeof kMagic + 8 || c.pos() != bytes.size() - 8)
    throw StateFileError(path,
                         "is truncated or corrupt: " + std::to_string(bytes.size() - 8 - c.pos()) +
                             " unexpected bytes before the checksum. " + kFix);
  std::uint64_t stored = 0;
  for (int i = 0; i < 8; ++i)
    stored |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[c.pos() + i])) << (8 * i);
  if (stored != fnv1a(bytes.data(), c.pos()))
    throw StateFileError(
        path, "is corrupt (its checksum does not match its contents). " + std::string(kFix));
  if (file.header.hash != structure_hash(file.header.structure))
    throw StateFileError(path,
                         "is corrupt (its structure hash does not match its structural "
                         "parameters). " +
                             std::string(kFix));
  return file;
}

void check_structure(const std::string& path, const StateHeader& header,
                     const StateNotes& current) {
  if (header.hash == structure_hash(current)) return;
  // Structural parameters added after states were first saved, with the value every state
  // saved before them had: such a state still loads into a run with that value.
  static const StateNotes kImplicit = {{"network.scale", "1"}};
  std::size_t recorded = 0;
  for (const auto& [key, value] : current) {
    bool found = false;
    std::string saved = find_pair(header.structure, key, &found);
    if (found) ++recorded;
    if (!found) saved = find_pair(kImplicit, key, &found);
    if (!found)
      throw StateFileError(path, "does not record the structural parameter " + key +
                                     " (saved by another vorbench). Fix: save the state again "
                                     "with this vorbench");
    if (saved != value)
      throw StateFileError(path, "was saved from a network with " + key + " = " + saved +
                                     "; this run has " + key + " = " + value +
                                     ", a different structure. Fix: run with --set " + key + "=" +
                                     saved +
                                     " (or the same scenario as the saved run), or start without "
                                     "--load-state");
  }
  // Every parameter of this run matched; the hash differs only by the implicit ones left out.
  if (recorded == header.structure.size()) return;
  throw StateFileError(path,
                       "records other structural parameters than this vorbench. Fix: save "
                       "the state again with this vorbench");
}

void restore_sections(const std::string& path, const StateFile& file,
                      const std::vector<StateSection>& sections) {
  for (const StateSection& s : sections) {
    const auto found = file.sections.find(s.name);
    if (found == file.sections.end())
      throw StateFileError(path, "has no section '" + s.name + "'. " + kFix);
    for (const StateField& f : s.fields.fields()) {
      const auto bytes = found->second.find(f.name);
      if (bytes == found->second.end() && f.optional) continue;  // the fresh run's value stays
      if (bytes == found->second.end())
        throw StateFileError(path, "has no field '" + s.name + "." + f.name + "'. " + kFix);
      try {
        f.load(bytes->second);
      } catch (const std::runtime_error& e) {
        throw StateFileError(path, "field '" + s.name + "." + f.name + "' does not fit this run (" +
                                       e.what() + "). " + kFix);
      }
    }
  }
}

}  // namespace vorbench
