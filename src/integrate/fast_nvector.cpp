#include "common/cpu_dispatch.hpp"
#include "integrate/fast_nvector.hpp"

#include "common/reduce.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>

namespace revreplay::integrate {
namespace {

struct Content {
  sunrealtype* data = nullptr;
  bool own = false;
  SharedLength* shared = nullptr;
};

inline Content* C(N_Vector v) { return static_cast<Content*>(v->content); }

// CVODE's predictor (cvPredict): for k = 1..q, for j = q..k: z[j-1] += z[j], on the Nordsieck
// array z[0..q]. Per element, the same additions in the same order, with the q + 1 values in
// registers instead of q(q+1)/2 passes over memory.
template <int Q>
[[gnu::always_inline]] inline void pascal(sunrealtype* const* z, sunindextype n) {
  typedef sunrealtype v4 __attribute__((vector_size(4 * sizeof(sunrealtype)), aligned(sizeof(sunrealtype))));
  sunrealtype* p[Q + 1];
#pragma GCC unroll 13
  for (int j = 0; j <= Q; ++j) p[j] = z[j];
  sunindextype i = 0;
  for (; i + 4 <= n; i += 4) {
    v4 v[Q + 1];
#pragma GCC unroll 13
    for (int j = 0; j <= Q; ++j) v[j] = *reinterpret_cast<const v4*>(p[j] + i);
#pragma GCC unroll 13
    for (int k = 1; k <= Q; ++k)
#pragma GCC unroll 13
      for (int j = Q; j >= k; --j) v[j - 1] += v[j];
#pragma GCC unroll 13
    for (int j = 0; j < Q; ++j) *reinterpret_cast<v4*>(p[j] + i) = v[j];
  }
  for (; i < n; ++i) {
    sunrealtype v[Q + 1];
    for (int j = 0; j <= Q; ++j) v[j] = p[j][i];
    for (int k = 1; k <= Q; ++k)
      for (int j = Q; j >= k; --j) v[j - 1] += v[j];
    for (int j = 0; j < Q; ++j) p[j][i] = v[j];
  }
}

// pascal<q>, compiled for each target of REVREPLAY_HOT. False if q is not 2..12.
REVREPLAY_HOT bool predict(int q, sunrealtype* const* z, sunindextype n) {
  switch (q) {
    case 2: pascal<2>(z, n); return true;
    case 3: pascal<3>(z, n); return true;
    case 4: pascal<4>(z, n); return true;
    case 5: pascal<5>(z, n); return true;
    case 6: pascal<6>(z, n); return true;
    case 7: pascal<7>(z, n); return true;
    case 8: pascal<8>(z, n); return true;
    case 9: pascal<9>(z, n); return true;
    case 10: pascal<10>(z, n); return true;
    case 11: pascal<11>(z, n); return true;
    case 12: pascal<12>(z, n); return true;
    default: return false;
  }
}

// If the deferred sums from k0 on start with a predictor (above, q >= 2), its order q; else 0.
// z receives z[0..q].
int predictor_at(const SharedLength* s, int k0, sunrealtype** z) {
  const SharedLength::Pending* P = s->pending + k0;
  const int m = s->n_pending - k0;
  // The first row: (z[q-1], z[q]), (z[q-2], z[q-1]), ..., (z[0], z[1]).
  int q = 1;
  while (q < m && q < 12 && P[q].y == P[q - 1].x && P[q].x != P[q - 1].y) ++q;
  if (q < 2 || q * (q + 1) / 2 > m) return 0;
  z[q] = const_cast<sunrealtype*>(P[0].y);
  for (int j = 0; j < q; ++j) z[q - 1 - j] = P[j].x;
  int op = 0;
  for (int k = 1; k <= q; ++k)
    for (int j = q; j >= k; --j, ++op)
      if (P[op].x != z[j - 1] || P[op].y != z[j] || P[op].b != 1.0 || P[op].n != P[0].n) return 0;
  return q;
}

// The deferred sums (SharedLength::pending), in order: predictors by pascal(), the rest one by
// one. Element i of every vector sees the same operations in the same order as one call after
// another would apply them, so the values are identical.
REVREPLAY_HOT void run_pending(SharedLength* s) {
  int k0 = 0;
  sunrealtype* z[13];
  while (k0 < s->n_pending) {
    const sunindextype n = s->pending[k0].n;
    const int q = predictor_at(s, k0, z);
    if (predict(q, z, n)) {
      k0 += q * (q + 1) / 2;
      continue;
    }
    sunrealtype* xd = s->pending[k0].x;
    const sunrealtype* yd = s->pending[k0].y;
    const sunrealtype b = s->pending[k0].b;
#pragma omp simd
    for (sunindextype i = 0; i < n; ++i) xd[i] += b * yd[i];
    ++k0;
  }
  s->n_pending = 0;
}

inline void settle(SharedLength* s) {
  if (s->n_pending != 0) run_pending(s);
}

// The data of v, with every deferred sum of its family done: every operation but the deferring
// linear_sum reaches the data through here.
inline sunrealtype* D(N_Vector v) {
  settle(C(v)->shared);
  return C(v)->data;
}
inline sunindextype N(N_Vector v) { return C(v)->shared->n; }

REVREPLAY_HOT void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  // x += (+-1) y in place, within one family: deferred (b = +-1 makes b y exact, so the sum is
  // the same whether or not the compiler fuses the multiply-add).
  if (a == 1.0 && z == x && (b == 1.0 || b == -1.0) && C(x)->shared == C(y)->shared) {
    SharedLength* s = C(x)->shared;
    if (s->n_pending == SharedLength::kMaxPending) run_pending(s);
    s->pending[s->n_pending++] = {C(x)->data, C(y)->data, b, s->n};
    return;
  }
  const sunrealtype* xd = D(x);
  const sunrealtype* yd = D(y);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
  if (b == 1.0 && z == y) {
#pragma omp simd
    for (sunindextype i = 0; i < n; ++i) zd[i] += a * xd[i];
    return;
  }
  if (a == 1.0 && z == x) {
#pragma omp simd
    for (sunindextype i = 0; i < n; ++i) zd[i] += b * yd[i];
    return;
  }
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
}

REVREPLAY_HOT void set_const(sunrealtype c, N_Vector z) {
  std::fill(D(z), D(z) + N(z), c);
}

void prod(N_Vector x, N_Vector y, N_Vector z) {
  const sunrealtype *xd = D(x), *yd = D(y);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

void div(N_Vector x, N_Vector y, N_Vector z) {
  const sunrealtype *xd = D(x), *yd = D(y);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] / yd[i];
}

REVREPLAY_HOT void scale(sunrealtype c, N_Vector x, N_Vector z) {
  const sunrealtype* xd = D(x);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
  if (c == 1.0) {
    if (z != x) std::copy(xd, xd + n, zd);
    return;
  }
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = c * xd[i];
}

void vabs(N_Vector x, N_Vector z) {
  const sunrealtype* xd = D(x);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]);
}

