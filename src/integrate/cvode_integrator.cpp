// CVODE (SUNDIALS 6.4) behind the Integrator interface.
//
// Method: Adams-Moulton with fixed-point iteration (default) or BDF with matrix-free SPGMR and an
// optional Jacobi preconditioner. Tolerances: scalar rtol/atol on every component. Root finding
// for event witnesses; CVodeSetStopTime at known discontinuities; CVodeReInit after each one.
// The state vector uses revreplay's own -O3 vector operations (fast_nvector.hpp).
// Every SUNDIALS call is checked; a failed step names the flag, the time and the components
// with the largest weighted local error.
#include "common/cpu_dispatch.hpp"
#include <cvode/cvode.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <exception>
#include <functional>
#include <numeric>
#include <sstream>

#include "common/errors.hpp"
#include "integrate/fast_nvector.hpp"
#include "integrate/integrator.hpp"
#include "integrate/registry.hpp"

namespace revreplay::integrate {

Stats& Stats::operator+=(const Stats& o) {
  steps += o.steps;
  rhs_evals += o.rhs_evals;
  error_test_failures += o.error_test_failures;
  nonlinear_iterations += o.nonlinear_iterations;
  nonlinear_failures += o.nonlinear_failures;
  linear_iterations += o.linear_iterations;
  preconditioner_setups += o.preconditioner_setups;
  root_evals += o.root_evals;
  resets += o.resets;
  entries += o.entries;
  psi_events += o.psi_events;
  clip_events += o.clip_events;
  closed_form_clips += o.closed_form_clips;
  state_seconds += o.state_seconds;
  seconds += o.seconds;
  return *this;
}

namespace {

// The fixed-point iteration of CVODE's Adams corrector, ycor <- G(ycor) = gamma f(t, ypred + ycor)
// - rl1 zn1, with SUNDIALS' convergence test (CVODE's own, called back), in two passes over the
// state per iteration instead of seven: y = ypred + ycor; then G, the change and the new
// iterate in one fused loop. The mathematics is that of SUNNonlinSol_FixedPoint without
// acceleration; CVODE's counters (iterations, convergence failures) are kept.
struct FusedFixedPoint {
  SUNNonlinSolSysFn sys = nullptr;  // CVODE's (unused: the map is evaluated here)
  SUNNonlinSolConvTestFn ctest = nullptr;
  void* ctest_data = nullptr;
  int maxiters = 3, curiter = 0;
  long niters = 0, nconvfails = 0;
  // Set by the integrator:
  std::function<int(double, N_Vector, N_Vector)> rhs;  // f(t, y) -> out; 0 ok, <0 failure
  N_Vector y = nullptr, f = nullptr, delta = nullptr;
  long rhs_evals = 0;

  static FusedFixedPoint* of(SUNNonlinearSolver nls) { return static_cast<FusedFixedPoint*>(nls->content); }

  REVREPLAY_HOT static int solve(SUNNonlinearSolver nls, N_Vector, N_Vector ycor, N_Vector w, sunrealtype tol, sunbooleantype,
                   void* mem) {
    FusedFixedPoint* fp = of(nls);
    sunrealtype tcur = 0, gamma = 0, rl1 = 0;
    N_Vector ypred = nullptr, yn = nullptr, fn = nullptr, zn1 = nullptr;
    void* ud = nullptr;
    if (CVodeGetNonlinearSystemData(mem, &tcur, &ypred, &yn, &fn, &gamma, &rl1, &zn1, &ud) != CV_SUCCESS)
      return SUN_NLS_MEM_NULL;
    fp->niters = 0;
    fp->nconvfails = 0;
    const sunindextype n = N_VGetLength(ycor);
    for (fp->curiter = 0; fp->curiter < fp->maxiters; ++fp->curiter) {
      N_VLinearSum(1.0, ypred, 1.0, ycor, fp->y);
      const int r = fp->rhs(tcur, fp->y, fp->f);
      ++fp->rhs_evals;
      if (r != 0) return CV_RHSFUNC_FAIL;
      const double* fd = vector_data(fp->f);
      const double* z1 = vector_data(zn1);
      double* yc = vector_data(ycor);
      double* dd = vector_data(fp->delta);
#pragma omp simd
      for (sunindextype i = 0; i < n; ++i) {
        const double g = gamma * fd[i] - rl1 * z1[i];
        dd[i] = g - yc[i];
        yc[i] = g;
      }
      ++fp->niters;
      const int t = fp->ctest(nls, ycor, fp->delta, tol, w, fp->ctest_data);
      if (t == SUN_NLS_SUCCESS) return SUN_NLS_SUCCESS;
      if (t != SUN_NLS_CONTINUE) {
        ++fp->nconvfails;
        return t;
      }
    }
    ++fp->nconvfails;
    return SUN_NLS_CONV_RECVR;
  }

