// A table of named implementations that a parameter chooses by index: the replay mechanisms
// (model/replay/registry.cpp), the tasks (model/task/registry.cpp), the bodies
// (body/registry.cpp) and the integrators (integrate/registry.cpp). It holds the names in the
// choice's order (the first is the default), the lookup, and the parameter's documentation built
// from each entry's summary(). Each registry.cpp lists its entries once, X(name) per line, and
// each entry is one file defining `const T& <name>_<kind>()`.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace revreplay {

template <class T>
class Registry {
 public:
  struct Entry {
    const char* name;
    const T& (*get)();
  };

  Registry(std::string key, std::vector<Entry> entries) : key_(std::move(key)), entries_(std::move(entries)) {
    for (const Entry& e : entries_) names_.emplace_back(e.name);
  }

  const std::vector<std::string>& names() const { return names_; }

  // The index of `name` in the choice (for code that picks an entry by name).
  int index_of(const std::string& name) const {
    for (std::size_t i = 0; i < names_.size(); ++i)
      if (names_[i] == name) return int(i);
    throw std::logic_error(key_ + " has no entry '" + name + "'");
  }

  const T& at(int index) const {
    if (index < 0 || std::size_t(index) >= entries_.size())
      throw std::logic_error(key_ + " index " + std::to_string(index) + " is not registered");
    return entries_[std::size_t(index)].get();
  }

  // `head`, then "<name><between><summary>" for every entry, separated by "; ".
  std::string documentation(std::string head, const std::string& between) const {
    const char* sep = " ";
    for (const Entry& e : entries_) {
      head += sep + std::string(e.name) + between + e.get().summary();
      sep = "; ";
    }
    return head;
  }

 private:
  std::string key_;
  std::vector<Entry> entries_;
  std::vector<std::string> names_;
};

}  // namespace revreplay

// The registration boilerplate of a registry.cpp. Before using them, a registry.cpp says what it
// registers and how an entry's function is named:
//   using Registered = Kind;                        // the interface
//   #define REVREPLAY_ENTRY_FN(name) name##_body    // `const Kind& ode_body()` in ode_body.cpp
//   #define REVREPLAY_BODIES(X) X(ode) X(kinematic) // the list: one line per entry
//   REVREPLAY_BODIES(REVREPLAY_DECLARE_ENTRY)       // declares every entry's function
//   REVREPLAY_DEFINE_REGISTRY("body.model", REVREPLAY_BODIES)  // const Registry<Kind>& registry()
#define REVREPLAY_DECLARE_ENTRY(name) const Registered& REVREPLAY_ENTRY_FN(name)();
#define REVREPLAY_LIST_ENTRY(name) ::revreplay::Registry<Registered>::Entry{#name, &REVREPLAY_ENTRY_FN(name)},
#define REVREPLAY_DEFINE_REGISTRY(key, LIST)                                          \
  const ::revreplay::Registry<Registered>& registry() {                               \
    static const ::revreplay::Registry<Registered> table(key, {LIST(REVREPLAY_LIST_ENTRY)}); \
    return table;                                                                      \
  }
