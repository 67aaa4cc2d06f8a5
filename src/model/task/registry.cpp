// The registration table of the tasks (kind.hpp).
#include <stdexcept>

#include "model/task/kind.hpp"

namespace revreplay::model::task {

// One line per task, X(name): the choice `name` of task.kind, implemented by
// `const Kind& name_task()` in name.cpp. The order is that of the choice; the first is the default.
#define REVREPLAY_TASKS(X) \
  X(water_maze)            \
  X(reversal)

#define REVREPLAY_DECLARE(name) const Kind& name##_task();
REVREPLAY_TASKS(REVREPLAY_DECLARE)
#undef REVREPLAY_DECLARE

namespace {

struct Entry {
  std::string name;
  const Kind& (*get)();
};

const std::vector<Entry>& registry() {
#define REVREPLAY_ENTRY(name) Entry{#name, &name##_task},
  static const std::vector<Entry> table{REVREPLAY_TASKS(REVREPLAY_ENTRY)};
#undef REVREPLAY_ENTRY
  return table;
}

}  // namespace

#undef REVREPLAY_TASKS

const std::vector<std::string>& names() {
  static const std::vector<std::string> out = [] {
    std::vector<std::string> v;
    for (const Entry& e : registry()) v.push_back(e.name);
    return v;
  }();
  return out;
}

const Kind& kind(const Params& p) {
  const std::vector<Entry>& r = registry();
  if (p.task_kind < 0 || std::size_t(p.task_kind) >= r.size())
    throw std::logic_error("task.kind index " + std::to_string(p.task_kind) + " is not registered");
  return r[std::size_t(p.task_kind)].get();
}

std::string documentation() {
  std::string doc = "the task (model/task/, sim/task.hpp):";
  const char* sep = " ";
  for (const Entry& e : registry()) {
    doc += sep + e.name + ", " + e.get().summary();
    sep = "; ";
  }
  return doc;
}

}  // namespace revreplay::model::task