  static SUNNonlinearSolver make(SUNContext ctx, FusedFixedPoint* fp) {
    SUNNonlinearSolver nls = SUNNonlinSolNewEmpty(ctx);
    if (!nls) return nullptr;
    nls->content = fp;
    nls->ops->gettype = [](SUNNonlinearSolver) { return SUNNONLINEARSOLVER_FIXEDPOINT; };
    nls->ops->initialize = [](SUNNonlinearSolver s) {
      of(s)->niters = 0;
      of(s)->nconvfails = 0;
      return int(SUN_NLS_SUCCESS);
    };
    nls->ops->solve = solve;
    nls->ops->free = [](SUNNonlinearSolver s) {
      s->content = nullptr;  // owned by the integrator
      SUNNonlinSolFreeEmpty(s);
      return int(SUN_NLS_SUCCESS);
    };
    nls->ops->setsysfn = [](SUNNonlinearSolver s, SUNNonlinSolSysFn fn) {
      of(s)->sys = fn;
      return int(SUN_NLS_SUCCESS);
    };
    nls->ops->setctestfn = [](SUNNonlinearSolver s, SUNNonlinSolConvTestFn fn, void* data) {
      of(s)->ctest = fn;
      of(s)->ctest_data = data;
      return int(SUN_NLS_SUCCESS);
    };
    nls->ops->setmaxiters = [](SUNNonlinearSolver s, int m) {
      of(s)->maxiters = m;
      return int(SUN_NLS_SUCCESS);
    };
    nls->ops->getnumiters = [](SUNNonlinearSolver s, long* v) {
      *v = of(s)->niters;
      return int(SUN_NLS_SUCCESS);
    };
    nls->ops->getcuriter = [](SUNNonlinearSolver s, int* v) {
      *v = of(s)->curiter;
      return int(SUN_NLS_SUCCESS);
    };
    nls->ops->getnumconvfails = [](SUNNonlinearSolver s, long* v) {
      *v = of(s)->nconvfails;
      return int(SUN_NLS_SUCCESS);
    };
    return nls;
  }
};

class Cvode final : public Integrator {
 public:
  Cvode(System& sys, const Options& opt) : sys_(sys), opt_(opt), n_(sys.size()) {
    check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create");
    shared_.cap = std::max(sys.capacity(), n_);
    shared_.n = n_;
    y_ = new_resizable_vector(ctx_, &shared_);
    if (!y_) throw NumericalError("cannot allocate the CVODE state vector");
    yout_ = N_VClone(y_);
    if (!yout_) throw NumericalError("cannot allocate the CVODE output vector");
    found_.assign(std::max(sys_.n_roots(), 0), 0);
  }

  ~Cvode() override {
    if (mem_) CVodeFree(&mem_);
    if (nls_) SUNNonlinSolFree(nls_);
    for (N_Vector v : {fp_.y, fp_.f, fp_.delta})
      if (v) N_VDestroy(v);
    if (ls_) SUNLinSolFree(ls_);
    if (pinv_) N_VDestroy(pinv_);
    if (yout_) N_VDestroy(yout_);
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
  }

  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  std::string name() const override { return opt_.method == Method::adams ? "cvode-adams" : "cvode-bdf"; }

  void reset(double t0, const double* y0) override {
    // The system may have changed its size since the last restart (an active set): every
    // vector CVODE holds shares this length.
    n_ = sys_.size();
    if (n_ > shared_.cap) throw NumericalError("CVODE: state larger than the system's capacity");
    shared_.n = n_;
    std::copy(y0, y0 + n_, vector_data(y_));
    std::copy(y0, y0 + n_, vector_data(yout_));
    t_ = t0;
    if (!mem_) {
      setup(t0);
    } else {
      accumulate();
      check(CVodeReInit(mem_, t0, y_), "CVodeReInit");
      ++resets_;
    }
    std::fill(found_.begin(), found_.end(), 0);
  }

  Advance advance(double tout, double tstop) override {
    if (tout <= t_) return Advance::reached;
    check(CVodeSetStopTime(mem_, tstop), "CVodeSetStopTime");
    sunrealtype tret = t_;
    const int flag = CVode(mem_, tout, yout_, &tret, CV_NORMAL);
    if (pending_) {
      std::exception_ptr e = pending_;
      pending_ = nullptr;
      std::rethrow_exception(e);
    }
    if (flag < 0) fail(flag, tret);
    t_ = tret;
    std::fill(found_.begin(), found_.end(), 0);
    if (flag == CV_ROOT_RETURN) {
      check(CVodeGetRootInfo(mem_, found_.data()), "CVodeGetRootInfo");
      return Advance::root;
    }
    return Advance::reached;
  }

