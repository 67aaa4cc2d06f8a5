#include "sim/continuous_engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <locale>
#include <sstream>

#include "common/errors.hpp"
#include "common/stop.hpp"
#include "integrate/registry.hpp"

namespace revreplay::sim {

namespace {
// Path samples between two polls of the stop flag (a path sampled over a long gap).
constexpr long kStopPollSamples = 4096;
}  // namespace

ContinuousEngine::ContinuousEngine(const model::Network& net, const double* W0, const PoseSource& poses)
    : Engine(net.params()), net_(net), p_(net.params()), np_(net.n_place()), na_(net.n_action()), nsyn_(net.n_syn()),
      poses_(poses), y_(std::size_t(net.size())), tag_(std::size_t(nsyn_), 0.0), x_obs_(np_), v_buf_(na_),
      ws_(net.workspace()), injection_(np_), cell_input_(np_), zeros_(np_), held_y_(na_), last_place_(np_),
      place_buf_(np_), y_buf_(na_), y_obs_(na_), yt_obs_(na_), psi_obs_(np_) {
  net_.initial_state(y_.data(), W0);
  drive_.place_input = zeros_.data();
  drive_.y = held_y_.data();
  drive_.tag = tag_.data();
}

ContinuousEngine::~ContinuousEngine() = default;

integrate::Options solver_options(const model::Params& p) {
  return {p.method, p.precond, p.rtol, p.atol, p.max_step, p.max_steps, p.max_order, p.dt};  // (Options' field order)
}

std::unique_ptr<ContinuousEngine> make_continuous_engine(const model::Network& net, const double* W0, const PoseSource& poses) {
  if (integrate::registry().at(net.params().integrator).scope() == integrate::Scope::active_set)
    return make_active_set_engine(net, W0, poses);
  return make_full_state_engine(net, W0, poses);
}

// ------------------------------------------------------------------------------------------
// Drive and names

model::Drive ContinuousEngine::drive_at(double t) {
  model::Drive d = drive_;
  d.psi_capped = psi_capped();
  if (pose_input()) {
    const body::Pose pose = poses_.pose_at(t);
    net_.place_input(pose.x, pose.y, place_buf_.data());
    d.place_input = place_buf_.data();
    if (p_.exploration_y == model::ExplorationY::heading) {
      net_.heading_code(pose.theta, y_buf_.data());
      d.y = y_buf_.data();
    }
  }
  return d;
}

std::string ContinuousEngine::component_name(int i) const {
  const model::Layout& L = net_.layout();
  auto cell = [](const char* n, int k) { return std::string(n) + "[" + std::to_string(k) + "]"; };
  auto syn = [this](const char* n, int k) {
    return std::string(n) + "[action " + std::to_string(k % na_) + ", place " + std::to_string(k / na_) + "]";
  };
  if (i < L.D) return cell("I", i - L.I);
  if (i < L.F) return cell("D", i - L.D);
  if (i < L.psi) return cell("F", i - L.F);
  if (i < L.psi + np_) return cell("psi", i - L.psi);
  if (L.inh >= 0 && i == L.inh) return "inhibition";
  if (i < L.W) return syn("e", i - L.e);
  return syn("W", i - L.W);
}

// ------------------------------------------------------------------------------------------
// Protocol

void ContinuousEngine::start(double t0) {
  t_ = t0;
  start_clock();
  columns_current();
  proto_.trial_reset();
  apply_drive();
  const body::Pose p = poses_.pose_at(t0);
  net_.place_input(p.x, p.y, last_place_.data());
  restart_path();
  restart();
}

void ContinuousEngine::record_path() {
  for (; double(path_k_) * kPathDt <= t_; ++path_k_) {
    if (path_k_ % kStopPollSamples == 0) poll_stop(stop_);
    const body::Pose q = poses_.pose_at(double(path_k_) * kPathDt);
    proto_.visit(net_.nearest_cell(q.x, q.y));
  }
}

void ContinuousEngine::restart_path() {
  proto_.clear_path();
  path_k_ = long(std::ceil(t_ / kPathDt));
}

// The right-hand side's drive from the protocol's: the tag, the held y and the segment's place
// input are the engine's (the pose's place input and heading code are filled in by drive_at).
void ContinuousEngine::apply_drive() {
  const PhaseDrive& d = proto_.drive();
  drive_ = model::Drive{};
  drive_.place_input = d.input == Input::segment ? segment_input() : zeros_.data();
  drive_.y = held_y_.data();
  drive_.tag = tag_.data();
  drive_.lambda = d.lambda;
  drive_.reward = d.reward;
  drive_.rule = d.rule;
  drive_.frozen = d.frozen;
}

void ContinuousEngine::project(double* y) const {
  const model::Layout& L = net_.layout();
  net_.clamp_bounds(y);
  if (drive_.reward != 0.0 && p_.weight_norm == model::WeightNorm::l2_clip)
    net_.normalise_weights(y + L.W, false);
}

void ContinuousEngine::project_weights_unit() {
  if (p_.weight_norm == model::WeightNorm::l2_clip) net_.normalise_weights(y_.data() + net_.layout().W, false);
}

ContinuousEngine::Stop ContinuousEngine::advance(double target, double horizon) {
  while (!reached(t_, target)) {
    const double t_int = next_internal_time();
    const double goal = std::min(target, t_int);
    if (proto_.phase() == Phase::hold) {
      t_ = goal;  // frozen: time passes, nothing changes
    } else {
      const double stop = std::min(horizon, t_int);
      const integrate::Advance r = integ_->advance(goal, std::max(stop, goal));
      t_ = integ_->t();
      scatter(integ_->y());
      if (pose_input()) record_path();
      if (r == integrate::Advance::root) {
        process_roots();
        continue;
      }
    }
    if (t_int < kInf && reached(t_, t_int)) {
      t_ = t_int;
      process_internal();
      return Stop::internal;
    }
  }
  return Stop::reached;
}

void ContinuousEngine::begin_reward() {
  check_finite("reward onset");  // (synced)
  const model::Layout& L = net_.layout();
  // Tag T = tag sgn(e(t_on)), sgn(0) = 0.
  const double* e = y_.data() + L.e;
  for (int n = 0; n < nsyn_; ++n) tag_[std::size_t(n)] = e[n] > 0 ? p_.tag : (e[n] < 0 ? -p_.tag : 0.0);
  record_path();
  const body::Pose pose = poses_.pose_at(t_);
  net_.place_input(pose.x, pose.y, injection_.data());
  proto_.visit(net_.nearest_cell(pose.x, pose.y));
  last_place_ = injection_;
  // The RL rule's held y: the last exploration action values (heading code or decision sample).
  if (p_.exploration_y == model::ExplorationY::heading) net_.heading_code(pose.theta, held_y_.data());
  project_weights_unit();
  proto_.begin_reward(t_);
  apply_drive();
  restart();
}

// A switch of the protocol's exact clock: a segment edge, the end of the reward period (then
// psi and e reset) or of the running wall. The closed-form columns are brought up to the end of
// a phase under the phase's own drive (drive_ still holds it).
void ContinuousEngine::process_internal() {
  const Protocol::Switch s = proto_.switch_at(t_);
  if (s != Protocol::Switch::segment) sync();
  apply_drive();
  if (s == Protocol::Switch::period_end) reset("reset");
  else restart();
}

const double* ContinuousEngine::segment_input() {
  return segment_place_input(net_, proto_.plan()[proto_.segment()], injection_.data(), cell_input_.data());
}

void ContinuousEngine::begin_wall() {
  check_finite("wall");  // (synced)
  proto_.begin_wall(t_);
  if (proto_.phase() == Phase::wall_running) {
    apply_drive();
    project_weights_unit();
    restart();
    return;
  }
  // Published: W flows with e frozen for wall_duration (the loop is frozen: virtual time), then
  // e and psi reset, and the network holds until the manoeuvre ends.
  if (p_.wall_reward_duration > 0) {
    project_weights_unit();
    wall_flow();
  }
  apply_drive();  // frozen
  reset("wall_reset");
}

void ContinuousEngine::end_hold() {
  if (proto_.phase() != Phase::hold) return;
  columns_current();  // nothing moved while held
  restart_path();  // the manoeuvre's poses were not the network's input
  proto_.end_hold(t_);
  apply_drive();
  restart();
}

void ContinuousEngine::reset(const char* why) {
  sync();
  const model::Layout& L = net_.layout();
  std::fill(y_.begin() + L.psi, y_.begin() + L.psi + np_, p_.psi_ss);
  std::fill(y_.begin() + L.e, y_.begin() + L.e + nsyn_, 0.0);
  columns_current();
  restart_path();
  proto_.reset(t_, why);
  if (proto_.phase() != Phase::hold) restart();
}

void ContinuousEngine::trial_reset() {
  sync();
  const model::Layout& L = net_.layout();
  if (p_.trial_reset == model::TrialReset::all) {
    std::vector<double> W(y_.begin() + L.W, y_.begin() + L.W + nsyn_);
    net_.initial_state(y_.data(), W.data());
    held_y_.fill(0.0);
  }
  proto_.trial_reset();
  apply_drive();
  reset(nullptr);
}

void ContinuousEngine::set_held_y(const double* y) {
  std::copy(y, y + na_, held_y_.begin());
  if (p_.exploration_y == model::ExplorationY::sample && proto_.phase() == Phase::explore) restart();
}

void ContinuousEngine::pose_jumped() {
  if (proto_.phase() != Phase::hold) restart();
}

// ------------------------------------------------------------------------------------------
// Observation

const double* ContinuousEngine::weights() {
  sync();
  return y_.data() + net_.layout().W;
}

const double* ContinuousEngine::eligibility() {
  sync();
  return y_.data() + net_.layout().e;
}

const double* ContinuousEngine::rates() {
  net_.rate(y_.data() + net_.layout().I, x_obs_.data());
  return x_obs_.data();
}

const double* ContinuousEngine::ytilde() {
  // The firing cells are slotted, so their weights in y_ are current.
  net_.rate(y_.data() + net_.layout().I, x_obs_.data());
  net_.collect_active(x_obs_.data(), ws_);
  net_.action_mean(y_.data() + net_.layout().W, x_obs_.data(), ws_, yt_obs_.data());
  return yt_obs_.data();
}

const Observation& ContinuousEngine::observe() {
  sync_place();  // silent cells' D, F, psi (the active set's compact block)
  const model::Layout& L = net_.layout();
  const double* s = y_.data();
  ytilde();
  const double* x = x_obs_.data();
  if (pose_input()) {
    const body::Pose pose = poses_.pose_at(t_);
    net_.place_input(pose.x, pose.y, last_place_.data());
    if (p_.exploration_y == model::ExplorationY::heading) net_.heading_code(pose.theta, y_obs_.data());
    else y_obs_ = held_y_;
  } else if (proto_.phase() == Phase::goal) {
    if (drive_.rule == model::Rule::explore) {
      y_obs_ = held_y_;
    } else {
      const double* yrep = ws_.yrep.data();  // (ws_ is free between right-hand sides)
      net_.action_replay(s + L.W, tag_.data(), x, ws_, ws_.yrep.data());
      for (int i = 0; i < na_; ++i)
        y_obs_[std::size_t(i)] = drive_.rule == model::Rule::replay_absolute ? yt_obs_[std::size_t(i)] + yrep[std::size_t(i)]
                                                                             : yrep[std::size_t(i)];
    }
  }
  obs_.t = t_;
  obs_.I = s + L.I;
  obs_.x = x;
  for (int k = 0; k < np_; ++k) psi_obs_[std::size_t(k)] = std::min(s[L.psi + k], p_.psi_max);
  obs_.psi = psi_obs_.data();
  obs_.D = s + L.D;
  obs_.F = s + L.F;
  obs_.place_input = last_place_.data();
  obs_.ytilde = yt_obs_.data();
  obs_.y = y_obs_.data();
  // Cheap guard at every observation: the place-cell block and y~ (which reads W).
  for (int k = 0; k < L.head; ++k)
    if (!std::isfinite(s[k])) check_finite("observation");
  for (int i = 0; i < na_; ++i)
    if (!std::isfinite(yt_obs_[std::size_t(i)])) check_finite("observation");
  return obs_;
}

void ContinuousEngine::check_finite(const char* where) {
  sync();
  for (std::size_t i = 0; i < y_.size(); ++i) {
    if (!std::isfinite(y_[i])) {
      std::ostringstream os;
      os.imbue(std::locale::classic());  // the "C" locale's numbers, whatever the process's global locale
      os << "non-finite state at t = " << t_ << " s (" << where << "): " << component_name(int(i)) << " = " << y_[i]
         << " [" << integ_->name() << "]";
      throw NumericalError(os.str());
    }
  }
}

}  // namespace revreplay::sim
