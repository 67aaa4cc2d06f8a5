// The robot's pose as a function of time, as the network's input. Trajectory files and the
// closed loop both feed the network through a C^1 piecewise-cubic Hermite interpolant (positions
// and unwrapped heading), so that a variable-step integrator sees smooth inputs.
#pragma once

#include <cstddef>
#include <vector>

#include "body/body.hpp"

namespace revreplay::sim {

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  virtual body::Pose pose_at(double t) const = 0;
};

// Knots (t_k, x_k, y_k, theta_k) with derivatives; theta is unwrapped internally so that the
// interpolant never turns the long way round. pose_at returns theta wrapped to [0, 2pi).
class HermitePath final : public PoseSource {
 public:
  struct Knot {
    double t, x, y, theta, dx, dy, dtheta;
  };
  HermitePath() = default;
  // Derivatives from the knots themselves (three-point non-uniform differences, one-sided at
  // the ends): C^1 everywhere, exact for straight lines at constant speed.
  // `jumps` (ascending sample indices k > 0) are pose jumps between samples k-1 and k (a new
  // start): the path is cut there. The piece before continues sample k-1's motion linearly up
  // to t_k, and the pose jumps to sample k at t_k exactly (pose_at is right-continuous); each
  // piece is C^1 with one-sided derivatives at its ends.
  static HermitePath from_samples(const std::vector<double>& t, const std::vector<double>& x,
                                  const std::vector<double>& y, const std::vector<double>& theta,
                                  const std::vector<std::size_t>& jumps = {});
  // Append a knot with known derivatives (closed loop: the body's pose and twist).
  void push(const Knot& k);
  void clear() { knots_.clear(); cursor_ = 0; }
  // Drop knots entirely before t (keeps the one at or before t).
  void trim_before(double t);
  // Drop knots at or after t (a rollback; at least the first knot is kept).
  void truncate_from(double t);
  bool empty() const { return knots_.empty(); }
  body::Pose pose_at(double t) const override;
  const std::vector<Knot>& knots() const { return knots_; }

 private:
  std::vector<Knot> knots_;
  mutable std::size_t cursor_ = 0;
};

// Indices k where the samples jump between k-1 and k: a move of more than twice what a body of
// top speed `max_speed` (m/s) and top turn rate `max_turn` (rad/s) can make in the interval.
std::vector<std::size_t> find_pose_jumps(const std::vector<double>& t, const std::vector<double>& x,
                                         const std::vector<double>& y, const std::vector<double>& theta,
                                         double max_speed, double max_turn);

}  // namespace revreplay::sim
