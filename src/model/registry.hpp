// A table of named implementations that a parameter chooses by index (model/replay/registry.cpp,
// model/task/registry.cpp): the names in the choice's order (the first is the default), the
// lookup, and the parameter's documentation built from each entry's summary().
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace revreplay::model {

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

}  // namespace revreplay::model
