// A vector sized once at construction (to the network's size), with std::array's fill(): the
// engines' scratch and state arrays, which were std::arrays of the compile-time network size.
// Size it where the owner is constructed; nothing in a right-hand side or a step resizes it.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace revreplay::common {

template <class T>
class Buffer : public std::vector<T> {
 public:
  using std::vector<T>::vector;
  Buffer() = default;
  explicit Buffer(int n, const T& v = T()) : std::vector<T>(std::size_t(n < 0 ? 0 : n), v) {}
  void fill(const T& v) { std::fill(this->begin(), this->end(), v); }
};

}  // namespace revreplay::common