void inv(N_Vector x, N_Vector z) {
  const sunrealtype* xd = D(x);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = 1.0 / xd[i];
}

void add_const(N_Vector x, sunrealtype b, N_Vector z) {
  const sunrealtype* xd = D(x);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

sunrealtype dot(N_Vector x, N_Vector y) {
  const sunrealtype *xd = D(x), *yd = D(y);
  const sunindextype n = N(x);
  return common::fixed_sum(n, [&](sunindextype i) { return xd[i] * yd[i]; });
}

sunrealtype max_norm(N_Vector x) {
  const sunrealtype* xd = D(x);
  const sunindextype n = N(x);
  sunrealtype m = 0;
#pragma omp simd reduction(max : m)
  for (sunindextype i = 0; i < n; ++i) m = std::max(m, std::fabs(xd[i]));
  return m;
}

REVREPLAY_HOT sunrealtype wsqrsum(N_Vector x, N_Vector w) {
  const sunrealtype *xd = D(x), *wd = D(w);
  const sunindextype n = N(x);
  return common::fixed_sum(n, [&](sunindextype i) {
    const sunrealtype p = xd[i] * wd[i];
    return p * p;
  });
}

REVREPLAY_HOT sunrealtype wsqrsum_mask(N_Vector x, N_Vector w, N_Vector id) {
  const sunrealtype *xd = D(x), *wd = D(w), *m = D(id);
  const sunindextype n = N(x);
  return common::fixed_sum(n, [&](sunindextype i) {
    const sunrealtype p = m[i] > 0 ? xd[i] * wd[i] : 0.0;
    return p * p;
  });
}

sunrealtype wrms_norm(N_Vector x, N_Vector w) { return std::sqrt(wsqrsum(x, w) / double(C(x)->shared->n)); }
sunrealtype wrms_norm_mask(N_Vector x, N_Vector w, N_Vector id) {
  return std::sqrt(wsqrsum_mask(x, w, id) / double(C(x)->shared->n));
}
sunrealtype wl2_norm(N_Vector x, N_Vector w) { return std::sqrt(wsqrsum(x, w)); }

sunrealtype vmin(N_Vector x) {
  const sunrealtype* xd = D(x);
  const sunindextype n = N(x);
  sunrealtype m = xd[0];
#pragma omp simd reduction(min : m)
  for (sunindextype i = 0; i < n; ++i) m = std::min(m, xd[i]);
  return m;
}

sunrealtype l1_norm(N_Vector x) {
  const sunrealtype* xd = D(x);
  const sunindextype n = N(x);
  return common::fixed_sum(n, [&](sunindextype i) { return std::fabs(xd[i]); });
}

void compare(sunrealtype c, N_Vector x, N_Vector z) {
  const sunrealtype* xd = D(x);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
#pragma omp simd
  for (sunindextype i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]) >= c ? 1.0 : 0.0;
}

