// Replay as a sequence: which place cells reactivate after the injection, when they peak, and
// how that order compares with the order in which the path visited them.
//
// Visit time of a cell: the time of its peak rate during the exploration before the reward.
// Replayed cells: cells visited strongly (exploration peak >= visit_threshold Hz) that are not
// driven directly by the injected place input (< direct_input A) and whose rate after the
// injection onset exceeds replay_threshold Hz. Their peak times after the onset are ranked
// against their visit times (Spearman): a reverse replay has a correlation near -1.
#pragma once

#include <array>
#include <vector>

#include "model/params.hpp"

namespace revreplay::sim {

struct RateSeries {
  std::vector<double> t;                                // s
  std::vector<std::vector<double>> x;  // Hz, n values a row
  int n = 0;                           // place cells (place.grid_n^2)
  explicit RateSeries(int n_place = 0) : n(n_place) {}
  void add(double time, const double* rates);
};

struct ReplayCriteria {
  double visit_threshold = 10.0;   // Hz
  double replay_threshold = 1.0;   // Hz
  double direct_input = 10.0;      // A
};

struct ReplaySequence {
  std::vector<int> cells;          // replayed cells, in visit order
  std::vector<double> visit_time;  // s
  std::vector<double> peak_time;   // s after the injection onset
  std::vector<double> peak_rate;   // Hz
  int visited = 0;                 // cells visited strongly
  double rank_correlation = 0;     // Spearman(visit time, peak time); NaN with < 3 cells
};

// t_on: reward onset; t_inj: injection onset (the analysis window is [t_inj, t_end)); injection:
// the injected place input (s.n values, A).
ReplaySequence analyse_replay(const RateSeries& s, double t_on, double t_inj, double t_end, const double* injection,
                              const ReplayCriteria& c = {});

// Spearman rank correlation with average ranks for ties; NaN if fewer than 3 pairs or no spread.
double spearman(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace revreplay::sim
