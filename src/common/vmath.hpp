// A vectorisable exp, accurate to about 1 ulp, for the loops that set the cost of the model
// (place input, heading code, action sigmoids): with `#pragma omp simd` GCC turns it into SIMD
// code, where glibc's exp is a scalar call. Range reduction x = k ln2 + r with a two-part ln2
// (Cody-Waite), a degree-13 Taylor polynomial on |r| <= ln2/2 (truncation < 2e-17 relative), and
// 2^k assembled from bits. Results below 2^-1022 are flushed to 0 (x < -708.3); x > 709 gives inf (the true overflow is at 709.78).
// Branch-free, so that GCC vectorises the loops that call it: the build adds -fno-trapping-math
// (without it GCC will not if-convert the comparisons), and 2^k comes from the integer bits of the
// rounded value (AVX2 has no double -> int64 conversion).
#pragma once

#include <cstdint>
#include <cstring>
#include <limits>

namespace revreplay::common {

#pragma omp declare simd notinbranch
inline double vexp(double x) {
  constexpr double kLog2e = 1.4426950408889634074;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // ln2 with the low 32 bits zero
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShift = 6755399441055744.0;           // 1.5 * 2^52: round to nearest
  const double xc = x < -708.3 ? -708.3 : (x > 709.0 ? 709.0 : x);
  const double big = xc * kLog2e + kShift;  // k in the low bits of the mantissa
  const double kd = big - kShift;
  const double r = (xc - kd * kLn2Hi) - kd * kLn2Lo;
  // exp(r), Horner, coefficients 1/n!.
  double p = 1.0 / 6227020800.0;
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  std::uint64_t bb;
  std::memcpy(&bb, &big, sizeof bb);
  constexpr std::uint64_t kShiftBits = 0x4338000000000000ULL;  // the bits of kShift
  const std::uint64_t bits = (bb - kShiftBits + 1023) << 52;    // (k + 1023) << 52, k in [-1022, 1023]
  double scale;
  std::memcpy(&scale, &bits, sizeof scale);
  const double y = p * scale;
  const double lo = x < -708.3 ? 0.0 : y;
  return x > 709.0 ? std::numeric_limits<double>::infinity() : lo;
}

#pragma omp declare simd notinbranch
inline double vlogistic(double a) { return 1.0 / (1.0 + vexp(-a)); }

}  // namespace revreplay::common
