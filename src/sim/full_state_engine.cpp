// The full-state engine (sim/engine.hpp): a fixed-step integrator (plain Euler) on the whole
// network state, projected onto its bounds after every step. Two integrators over one state: the
// full system while the weights move (R != 0), and the prefix before W otherwise (dW/dt = 0
// exactly; W is then a constant input).
#include <algorithm>
#include <memory>

#include "common/stop.hpp"
#include "integrate/registry.hpp"
#include "sim/continuous_engine.hpp"

namespace revreplay::sim {

class FullStateEngine final : public ContinuousEngine {
 public:
  FullStateEngine(const model::Network& net, const double* W0, const PoseSource& poses);
  integrate::Stats stats() const override {
    integrate::Stats s = full_->stats();
    s += part_->stats();
    return s;
  }

 private:
  // The whole state (weight-moving phases), or the state before W with W held constant.
  class System final : public integrate::System {
   public:
    System(FullStateEngine& e, bool prefix) : e_(e), prefix_(prefix) {}
    int size() const override { return prefix_ ? e_.net_.layout().W : e_.net_.size(); }
    void rhs(double t, const double* y, double* ydot) override {
      poll_stop(e_.stop_);
      if (prefix_) e_.net_.rhs(y, ydot, e_.drive_at(t), e_.ws_, e_.y_.data() + e_.net_.layout().W);
      else e_.net_.rhs(y, ydot, e_.drive_at(t), e_.ws_);
    }
    void project(double* y) override { e_.project(y); }
    std::string component_name(int i) const override { return e_.component_name(i); }

   private:
    FullStateEngine& e_;
    const bool prefix_;
  };

  void restart() override {
    net_.clamp_bounds(y_.data());
    integ_ = drive_.reward != 0.0 ? full_.get() : part_.get();
    integ_->reset(t_, y_.data());
  }
  void scatter(const double* y) override {
    const int n = integ_ == full_.get() ? net_.size() : net_.layout().W;
    std::copy(y, y + n, y_.begin());
  }
  void wall_flow() override;  // the flow on the integrator's grid over the virtual time [0, wall.duration]

  System full_sys_, prefix_sys_;
  std::unique_ptr<integrate::Integrator> full_, part_;
};

FullStateEngine::FullStateEngine(const model::Network& net, const double* W0, const PoseSource& poses)
    : ContinuousEngine(net, W0, poses), full_sys_(*this, false), prefix_sys_(*this, true) {
  const integrate::Kind& k = integrate::registry().at(p_.integrator);
  const integrate::Options opt = solver_options(p_);
  full_ = k.make(full_sys_, opt);
  part_ = k.make(prefix_sys_, opt);
  integ_ = part_.get();
}

std::unique_ptr<ContinuousEngine> make_full_state_engine(const model::Network& net, const double* W0, const PoseSource& poses) {
  return std::make_unique<FullStateEngine>(net, W0, poses);
}

// Plain Euler: the same flow on Euler's grid over the virtual time [0, duration].
void FullStateEngine::wall_flow() {
  const double t_wall = t_;
  const model::Drive saved = drive_;
  drive_.frozen = true;
  drive_.reward = -1.0;  // (the protocol is in hold: no pose input)
  net_.clamp_bounds(y_.data());
  integ_ = full_.get();
  full_->reset(0.0, y_.data());
  full_->advance(p_.wall_reward_duration, p_.wall_reward_duration);
  std::copy(full_->y(), full_->y() + y_.size(), y_.begin());
  drive_ = saved;
  t_ = t_wall;
}

}  // namespace revreplay::sim
