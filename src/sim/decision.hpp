// Target-heading decisions (paper "Striatal Action Cells", "Semi-Random Walk Module";
// docs/model.md §N1 and §N8.3). Every decision interval:
//   m = |population vector of y~| (noise-free);
//   m >= threshold: y = clip(y~ + N(0, sigma^2), 0, 1), target = angle of the population vector of y;
//   else the semi-random walk: target = heading + U(-noise, noise), y = heading code of the target,
//        changed only when more than walk.min_gap has passed since the last random-walk change
//        (when blocked, the previous target and y are kept, even a network one).
#pragma once

#include <vector>

#include "model/network.hpp"
#include "sim/rng.hpp"

namespace revreplay::sim {

struct Decision {
  double target = 0;         // rad in [0, 2pi)
  double magnitude = 0;      // |population vector of y~|
  bool random_walk = false;  // the semi-random walk was in charge
  bool changed = true;       // false when the walk's gap kept the previous target
};

class DecisionMaker {
 public:
  DecisionMaker(const model::Network& net, Rng& rng) : net_(net), rng_(rng), y_(std::size_t(net.n_action())) {}

  // ytilde: the noise-free action means now; heading: the current heading; now: the clock the
  // walk's gap is measured on. Updates y() (the action values of the decision).
  Decision decide(const double* ytilde, double heading, double now);
  void start_trial(double target);  // a new trial: no walk change yet, target = start heading

  const double* y() const { return y_.data(); }
  double target() const { return target_; }

 private:
  const model::Network& net_;
  Rng& rng_;
  std::vector<double> y_;  // (A)
  double target_ = 0;
  double last_walk_ = -1e300;
};

}  // namespace revreplay::sim