  double t() const override { return t_; }
  const double* y() const override { return vector_data(yout_); }
  const std::vector<int>& roots_found() const override { return found_; }

  Stats stats() const override {
    Stats s = done_;
    if (mem_) s += current();
    s.resets = resets_;
    return s;
  }

 private:
  static int rhs_tramp(sunrealtype t, N_Vector y, N_Vector ydot, void* ud) {
    auto* self = static_cast<Cvode*>(ud);
    try {
      self->sys_.rhs(t, vector_data(y), vector_data(ydot));
      return 0;
    } catch (...) {
      self->pending_ = std::current_exception();
      return -1;  // unrecoverable
    }
  }

  REVREPLAY_HOT static int ewt_tramp(N_Vector y, N_Vector w, void* ud) {
    const auto* self = static_cast<const Cvode*>(ud);
    const double* yd = vector_data(y);
    double* wd = vector_data(w);
    const double rtol = self->opt_.rtol, atol = self->opt_.atol;
    const int n = self->n_;
    double lo = 1.0;
#pragma omp simd reduction(min : lo)
    for (int i = 0; i < n; ++i) {
      const double d = rtol * std::fabs(yd[i]) + atol;
      lo = std::min(lo, d);
      wd[i] = 1.0 / d;
    }
    return lo > 0.0 ? 0 : -1;
  }

  static int root_tramp(sunrealtype t, N_Vector y, sunrealtype* g, void* ud) {
    auto* self = static_cast<Cvode*>(ud);
    try {
      self->sys_.roots(t, vector_data(y), g);
      return 0;
    } catch (...) {
      self->pending_ = std::current_exception();
      return -1;
    }
  }

  static int psetup(sunrealtype t, N_Vector y, N_Vector, sunbooleantype, sunbooleantype* jcur,
                    sunrealtype gamma, void* ud) {
    auto* self = static_cast<Cvode*>(ud);
    double* p = vector_data(self->pinv_);
    self->sys_.jacobian_diagonal(t, vector_data(y), p);
    for (int i = 0; i < self->n_; ++i) {
      const double d = 1.0 - gamma * p[i];
      p[i] = d != 0.0 ? 1.0 / d : 1.0;
    }
    *jcur = SUNTRUE;
    return 0;
  }

  static int psolve(sunrealtype, N_Vector, N_Vector, N_Vector r, N_Vector z, sunrealtype, sunrealtype,
                    int, void* ud) {
    auto* self = static_cast<Cvode*>(ud);
    N_VProd(r, self->pinv_, z);
    return 0;
  }

