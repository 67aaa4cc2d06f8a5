// revreplay._core: the C++ core as a Python extension (pybind11). A thin layer: it resolves
// parameters exactly as the command line does, runs the same functions, and hands back numpy
// arrays. The Python package (python/revreplay/__init__.py) adds pandas, docstrings, progress
// and the Gymnasium MazeEnv (python/revreplay/env.py).
//   module.cpp  the module, its tables (shortcuts, ranges, parameters, trials.csv's columns)
//   trace.cpp   trace(): the network along a prescribed trajectory
//   run.cpp     run(): experiments on the command line's runner, with recordings and progress
//   env.cpp     Env: the closed loop stepped by an outside agent (MazeEnv's core)
//
// Long calls release the GIL and poll Python's signal handlers every 50 ms, so Ctrl-C in a
// notebook stops the experiments cleanly.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "common/threads.hpp"
#include "experiment/arguments.hpp"
#include "experiment/trials.hpp"
#include "io/config.hpp"
#include "io/manifest.hpp"
#include "model/network.hpp"
#include "model/params.hpp"
#include "python/src/bindings.hpp"
#include "version.hpp"

namespace revreplay::python {

model::Params resolve(const std::string& preset, const std::vector<std::string>& overrides) {
  return io::resolve(preset, overrides).params;
}

const py::int_& in_range(const py::int_& v, const experiment::IntRange& r) {
  if (v < py::int_(r.lo) || v > py::int_(r.hi))
    throw InputError(experiment::out_of_range(r, py::str(py::handle(v)).cast<std::string>(), r.name));
  return v;
}

py::array_t<double> weights_array(const double* W, int kAction, int kPlace) {
  py::array_t<double> a({std::size_t(kAction), std::size_t(kPlace)});
  double* d = a.mutable_data();
  for (int i = 0; i < kAction; ++i)
    for (int j = 0; j < kPlace; ++j) d[std::size_t(i) * kPlace + j] = W[std::size_t(j) * kAction + i];
  return a;
}

py::array_t<double> cell_centres(const model::Params& p) {
  const model::Network net(p);
  const int kPlace = net.n_place();
  py::array_t<double> a({std::size_t(kPlace), std::size_t(2)});
  double* d = a.mutable_data();
  for (int j = 0; j < kPlace; ++j) d[2 * j] = net.centre_x(j), d[2 * j + 1] = net.centre_y(j);
  return a;
}

py::dict trial_dict(const sim::TrialRecord& r) {
  py::dict d;
  for (const experiment::TrialColumn& c : experiment::trial_columns()) {
    const double v = c.get(r);
    if (c.kind == experiment::ColumnKind::real) d[c.name] = v;
    else d[c.name] = std::int64_t(v);
  }
  return d;
}

namespace {

const char* kind_name(model::Kind k) {
  return k == model::Kind::real ? "real" : k == model::Kind::integer ? "integer" : k == model::Kind::boolean ? "boolean"
                                    : k == model::Kind::trials ? "trials" : "choice";
}

void bind_tables(py::module_& m) {
  m.def("params_json", [](const std::string& preset, const std::vector<std::string>& overrides) {
    return io::params_json(resolve(preset, overrides));
  }, py::arg("preset"), py::arg("overrides"));
  // The tables the Python layer checks its arguments with (the command line reads the same).
  m.def("shortcuts", [] {
    py::dict d;  // keyword -> parameter key, in the command line's order (tau-e -> tau_e)
    auto add = [&](const experiment::Shortcut& s) {
      std::string kw = s.option;
      std::replace(kw.begin(), kw.end(), '-', '_');
      d[py::str(kw)] = s.key;
    };
    for (const experiment::Shortcut& s : experiment::kShortcuts) add(s);
    add(experiment::kBodyShortcut);
    return d;
  });
  m.def("limits", [] {
    py::dict d;  // name -> (lo, hi), inclusive
    for (const experiment::IntRange& r : experiment::kIntRanges) d[r.name] = py::make_tuple(py::int_(r.lo), py::int_(r.hi));
    d[experiment::kActivityDtRange.name] = py::make_tuple(experiment::kActivityDtRange.lo, experiment::kActivityDtRange.hi);
    return d;
  });
  m.def("param_kinds", [] {
    py::dict d;  // parameter key -> "real" | "integer" | "boolean" | "choice"
    for (const model::ParamSpec& s : model::param_table()) d[py::str(s.key)] = kind_name(s.kind);
    return d;
  });
  m.def("param_table", [] {
    py::list l;  // (key, kind, unit, default, allowed range or choices, meaning), in the table's order
    const model::Params def = model::default_params();
    for (const model::ParamSpec& s : model::param_table())
      l.append(py::make_tuple(s.key, kind_name(s.kind), s.unit, model::format_value(s, def), model::allowed_text(s), s.doc));
    return l;
  });
  m.def("param_key", [](const std::string& spelling) -> py::object {
    const model::ParamSpec* s = model::find_param(io::trim_copy(spelling));  // as io::apply_override reads it
    return s ? py::object(py::str(s->key)) : py::object(py::none());
  }, "the parameter key a spelling of it means (None if it names none)");
  m.def("trial_columns", [] {
    py::list l;  // (name, "integer" | "flag" | "real") in trials.csv's order
    for (const experiment::TrialColumn& c : experiment::trial_columns())
      l.append(py::make_tuple(c.name, c.kind == experiment::ColumnKind::real    ? "real"
                                      : c.kind == experiment::ColumnKind::flag ? "flag"
                                                                                : "integer"));
    return l;
  });
  m.def("cells", [](const std::string& preset, const std::vector<std::string>& overrides) {
    return cell_centres(resolve(preset, overrides));
  }, py::arg("preset"), py::arg("overrides"), "the place cells' field centres (100, 2), m");
  m.def("build_json", [] { return io::build_info_json(); }, "the build, as the manifests' \"build\"");
  m.def("default_threads", [] { return default_threads().n; },
        "the CPUs this process may use, capped by SLURM_CPUS_PER_TASK (as the command line)");
}

}  // namespace
}  // namespace revreplay::python

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  using namespace revreplay;
  m.doc() = "revreplay's C++ core (see the revreplay package for the documented API)";
  static py::exception<NumericalError> numerical(m, "NumericalError", PyExc_ArithmeticError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const NumericalError& e) {
      PyErr_SetString(numerical.ptr(), e.what());
    }
  });
  m.attr("__version__") = kVersion;
  m.attr("git_revision") = kGitRevision;
  // The default network's size (place.grid_n = 10, action.count = 72); the arrays follow the
  // parameters of each call.
  m.attr("n_place") = model::kDefaultGrid * model::kDefaultGrid;
  m.attr("n_action") = model::kDefaultAction;
  python::bind_tables(m);
  python::bind_trace(m);
  python::bind_run(m);
  python::bind_env(m);
}
