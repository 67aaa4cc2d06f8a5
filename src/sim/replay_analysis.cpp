#include "sim/replay_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace revreplay::sim {

void RateSeries::add(double time, const double* rates) {
  t.push_back(time);
  x.emplace_back(rates, rates + n);
}

namespace {
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
    const double avg = 0.5 * double(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[idx[k]] = avg;
    i = j + 1;
  }
  return r;
}
}  // namespace

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n < 3 || b.size() != n) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / double(n);
  const double mb = std::accumulate(rb.begin(), rb.end(), 0.0) / double(n);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (ra[i] - ma) * (rb[i] - mb);
    saa += (ra[i] - ma) * (ra[i] - ma);
    sbb += (rb[i] - mb) * (rb[i] - mb);
  }
  if (saa == 0 || sbb == 0) return std::numeric_limits<double>::quiet_NaN();
  return sab / std::sqrt(saa * sbb);
}

ReplaySequence analyse_replay(const RateSeries& s, double t_on, double t_inj, double t_end, const double* injection,
                              const ReplayCriteria& c) {
  ReplaySequence out;
  const int kPlace = s.n;
  const std::size_t n = std::size_t(kPlace);
  std::vector<double> visit_peak(n, 0.0), visit_t(n, 0.0), rep_peak(n, 0.0), rep_t(n, 0.0);
  for (std::size_t r = 0; r < s.t.size(); ++r) {
    const double t = s.t[r];
    for (int k = 0; k < kPlace; ++k) {
      const double x = s.x[r][k];
      if (t < t_on && x > visit_peak[k]) {
        visit_peak[k] = x;
        visit_t[k] = t;
      }
      if (t >= t_inj && t < t_end && x > rep_peak[k]) {
        rep_peak[k] = x;
        rep_t[k] = t - t_inj;
      }
    }
  }
  std::vector<int> cells;
  for (int k = 0; k < kPlace; ++k) {
    if (visit_peak[k] < c.visit_threshold) continue;
    ++out.visited;
    if (injection[k] >= c.direct_input || rep_peak[k] <= c.replay_threshold) continue;
    cells.push_back(k);
  }
  std::sort(cells.begin(), cells.end(), [&](int a, int b) { return visit_t[a] < visit_t[b]; });
  for (int k : cells) {
    out.cells.push_back(k);
    out.visit_time.push_back(visit_t[k]);
    out.peak_time.push_back(rep_t[k]);
    out.peak_rate.push_back(rep_peak[k]);
  }
  out.rank_correlation = spearman(out.visit_time, out.peak_time);
  return out;
}

}  // namespace revreplay::sim
