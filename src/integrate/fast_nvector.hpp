// revreplay's own N_Vector for CVODE: serial data, optimised operations, and a length that the
// integrator can change between restarts.
//
// Debian's SUNDIALS 6.4 is compiled without optimisation, and its serial vector leaves the fused
// operations unset, so CVODE would fall back to chains of slow linear sums. This vector provides
// every operation CVODE, SPGMR and the fixed-point solver use as -O3 loops (sums in a fixed
// eight-lane order, common/reduce.hpp, so that results do not depend on buffer alignment) and the
// fused and vector-array operations.
//
// Resizable: each vector owns `capacity` values, and every clone of a vector shares one
// SharedLength. The integrator sets `n` (and the divisor of the weighted RMS norm) before
// CVodeReInit, and every vector CVODE and its solvers hold follows. This is how the active-set
// network integrates only the columns that move (sim/active_set_engine.cpp).
#pragma once

#include <sundials/sundials_nvector.h>

namespace revreplay::integrate {

struct SharedLength {
  sunindextype n = 0;    // current length
  sunindextype cap = 0;  // allocated length of every vector
  // Deferred in-place sums x += b y (b = +-1) of this family (fast_nvector.cpp: CVODE's predictor
  // and its restore after a failed step are q(q+1)/2 of them in a row; run together, block by
  // block, they make one pass over the Nordsieck array instead of q(q+1)/2). Any other access to
  // a vector of the family runs them first, in order, so every value is the one the sums in
  // turn would give.
  struct Pending {
    sunrealtype* x;
    const sunrealtype* y;
    sunrealtype b;
    sunindextype n;
  };
  static constexpr int kMaxPending = 96;
  int n_pending = 0;
  Pending pending[kMaxPending];
};

// A new vector of `shared->cap` values (zeroed) whose length is shared->n. `shared` must outlive
// the vector and all its clones.
N_Vector new_resizable_vector(SUNContext ctx, SharedLength* shared);
sunrealtype* vector_data(N_Vector v);

}  // namespace revreplay::integrate