  void setup(double t0) {
    mem_ = CVodeCreate(opt_.method == Method::adams ? CV_ADAMS : CV_BDF, ctx_);
    if (!mem_) throw NumericalError("CVodeCreate failed");
    check(CVodeInit(mem_, rhs_tramp, t0, y_), "CVodeInit");
    check(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    // Scalar tolerances, ewt_i = 1 / (rtol |y_i| + atol), computed in one pass (CVODE's own
    // version makes four: abs, scale, add, invert).
    check(CVodeWFtolerances(mem_, ewt_tramp), "CVodeWFtolerances");
    check(CVodeSetMaxNumSteps(mem_, opt_.max_steps), "CVodeSetMaxNumSteps");
    if (opt_.max_step > 0) check(CVodeSetMaxStep(mem_, opt_.max_step), "CVodeSetMaxStep");
    if (opt_.max_order > 0) check(CVodeSetMaxOrd(mem_, opt_.max_order), "CVodeSetMaxOrd");
    if (opt_.method == Method::adams) {
      fp_.y = N_VClone(y_);
      fp_.f = N_VClone(y_);
      fp_.delta = N_VClone(y_);
      if (!fp_.y || !fp_.f || !fp_.delta) throw NumericalError("cannot allocate the fixed-point vectors");
      fp_.rhs = [this](double t, N_Vector y, N_Vector f) { return rhs_tramp(t, y, f, this); };
      nls_ = FusedFixedPoint::make(ctx_, &fp_);
      if (!nls_) throw NumericalError("cannot create the fixed-point solver");
      check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    } else {
      const bool jacobi = opt_.precond == Precond::jacobi;
      ls_ = SUNLinSol_SPGMR(y_, jacobi ? SUN_PREC_LEFT : SUN_PREC_NONE, 5, ctx_);
      if (!ls_) throw NumericalError("SUNLinSol_SPGMR failed");
      check(CVodeSetLinearSolver(mem_, ls_, nullptr), "CVodeSetLinearSolver");
      if (jacobi) {
        pinv_ = N_VClone(y_);
        check(CVodeSetPreconditioner(mem_, psetup, psolve), "CVodeSetPreconditioner");
      }
    }
    const int nr = sys_.n_roots();
    if (nr > 0) {
      check(CVodeRootInit(mem_, nr, root_tramp), "CVodeRootInit");
      std::vector<int> dirs = sys_.root_directions();
      if (int(dirs.size()) == nr) check(CVodeSetRootDirection(mem_, dirs.data()), "CVodeSetRootDirection");
      // Roots exactly at a restart are not reported (the witness starts at its boundary).
      check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
    }
  }

  Stats current() const {
    Stats s;
    long v = 0;
    CVodeGetNumSteps(mem_, &v); s.steps = v;
    CVodeGetNumRhsEvals(mem_, &v); s.rhs_evals = v + fp_.rhs_evals - fp_base_evals_;
    CVodeGetNumErrTestFails(mem_, &v); s.error_test_failures = v;
    CVodeGetNumNonlinSolvIters(mem_, &v); s.nonlinear_iterations = v;
    CVodeGetNumNonlinSolvConvFails(mem_, &v); s.nonlinear_failures = v;
    if (ls_) {
      CVodeGetNumLinIters(mem_, &v); s.linear_iterations = v;
      CVodeGetNumPrecEvals(mem_, &v); s.preconditioner_setups = v;
      long lf = 0;
      CVodeGetNumLinRhsEvals(mem_, &lf); s.rhs_evals += lf;
    }
    if (sys_.n_roots() > 0) { CVodeGetNumGEvals(mem_, &v); s.root_evals = v; }
    return s;
  }

  // CVodeReInit zeroes the counters: keep what was counted so far.
  void accumulate() {
    done_ += current();
    fp_base_evals_ = fp_.rhs_evals;
  }

  void check(int flag, const char* what) const {
    if (flag < 0) {
      char* name = CVodeGetReturnFlagName(flag);
      std::ostringstream os;
      os.imbue(std::locale::classic());  // the "C" locale's numbers, whatever the process's global locale
      os << what << " failed: " << name << " (flag " << flag << ")";
      free(name);
      throw NumericalError(os.str());
    }
  }

  [[noreturn]] void fail(int flag, double t) {
    std::ostringstream os;
    os.imbue(std::locale::classic());
    char* name = CVodeGetReturnFlagName(flag);
    os << "CVODE failed at t = " << t << " s: " << name << " (flag " << flag << ")";
    free(name);
    // The components with the largest weighted local error estimates.
    N_Vector ele = N_VClone(y_), ewt = N_VClone(y_);
    if (CVodeGetEstLocalErrors(mem_, ele) == CV_SUCCESS && CVodeGetErrWeights(mem_, ewt) == CV_SUCCESS) {
      const double* e = vector_data(ele);
      const double* w = vector_data(ewt);
      std::vector<int> idx(n_);
      std::iota(idx.begin(), idx.end(), 0);
      auto key = [&](int i) { return std::isfinite(e[i] * w[i]) ? std::fabs(e[i] * w[i]) : 1e300; };
      const int k = std::min(5, n_);
      std::partial_sort(idx.begin(), idx.begin() + k, idx.end(), [&](int a, int b) { return key(a) > key(b); });
      os << "; largest weighted local errors:";
      for (int m = 0; m < k; ++m) os << " " << sys_.component_name(idx[m]) << "=" << key(idx[m]);
    }
    N_VDestroy(ele);
    N_VDestroy(ewt);
    throw NumericalError(os.str());
  }

  System& sys_;
  Options opt_;
  int n_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector yout_ = nullptr;
  N_Vector pinv_ = nullptr;
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  FusedFixedPoint fp_;
  long fp_base_evals_ = 0;  // fp_.rhs_evals at the last CVodeReInit (which zeroes CVODE's counters)
  SUNLinearSolver ls_ = nullptr;
  SharedLength shared_;
  std::vector<int> found_;
  double t_ = 0;
  Stats done_;
  long resets_ = 0;
  std::exception_ptr pending_;
};

}  // namespace

namespace {

class CvodeKind final : public Kind {
 public:
  std::string summary() const override { return "CVODE, variable step (default)"; }
  std::unique_ptr<Integrator> make(System& sys, const Options& opt) const override { return std::make_unique<Cvode>(sys, opt); }
  Scope scope() const override { return Scope::active_set; }
};

}  // namespace

const Kind& cvode_integrator() {
  static const CvodeKind k;
  return k;
}

}  // namespace revreplay::integrate
