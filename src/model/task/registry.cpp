// The registration table of the tasks (kind.hpp).
#include "model/registry.hpp"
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

const Registry<Kind>& registry() {
#define REVREPLAY_ENTRY(name) Registry<Kind>::Entry{#name, &name##_task},
  static const Registry<Kind> table("task.kind", {REVREPLAY_TASKS(REVREPLAY_ENTRY)});
#undef REVREPLAY_ENTRY
  return table;
}

}  // namespace

#undef REVREPLAY_TASKS

const std::vector<std::string>& names() { return registry().names(); }

const Kind& kind(const Params& p) { return registry().at(p.task_kind); }

std::string documentation() { return registry().documentation("the task (model/task/, sim/task.hpp):", ", "); }

}  // namespace revreplay::model::task
