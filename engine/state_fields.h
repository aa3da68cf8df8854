// The named pieces of a model's dynamic state, as a state file (engine/state_io.h) saves and
// restores them. Each stateful part (a neuron layer, a plasticity rule, the MF encoder, the plant,
// the loop, a head backend) lists its own fields; state_io knows the file format and nothing of
// the parts. A field is saved as bytes and loaded from bytes; loading checks the length, so that a
// per-cell array never changes size behind its owner's back.
#pragma once

#include <cstddef>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace vorbench {

struct StateField {
  std::string name;
  std::function<std::string()> save;
  // Throws std::runtime_error (the length found and expected) when the bytes do not fit.
  std::function<void(std::string_view bytes)> load;
  // A field newer than some saved states (a rule's state added later): a file without it loads,
  // the owner keeping the value it starts a fresh run with.
  bool optional = false;
};

class StateFields {
 public:
  // One value of a trivially copyable type (a number, a counter, an array of them);
  // `after_load` (optional) derives what follows from it once it is loaded.
  template <class T>
  void value(std::string name, T* v, std::function<void()> after_load = {}) {
    static_assert(std::is_trivially_copyable_v<T>);
    add(
        std::move(name), [v] { return std::string(reinterpret_cast<const char*>(v), sizeof(T)); },
        [v, after_load](std::string_view b) {
          require_bytes(b.size(), sizeof(T));
          std::memcpy(static_cast<void*>(v), b.data(), sizeof(T));
          if (after_load) after_load();
        });
  }
  // A vector whose length is part of the structure (one value per cell or synapse): loading
  // requires the length it has.
  template <class T>
  void fixed(std::string name, std::vector<T>* v) {
    static_assert(std::is_trivially_copyable_v<T>);
    add(
        std::move(name), [v] { return bytes_of(*v); },
        [v](std::string_view b) {
          require_bytes(b.size(), v->size() * sizeof(T));
          if (!b.empty()) std::memcpy(static_cast<void*>(v->data()), b.data(), b.size());
        });
  }
  // A sequence of any length (pending spikes, queues): loading replaces it.
  template <class Container>
  void sequence(std::string name, Container* c) {
    using T = typename Container::value_type;
    static_assert(std::is_trivially_copyable_v<T>);
    add(
        std::move(name), [c] { return bytes_of(std::vector<T>(c->begin(), c->end())); },
        [c](std::string_view b) {
          if (b.size() % sizeof(T) != 0)
            throw std::runtime_error(std::to_string(b.size()) + " bytes, not a whole number of " +
                                     std::to_string(sizeof(T)) + "-byte values");
          std::vector<T> values(b.size() / sizeof(T));
          if (!b.empty()) std::memcpy(static_cast<void*>(values.data()), b.data(), b.size());
          c->assign(values.begin(), values.end());
        });
  }
  // Anything else: the caller's own encoding.
  void add(std::string name, std::function<std::string()> save,
           std::function<void(std::string_view)> load) {
    fields_.push_back({std::move(name), std::move(save), std::move(load)});
  }

  // Marks the field added last as optional (StateField::optional).
  void optional_last() {
    if (!fields_.empty()) fields_.back().optional = true;
  }

  const std::vector<StateField>& fields() const { return fields_; }

  template <class T>
  static std::string bytes_of(const std::vector<T>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  static void require_bytes(std::size_t found, std::size_t expected) {
    if (found != expected)
      throw std::runtime_error(std::to_string(found) + " bytes, expected " +
                               std::to_string(expected));
  }

 private:
  std::vector<StateField> fields_;
};

// One section of a state file: a part of the model and its fields.
struct StateSection {
  std::string name;
  StateFields fields;
};

// Appends an empty section NAME to `out`; its fields, to fill at once (valid until the next).
inline StateFields* add_section(std::vector<StateSection>* out, std::string name) {
  out->push_back({std::move(name), {}});
  return &out->back().fields;
}

}  // namespace vorbench