sunbooleantype inv_test(N_Vector x, N_Vector z) {
  const sunrealtype* xd = D(x);
  sunrealtype* zd = D(z);
  const sunindextype n = N(x);
  bool ok = true;
  for (sunindextype i = 0; i < n; ++i) {
    if (xd[i] == 0.0) ok = false;
    else zd[i] = 1.0 / xd[i];
  }
  return ok ? SUNTRUE : SUNFALSE;
}

sunbooleantype constr_mask(N_Vector c, N_Vector x, N_Vector m) {
  // Same semantics as N_VConstrMask_Serial.
  const sunrealtype *cd = D(c), *xd = D(x);
  sunrealtype* md = D(m);
  const sunindextype n = N(x);
  bool ok = true;
  for (sunindextype i = 0; i < n; ++i) {
    md[i] = 0.0;
    if (cd[i] == 0.0) continue;
    const bool test = (std::fabs(cd[i]) > 1.5 && xd[i] * cd[i] <= 0.0) ||
                      (std::fabs(cd[i]) > 0.5 && xd[i] * cd[i] < 0.0);
    if (test) {
      ok = false;
      md[i] = 1.0;
    }
  }
  return ok ? SUNTRUE : SUNFALSE;
}

sunrealtype min_quotient(N_Vector num, N_Vector den) {
  const sunrealtype *nd = D(num), *dd = D(den);
  const sunindextype n = N(num);
  sunrealtype m = SUN_BIG_REAL;
  for (sunindextype i = 0; i < n; ++i)
    if (dd[i] != 0.0) m = std::min(m, nd[i] / dd[i]);
  return m;
}

// ---- fused operations
REVREPLAY_HOT int linear_combination(int nv, sunrealtype* c, N_Vector* X, N_Vector z) {
  const sunindextype n = N(z);
  sunrealtype* zd = D(z);
  int start = 0;
  if (X[0] == z) {
    if (c[0] != 1.0) {
#pragma omp simd
      for (sunindextype i = 0; i < n; ++i) zd[i] *= c[0];
    }
    start = 1;
  } else {
    const sunrealtype* x0 = D(X[0]);
    const sunrealtype c0 = c[0];
#pragma omp simd
    for (sunindextype i = 0; i < n; ++i) zd[i] = c0 * x0[i];
    start = 1;
  }
  // Two vectors per pass halves the traffic on z.
  int k = start;
  for (; k + 1 < nv; k += 2) {
    const sunrealtype *a = D(X[k]), *b = D(X[k + 1]);
    const sunrealtype ca = c[k], cb = c[k + 1];
#pragma omp simd
    for (sunindextype i = 0; i < n; ++i) zd[i] += ca * a[i] + cb * b[i];
  }
  if (k < nv) {
    const sunrealtype* a = D(X[k]);
    const sunrealtype ca = c[k];
#pragma omp simd
    for (sunindextype i = 0; i < n; ++i) zd[i] += ca * a[i];
  }
  return 0;
}

