// Plain explicit Euler on the same right-hand side as CVODE, for accuracy studies:
//   y_{k+1} = P(y_k + h f(t_k, y_k)),  h = dt (shortened only to land on tstop),
// where P is the system's projection onto its bounds (System::project). Output between grid points is the linear
// interpolant (Euler's natural dense output), so the sampling never changes the solution.
// Roots: a sign change of a witness across a step is located by bisection on the interpolant.
#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "integrate/integrator.hpp"
#include "integrate/registry.hpp"

namespace revreplay::integrate {
namespace {

class Euler final : public Integrator {
 public:
  Euler(System& sys, const Options& opt)
      : sys_(sys), dt_(opt.dt), n_(sys.size()),
        y0_(n_), y1_(n_), f_(n_), out_(n_), nr_(sys.n_roots()), g0_(nr_), g1_(nr_), gm_(nr_),
        found_(nr_, 0), dirs_(sys.root_directions()) {
    if (int(dirs_.size()) != nr_) dirs_.assign(nr_, 0);
  }

  std::string name() const override { return "euler"; }

  void reset(double t0, const double* y) override {
    std::copy(y, y + n_, y1_.begin());
    std::copy(y, y + n_, out_.begin());
    t1_ = t0;
    t_ = t0;
    std::fill(found_.begin(), found_.end(), 0);
    if (nr_ > 0) sys_.roots(t1_, y1_.data(), g1_.data());
    ++stats_.resets;
  }

  Advance advance(double tout, double tstop) override {
    std::fill(found_.begin(), found_.end(), 0);
    // tout may lie inside the last step taken.
    while (t1_ < tout) {
      const double h = std::min(dt_, tstop - t1_);
      if (!(h > 0)) break;
      y0_.swap(y1_);
      t0_ = t1_;
      if (nr_ > 0) g0_ = g1_;
      sys_.rhs(t0_, y0_.data(), f_.data());
      ++stats_.rhs_evals;
      ++stats_.steps;
      for (int i = 0; i < n_; ++i) y1_[i] = y0_[i] + h * f_[i];
      sys_.project(y1_.data());
      // Land exactly on tstop when the remaining gap is below round-off of the grid.
      t1_ = (tstop - (t0_ + h) <= 1e-12 * std::max(1.0, std::fabs(tstop))) ? tstop : t0_ + h;
      if (nr_ > 0 && locate_root()) return Advance::root;
    }
    interpolate(std::min(tout, t1_));
    return Advance::reached;
  }

  double t() const override { return t_; }
  const double* y() const override { return out_.data(); }
  const std::vector<int>& roots_found() const override { return found_; }
  Stats stats() const override { return stats_; }

 private:
  void interpolate(double t) {
    t_ = t;
    if (t >= t1_) {
      std::copy(y1_.begin(), y1_.end(), out_.begin());
      return;
    }
    const double a = (t - t0_) / (t1_ - t0_);
    for (int i = 0; i < n_; ++i) out_[i] = y0_[i] + a * (y1_[i] - y0_[i]);
  }

  bool crosses(int k, double a, double b) const {
    if (dirs_[k] >= 0 && a < 0 && b >= 0) return true;
    if (dirs_[k] <= 0 && a > 0 && b <= 0) return true;
    return false;
  }

  bool locate_root() {
    sys_.roots(t1_, y1_.data(), g1_.data());
    ++stats_.root_evals;
    bool any = false;
    for (int k = 0; k < nr_; ++k) any = any || crosses(k, g0_[k], g1_[k]);
    if (!any) return false;
    // Bisection on the linear interpolant for the earliest crossing.
    double lo = t0_, hi = t1_;
    for (int it = 0; it < 60 && hi - lo > 1e-13 * std::max(1.0, std::fabs(hi)); ++it) {
      const double mid = 0.5 * (lo + hi);
      interpolate(mid);
      sys_.roots(mid, out_.data(), gm_.data());
      ++stats_.root_evals;
      bool first_half = false;
      for (int k = 0; k < nr_; ++k) first_half = first_half || crosses(k, g0_[k], gm_[k]);
      if (first_half) hi = mid;
      else lo = mid;
    }
    interpolate(hi);
    sys_.roots(hi, out_.data(), gm_.data());
    for (int k = 0; k < nr_; ++k)
      if (crosses(k, g0_[k], gm_[k])) found_[k] = g0_[k] < 0 ? 1 : -1;
    // Continue from the root on a fresh grid.
    std::copy(out_.begin(), out_.end(), y1_.begin());
    t1_ = hi;
    g1_ = gm_;
    return true;
  }

  System& sys_;
  double dt_;
  int n_;
  std::vector<double> y0_, y1_, f_, out_;
  int nr_;
  std::vector<double> g0_, g1_, gm_;
  std::vector<int> found_;
  std::vector<int> dirs_;
  double t0_ = 0, t1_ = 0, t_ = 0;
  Stats stats_;
};

class EulerKind final : public Kind {
 public:
  std::string summary() const override {
    return "fixed-step explicit Euler (numerics.dt), or the published 10 ms stepper with numerics.euler_scheme = published";
  }
  std::unique_ptr<Integrator> make(System& sys, const Options& opt) const override { return std::make_unique<Euler>(sys, opt); }
  bool published_scheme() const override { return true; }
  bool fixed_step() const override { return true; }
};

}  // namespace

const Kind& euler_integrator() {
  static const EulerKind k;
  return k;
}

}  // namespace revreplay::integrate
