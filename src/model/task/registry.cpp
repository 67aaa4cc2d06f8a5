// The registration table of the tasks (kind.hpp).
#include "common/registry.hpp"
#include "model/task/kind.hpp"

namespace revreplay::model::task {

// One line per task, X(name): the choice `name` of task.kind, implemented by
// `const Kind& name_task()` in name.cpp. The order is that of the choice; the first is the default.
#define REVREPLAY_TASKS(X) \
  X(water_maze)            \
  X(reversal)

using Registered = Kind;
#define REVREPLAY_ENTRY_FN(name) name##_task
REVREPLAY_TASKS(REVREPLAY_DECLARE_ENTRY)

namespace {
REVREPLAY_DEFINE_REGISTRY("task.kind", REVREPLAY_TASKS)
}  // namespace

const std::vector<std::string>& names() { return registry().names(); }

const Kind& kind(const Params& p) { return registry().at(p.task_kind); }

std::string documentation() { return registry().documentation("the task (model/task/, sim/task.hpp):", ", "); }

}  // namespace revreplay::model::task