REVREPLAY_HOT int scale_add_multi(int nv, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunindextype n = N(x);
  const sunrealtype* xd = D(x);
  for (int k = 0; k < nv; ++k) {
    const sunrealtype* yd = D(Y[k]);
    sunrealtype* zd = D(Z[k]);
    const sunrealtype ak = a[k];
#pragma omp simd
    for (sunindextype i = 0; i < n; ++i) zd[i] = ak * xd[i] + yd[i];
  }
  return 0;
}

int dot_prod_multi(int nv, N_Vector x, N_Vector* Y, sunrealtype* d) {
  for (int k = 0; k < nv; ++k) d[k] = dot(x, Y[k]);
  return 0;
}

int linear_sum_vector_array(int nv, sunrealtype a, N_Vector* X, sunrealtype b, N_Vector* Y, N_Vector* Z) {
  for (int k = 0; k < nv; ++k) linear_sum(a, X[k], b, Y[k], Z[k]);
  return 0;
}

REVREPLAY_HOT int scale_vector_array(int nv, sunrealtype* c, N_Vector* X, N_Vector* Z) {
  for (int k = 0; k < nv; ++k) scale(c[k], X[k], Z[k]);
  return 0;
}

int const_vector_array(int nv, sunrealtype c, N_Vector* Z) {
  for (int k = 0; k < nv; ++k) set_const(c, Z[k]);
  return 0;
}

int wrms_norm_vector_array(int nv, N_Vector* X, N_Vector* W, sunrealtype* m) {
  for (int k = 0; k < nv; ++k) m[k] = wrms_norm(X[k], W[k]);
  return 0;
}

int wrms_norm_mask_vector_array(int nv, N_Vector* X, N_Vector* W, N_Vector id, sunrealtype* m) {
  for (int k = 0; k < nv; ++k) m[k] = wrms_norm_mask(X[k], W[k], id);
  return 0;
}

int scale_add_multi_vector_array(int nvec, int nsum, sunrealtype* a, N_Vector* X, N_Vector** Y, N_Vector** Z) {
  for (int j = 0; j < nvec; ++j)
    for (int k = 0; k < nsum; ++k) linear_sum(a[k], X[j], 1.0, Y[k][j], Z[k][j]);
  return 0;
}

int linear_combination_vector_array(int nvec, int nsum, sunrealtype* c, N_Vector** X, N_Vector* Z) {
  N_Vector cols[64];
  for (int j = 0; j < nvec; ++j) {
    if (nsum > 64) return -1;
    for (int k = 0; k < nsum; ++k) cols[k] = X[k][j];
    linear_combination(nsum, c, cols, Z[j]);
  }
  return 0;
}

// ---- constructors and utilities
N_Vector_ID get_id(N_Vector) { return SUNDIALS_NVEC_CUSTOM; }

void destroy(N_Vector v) {
  if (!v) return;
  if (Content* c = C(v)) {
    settle(c->shared);
    if (c->own) delete[] c->data;
    delete c;
  }
  v->content = nullptr;
  N_VFreeEmpty(v);
}

N_Vector clone_empty(N_Vector v) {
  N_Vector w = N_VNewEmpty(v->sunctx);
  if (!w) return nullptr;
  if (N_VCopyOps(v, w) != 0) {
    N_VFreeEmpty(w);
    return nullptr;
  }
  w->content = new (std::nothrow) Content{nullptr, false, C(v)->shared};
  if (!w->content) {
    N_VFreeEmpty(w);
    return nullptr;
  }
  return w;
}

