// Trajectory and weight files in, CSV recordings out. Readers validate everything and throw
// InputError naming the file and line; writers use the shortest text that reads back to the
// same double, so a recording can be compared with another to the last bit.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "sim/trace.hpp"

namespace revreplay::io {

// Header `t,x,y,theta,reward` (any column order); t strictly increasing and finite, x, y,
// theta finite (theta wrapped to [0, 2pi)), reward in {-1, 0, 1}; at least 2 rows.
std::vector<sim::TrajectoryRow> read_trajectory(const std::string& path);
// n_action rows (action cells) x n_place columns (place cells), no header, finite and >= 0 (72 x
// 100 for the default network). A file of another shape is refused naming the file, the shape
// expected and the shape found. Returned column-major (the weights of place cell j contiguous).
std::vector<double> read_weights(const std::string& path, int n_action, int n_place);
// The same from text in memory; `name` stands for the file in messages (fuzzing, tests).
std::vector<sim::TrajectoryRow> parse_trajectory(const std::string& text, const std::string& name);
std::vector<double> parse_weights(const std::string& text, const std::string& name, int n_action, int n_place);

// Append the shortest round-trip text of v.
void append_number(std::string& out, double v);

// A CSV written to `path.tmp` and renamed to `path` by commit() (so a failed run leaves no
// half-written file under the final name); the destructor removes an uncommitted file.
class CsvWriter {
 public:
  CsvWriter() = default;
  CsvWriter(const std::string& path, const std::string& header);
  CsvWriter(CsvWriter&& o) noexcept;
  CsvWriter& operator=(CsvWriter&& o) noexcept;
  ~CsvWriter();
  void row(double t, const double* v, int n);
  void line(const std::string& text);  // a raw line (no newline)
  void commit();
  void discard();

 private:
  void flush();
  std::string path_;
  std::FILE* f_ = nullptr;
  std::string buf_;
};

// Write an n_action x n_place matrix (column-major in memory) as n_action rows of n_place values,
// no header (72 x 100 for the default network).
void write_matrix(const std::string& path, const double* W_colmajor, int n_action, int n_place);

// Header `t,<name>_0,...,<name>_{n-1}`.
std::string series_header(const std::string& name, int n);

}  // namespace revreplay::io
