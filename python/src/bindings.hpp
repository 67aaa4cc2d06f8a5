// What the files of revreplay._core share (python/src: module.cpp the module and its tables,
// trace.cpp, run.cpp, env.cpp): parameters resolved as the command line resolves them, integer
// arguments checked against the command line's ranges, a GIL-free wait that polls for Ctrl-C,
// numpy arrays from the core's vectors.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <vector>

#include "experiment/arguments.hpp"
#include "model/params.hpp"
#include "sim/closed_loop.hpp"

namespace revreplay::python {

namespace py = pybind11;

// Parameters from a preset and "key=value" overrides, with the command line's messages.
model::Params resolve(const std::string& preset, const std::vector<std::string>& overrides);

// An integer argument (a Python int of any size), InputError unless it is in the range (with
// the range's own message, so a huge value is refused, not wrapped around).
const py::int_& in_range(const py::int_& v, const experiment::IntRange& r);

// Releases the GIL while `busy()` is true, polling Python's signal handlers; on a pending
// signal sets `stop` and returns false (the Python error stays set for the caller).
template <class Busy>
bool wait_interruptibly(Busy busy, std::atomic<bool>& stop, std::mutex& m, std::condition_variable& cv) {
  bool ok = true;
  py::gil_scoped_release release;
  std::unique_lock<std::mutex> lock(m);
  while (busy()) {
    cv.wait_for(lock, std::chrono::milliseconds(50));
    if (!busy()) break;
    lock.unlock();
    {
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) ok = false;
    }
    lock.lock();
    if (!ok) {
      stop.store(true);
      cv.notify_all();
      break;
    }
  }
  return ok;
}

template <class T>
py::array_t<T> array2(const std::vector<T>& v, std::size_t rows, std::size_t cols) {
  py::array_t<T> a({rows, cols});
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
template <class T>
py::array_t<T> array1(const std::vector<T>& v) {
  py::array_t<T> a(v.size());
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
// W column-major (A x N as stored; 72 x 100 by default) -> an (A, N) row-major array, as weights
// CSVs are laid out.
py::array_t<double> weights_array(const double* W, int n_action, int n_place);
// The place cells' field centres, (N, 2): x, y in m; cell = row * n + col, row 0 north, col 0 west.
py::array_t<double> cell_centres(const model::Params& p);
// A trial record as a dict {column: value} with trials.csv's columns (experiment/trials.hpp).
py::dict trial_dict(const sim::TrialRecord& r);

void bind_trace(py::module_& m);
void bind_run(py::module_& m);
void bind_env(py::module_& m);

}  // namespace revreplay::python