N_Vector clone(N_Vector v) {
  N_Vector w = clone_empty(v);
  if (!w) return nullptr;
  const sunindextype cap = C(v)->shared->cap;
  C(w)->data = new (std::nothrow) sunrealtype[std::size_t(cap > 0 ? cap : 1)]();
  if (!C(w)->data) {
    destroy(w);
    return nullptr;
  }
  C(w)->own = true;
  return w;
}

void space(N_Vector v, sunindextype* lrw, sunindextype* liw) {
  *lrw = C(v)->shared->cap;
  *liw = 1;
}

sunrealtype* get_array(N_Vector v) { return D(v); }
void set_array(sunrealtype* d, N_Vector v) {
  settle(C(v)->shared);
  if (C(v)->own) delete[] C(v)->data;
  C(v)->data = d;
  C(v)->own = false;
}
void* get_comm(N_Vector) { return nullptr; }
sunindextype get_length(N_Vector v) { return N(v); }

void install(N_Vector v) {
  N_Vector_Ops o = v->ops;
  o->nvgetvectorid = get_id;
  o->nvclone = clone;
  o->nvcloneempty = clone_empty;
  o->nvdestroy = destroy;
  o->nvspace = space;
  o->nvgetarraypointer = get_array;
  o->nvsetarraypointer = set_array;
  o->nvgetcommunicator = get_comm;
  o->nvgetlength = get_length;

  o->nvlinearsum = linear_sum;
  o->nvconst = set_const;
  o->nvprod = prod;
  o->nvdiv = div;
  o->nvscale = scale;
  o->nvabs = vabs;
  o->nvinv = inv;
  o->nvaddconst = add_const;
  o->nvdotprod = dot;
  o->nvmaxnorm = max_norm;
  o->nvwrmsnorm = wrms_norm;
  o->nvwrmsnormmask = wrms_norm_mask;
  o->nvmin = vmin;
  o->nvwl2norm = wl2_norm;
  o->nvl1norm = l1_norm;
  o->nvcompare = compare;
  o->nvinvtest = inv_test;
  o->nvconstrmask = constr_mask;
  o->nvminquotient = min_quotient;
  o->nvlinearcombination = linear_combination;
  o->nvscaleaddmulti = scale_add_multi;
  o->nvdotprodmulti = dot_prod_multi;
  o->nvlinearsumvectorarray = linear_sum_vector_array;
  o->nvscalevectorarray = scale_vector_array;
  o->nvconstvectorarray = const_vector_array;
  o->nvwrmsnormvectorarray = wrms_norm_vector_array;
  o->nvwrmsnormmaskvectorarray = wrms_norm_mask_vector_array;
  o->nvscaleaddmultivectorarray = scale_add_multi_vector_array;
  o->nvlinearcombinationvectorarray = linear_combination_vector_array;
  o->nvdotprodlocal = dot;
  o->nvmaxnormlocal = max_norm;
  o->nvminlocal = vmin;
  o->nvl1normlocal = l1_norm;
  o->nvinvtestlocal = inv_test;
  o->nvconstrmasklocal = constr_mask;
  o->nvminquotientlocal = min_quotient;
  o->nvwsqrsumlocal = wsqrsum;
  o->nvwsqrsummasklocal = wsqrsum_mask;
}

}  // namespace

N_Vector new_resizable_vector(SUNContext ctx, SharedLength* shared) {
  N_Vector v = N_VNewEmpty(ctx);
  if (!v) return nullptr;
  install(v);
  v->content = new (std::nothrow) Content{nullptr, false, shared};
  if (!v->content) {
    N_VFreeEmpty(v);
    return nullptr;
  }
  C(v)->data = new (std::nothrow) sunrealtype[std::size_t(shared->cap > 0 ? shared->cap : 1)]();
  if (!C(v)->data) {
    destroy(v);
    return nullptr;
  }
  C(v)->own = true;
  return v;
}

sunrealtype* vector_data(N_Vector v) { return D(v); }

}  // namespace revreplay::integrate
