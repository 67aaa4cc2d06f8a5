#include "sim/decision.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace revreplay::sim {

void DecisionMaker::start_trial(double target) {
  target_ = target;
  last_walk_ = -1e300;
}

Decision DecisionMaker::decide(const double* ytilde, double heading, double now) {
  const model::Params& p = net_.params();
  Decision d;
  double angle = 0;
  net_.population_vector(ytilde, angle, d.magnitude);
  if (d.magnitude >= p.magnitude_threshold) {
    for (int i = 0; i < net_.n_action(); ++i)
      y_[i] = std::clamp(ytilde[i] + p.sigma * rng_.normal(), 0.0, 1.0);
    double m = 0;
    net_.population_vector(y_.data(), target_, m);
  } else {
    d.random_walk = true;
    if (now - last_walk_ > p.walk_min_gap) {
      double t = heading + rng_.uniform(-p.walk_noise, p.walk_noise);
      t = std::fmod(t, 2 * std::numbers::pi);
      if (t < 0) t += 2 * std::numbers::pi;
      target_ = t;
      net_.heading_code(target_, y_.data());
      last_walk_ = now;
    } else {
      d.changed = false;
    }
  }
  d.target = target_;
  return d;
}

}  // namespace revreplay::sim
