// Sums with a fixed association, so that results do not depend on where a buffer happens to
// be in memory. (`omp simd reduction` lets the compiler peel a loop until the data is aligned,
// and the peel - hence the order of the additions - changes with the allocation address: two
// runs of the same experiment in different threads then differ in the last bits.)
// Eight lanes, each summing every eighth term, combined pairwise; the tail is added last.
#pragma once

#include <cfloat>
#include <cmath>
#include <cstddef>

namespace revreplay::common {

// sum_i f(i) for i in [0, n)
template <class I, class F>
inline double fixed_sum(I n, F f) {
  double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  const I blocks = n / 8;
  for (I b = 0; b < blocks; ++b)
#pragma omp simd
    for (int l = 0; l < 8; ++l) s[l] += f(b * 8 + l);
  double tail = 0;
  for (I i = blocks * 8; i < n; ++i) tail += f(i);
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])) + tail;
}

// The L2 norm of v_i = f(i), i in [0, n), safe from overflow and underflow: sqrt(fixed_sum of
// the squares) - bit for bit - whenever that sum is finite and normal (every weight column in
// practice), and otherwise the same sum on v / max|v|, times max|v| (columns of 1e200 or 1e-200
// from a weights file, whose squares would overflow to infinity or underflow to zero).
template <class I, class F>
inline double safe_norm(I n, F f) {
  const double n2 = fixed_sum(n, [&](I i) { return f(i) * f(i); });
  if (n2 >= DBL_MIN && n2 <= DBL_MAX) return std::sqrt(n2);
  double m = 0;
  for (I i = 0; i < n; ++i) m = std::fmax(m, std::fabs(f(i)));
  if (!(m > 0) || !std::isfinite(m)) return std::sqrt(n2);  // all zero, or a non-finite value: as is
  // (Divided, not multiplied by 1 / m: for a subnormal m, 1 / m is infinite and 0 * inf a NaN.)
  return m * std::sqrt(fixed_sum(n, [&](I i) { return (f(i) / m) * (f(i) / m); }));
}

}  // namespace revreplay::common
