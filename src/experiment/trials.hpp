// trials.csv: one row per trial. Its columns are declared once, here (trial_columns), for every
// writer and reader: the parts, trials.csv and trials_all.csv of `run` and `sweep`, the Python
// module's DataFrame and MazeEnv's trial record. A new column goes at the end of the table (every
// earlier column of a row stays byte for byte as it was) and into docs/cli.md.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "sim/closed_loop.hpp"

namespace revreplay::experiment {

enum class ColumnKind {
  integer,  // a whole number
  flag,     // 0 or 1
  real,     // shortest round-trip text (io::append_number)
};

struct TrialColumn {
  const char* name;
  ColumnKind kind;
  double (*get)(const sim::TrialRecord&);  // every integer of a record fits a double exactly
  void (*set)(sim::TrialRecord&, double);
};

// In trials.csv's order.
const std::vector<TrialColumn>& trial_columns();

// The header of trials.csv, and one trial's row (no line end).
std::string trials_header();
std::string trial_line(const sim::TrialRecord& r);

// A part (DIR/parts/exp_<k>.csv): the provenance line with the configuration's digest, the
// header, one row per trial.
std::string part_provenance_line(const std::string& digest);
// Reads a finished part: false if absent; InputError (naming file, line, column) if it is not a
// complete, well-formed part of experiment `experiment` made by the configuration `digest`, if a
// row is out of range (negative counts or times, a fraction outside [0, 1], a time to goal
// beyond the configuration's `timeout`, a timed-out trial whose time is not the time-out), if it
// has CRLF line ends, or if it is not a regular file (a pipe would block the read).
bool read_part(const std::string& path, int experiment, int trials, const std::string& digest,
               std::vector<sim::TrialRecord>& out, double timeout = std::numeric_limits<double>::infinity());
// The same checks on a part's text (`path` for messages).
void parse_part(const std::string& text, const std::string& path, int experiment, int trials, const std::string& digest,
                std::vector<sim::TrialRecord>& out, double timeout = std::numeric_limits<double>::infinity());

}  // namespace revreplay::experiment
