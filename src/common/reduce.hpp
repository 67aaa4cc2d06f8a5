// Sums with a fixed association, so that results do not depend on where a buffer happens to
// be in memory. (`omp simd reduction` lets the compiler peel a loop until the data is aligned,
// and the peel - hence the order of the additions - changes with the allocation address: two
// runs of the same experiment in different threads then differ in the last bits.)
// Eight lanes, each summing every eighth term, combined pairwise; the tail is added last.
#pragma once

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

}  // namespace revreplay::common
