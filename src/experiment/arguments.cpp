#include "experiment/arguments.hpp"

#include "common/errors.hpp"
#include "common/number.hpp"

namespace revreplay::experiment {

std::string out_of_range(const IntRange& r, const std::string& value, const std::string& spelled) {
  return spelled + " " + value + " must be in [" + std::to_string(r.lo) + ", " + std::to_string(r.hi) + "]";
}

void check(const IntRange& r, long long v, const std::string& spelled) {
  if (v < r.lo || (v > 0 && static_cast<unsigned long long>(v) > r.hi)) throw InputError(out_of_range(r, std::to_string(v), spelled));
}

void check(const RealRange& r, double v, const std::string& spelled) {
  if (!(v >= r.lo && v <= r.hi))  // as printf's %f and %g in the C locale: the messages of 0.4.0
    throw InputError(spelled + " " + number_fixed(v) + " must be in [" + number_general(r.lo) + ", " + number_general(r.hi) +
                     "] " + r.unit);
}

}  // namespace revreplay::experiment
