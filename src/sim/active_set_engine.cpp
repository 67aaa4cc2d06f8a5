// The active-set engine (sim/engine.hpp): CVODE on the place-cell block and the columns that
// move, the silent columns in closed form (sim/continuous_engine.hpp describes the scheme), the
// psi caps and weight clips as events.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "common/buffer.hpp"
#include "common/cpu_dispatch.hpp"
#include "common/stop.hpp"
#include "integrate/registry.hpp"
#include "model/weight_flow.hpp"
#include "sim/continuous_engine.hpp"

namespace revreplay::sim {

namespace {
// Offset of the bound witnesses: a weight is clipped when it reaches -1e-12, released when its
// push exceeds 1e-12; psi is capped at psi_max + 1e-12 (then set to psi_max).
constexpr double kWitnessOffset = 1e-12;
// Members within this of their threshold cross with the nearest one (within ~1e-9 s).
constexpr double kCrossTogether = 1e-9;
}  // namespace

class ActiveSetEngine final : public ContinuousEngine {
 public:
  ActiveSetEngine(const model::Network& net, const double* W0, const PoseSource& poses);
  void sync() override;
  integrate::Stats stats() const override;

 private:
  class ActiveSystem;
  friend class ActiveSystem;

  void restart() override;
  void scatter(const double* y) override;
  void process_roots() override;  // caps, clips, entries that fired at the last root return; restarts
  void start_clock() override { last_size_t_ = t_; }
  void columns_current() override {
    lazy_t_.fill(t_);
    place_t_.fill(t_);
  }
  void sync_place() override;
  void wall_flow() override;  // e frozen: the great circle of every column, in closed form
  const unsigned char* psi_capped() const override { return capped_.data(); }

  void rhs_active(double t, const double* y, double* ydot);
  void roots(double t, const double* y, double* g);  // psi caps, entries, clips
  void member_witnesses(const double* y, double* g) const;  // per cell / column (3 x N)
  REVREPLAY_HOT double column_witness(const double* y, int slot) const;
  double psi_witness(const double* y, int cell) const;
  std::string active_component_name(int i) const;  // of the active-set layout
  void choose_slots();          // at a restart: which columns CVODE integrates
  void advance_lazy(int j);     // closed-form column j up to t_
  void advance_place_lazy(int j);  // closed-form D, F, psi of silent cell j up to t_ (compact block)
  double psi_of(const double* y, int k, bool& present) const;  // psi of cell k in the integrated state
  void pack(double* out) const; // y_ -> active-set state
  void update_caps();       // which cells sit at psi_max with a positive drive; which weights sit at 0
  double weight_push(int n) const;  // k e_n: the unprojected push on weight n (full layout)

  // psi <= psi_max: each cell's cap is an event (psi reaches psi_max while rising: hold it there;
  // its drive turns negative: release), so no step passes the cap.
  common::Buffer<unsigned char> capped_;
  // w >= 0 (l2_clip, weight-moving phases): a weight reaching 0 under a negative push is held at
  // exactly 0 (an event: the smallest free weight reaches 0), and released by the right-hand
  // side when its push turns positive.
  const bool use_clips_;
  std::vector<unsigned char> clipped_;
  std::vector<double> held_;  // clipped_ as 0.0 / 1.0, for the vectorised clip witness
  void set_clipped(int n, bool v) {
    clipped_[std::size_t(n)] = v;
    held_[std::size_t(n)] = v ? 1.0 : 0.0;
  }
  std::unique_ptr<ActiveSystem> active_sys_;
  std::unique_ptr<integrate::Integrator> active_;
  int n_slots_ = 0;
  common::Buffer<int> slot_cell_;  // slot -> cell, ascending
  common::Buffer<int> slot_of_;    // cell -> slot or -1
  common::Buffer<double> lazy_t_;  // time of an unslotted column's stored e, W
  // Without recurrent input the place-cell block is compact too (model::ColumnMap): silent
  // cells' D, F, psi relax in closed form from place_t_ (their x = 0 fixed point).
  bool place_compact_ = false, compact_ok_ = false;
  common::Buffer<double> place_t_;
  double psi_silent_ = 0;  // psi's fixed point at x = 0
  common::Buffer<unsigned char> enter_;  // entry witnesses that fired
  model::ColumnMap cols_;
  std::vector<double> packed_;
  double I_entry_ = 0, I_drop_ = 0;  // entry and exit thresholds of a column (A)
  bool can_fire_ = true;              // alpha > 0
  integrate::Stats astats_;  // the active-set counters
  double last_size_t_ = 0;
  common::Buffer<double> members_;  // (3 N)
  // Scratch of a restart and of a root return (nothing is allocated in a step).
  common::Buffer<unsigned char> want_, cross_a_, cross_b_;
};

// The place-cell block, then the eligibility of the slotted columns, then (while the weights
// move) their weights. Its length changes at restarts.
class ActiveSetEngine::ActiveSystem final : public integrate::System {
 public:
  explicit ActiveSystem(ActiveSetEngine& e) : e_(e) {}
  int size() const override {
    const model::ColumnMap& c = e_.cols_;
    return c.e + c.n * e_.na_ * (c.W >= 0 ? 2 : 1);
  }
  int capacity() const override { return e_.net_.size(); }
  void rhs(double t, const double* y, double* ydot) override { e_.rhs_active(t, y, ydot); }
  int n_roots() const override { return 4; }
  void roots(double t, const double* y, double* g) override { e_.roots(t, y, g); }
  std::vector<int> root_directions() const override { return std::vector<int>(4, -1); }
  void jacobian_diagonal(double t, const double* y, double* diag) override {
    e_.net_.jacobian_diagonal(y, e_.drive_at(t), e_.ws_, e_.cols_, diag);
  }
  std::string component_name(int i) const override { return e_.active_component_name(i); }

 private:
  ActiveSetEngine& e_;
};

ActiveSetEngine::ActiveSetEngine(const model::Network& net, const double* W0, const PoseSource& poses)
    : ContinuousEngine(net, W0, poses), capped_(np_), use_clips_(p_.weight_norm == model::WeightNorm::l2_clip),
      slot_cell_(np_), slot_of_(np_, -1), lazy_t_(np_), place_t_(np_), enter_(np_), members_(3 * np_), want_(np_),
      cross_a_(np_), cross_b_(np_) {
  clipped_.assign(std::size_t(nsyn_), 0);
  held_.assign(std::size_t(nsyn_), 0.0);
  cols_.n = 0;
  cols_.cell = slot_cell_.data();
  cols_.slot = slot_of_.data();
  cols_.e = net_.layout().head;
  cols_.W = -1;
  cols_.W_const = y_.data() + net_.layout().W;
  // A column is slotted before its cell can fire: when I_j reaches epsilon - margin.
  const double margin = std::max(1e-3, 0.05 * std::fabs(p_.epsilon));
  I_entry_ = p_.epsilon - margin;
  I_drop_ = p_.epsilon - 2.0 * margin;
  can_fire_ = p_.alpha > 0.0;
  psi_silent_ = p_.psi_ss + p_.tau_psi * (p_.psi_max - 1.0) * model::Network::logistic(p_.psi_beta * (0.0 - p_.psi_x_half));
  compact_ok_ = psi_silent_ < p_.psi_max;  // a silent cell never reaches the cap
  packed_.assign(net.size(), 0.0);
  active_sys_ = std::make_unique<ActiveSystem>(*this);
  active_ = integrate::registry().at(p_.integrator).make(*active_sys_, solver_options(p_));
  integ_ = active_.get();
}

std::unique_ptr<ContinuousEngine> make_active_set_engine(const model::Network& net, const double* W0, const PoseSource& poses) {
  return std::make_unique<ActiveSetEngine>(net, W0, poses);
}

void ActiveSetEngine::rhs_active(double t, const double* y, double* ydot) {
  poll_stop(stop_);
  model::Drive d = drive_at(t);
  if (use_clips_) d.w_clipped = clipped_.data();
  net_.rhs(y, ydot, d, ws_, cols_);
}

// Four witnesses, each the minimum over its members (continuous, so CVODE's root finding
// applies; process_roots() identifies the members that crossed):
//   0 psi cap:     min over the cells below the cap of psi_max + off - psi_k
//   1 psi release: min over the cells held at the cap of drive(psi_max, x_k) + off
//   2 entry:       min over unslotted cells of I_entry - I_j
//   3 clip:        min over the slotted columns' free weights (moving phases) of w + off. A held
//                  weight is released by the right-hand side itself when its push turns
//                  positive: dw/dt is continuous there (the push crosses 0), so no event is needed.
// The offsets keep a witness from starting a segment at exactly 0 (CVODE treats such a root as
// inactive and would miss its later crossing).
void ActiveSetEngine::member_witnesses(const double* y, double* g) const {
  const model::Layout& L = net_.layout();
  for (int k = 0; k < np_; ++k) g[k] = psi_witness(y, k);
  double* ge = g + np_;
  for (int j = 0; j < np_; ++j)
    ge[j] = (slot_of_[std::size_t(j)] >= 0 || !can_fire_) ? kInf : I_entry_ - y[L.I + j];
  double* gw = g + 2 * np_;
  std::fill(gw, gw + np_, kInf);
  if (!use_clips_ || cols_.W < 0) return;
  for (int s = 0; s < n_slots_; ++s) gw[slot_cell_[std::size_t(s)]] = column_witness(y, s);
}

double ActiveSetEngine::psi_of(const double* y, int k, bool& present) const {
  present = true;
  if (cols_.D < 0) return y[net_.layout().psi + k];
  const int s = slot_of_[std::size_t(k)];
  present = s >= 0;
  return present ? y[cols_.psi + s] : 0.0;
}

double ActiveSetEngine::psi_witness(const double* y, int k) const {
  const model::Layout& L = net_.layout();
  bool present = false;
  const double psi = psi_of(y, k, present);
  if (!present) return kInf;  // a silent cell in the compact block: it cannot reach the cap
  if (!capped_[std::size_t(k)]) return p_.psi_max + kWitnessOffset - psi;
  const double x = std::clamp(p_.alpha * (y[L.I + k] - p_.epsilon), 0.0, p_.rate_max);
  return net_.psi_drive(p_.psi_max, x) + kWitnessOffset;
}

double ActiveSetEngine::column_witness(const double* y, int s) const {
  const int j = slot_cell_[std::size_t(s)];
  const double* w = y + cols_.W + std::size_t(s) * na_;
  const double* e = y + cols_.e + std::size_t(s) * na_;
  const double* held = held_.data() + std::size_t(j) * na_;
  const double k = p_.eta / (p_.sigma * p_.sigma) * drive_.reward;
  double m = 1e300;
#pragma omp simd reduction(min : m)
  for (int i = 0; i < na_; ++i) m = std::min(m, (held[i] != 0.0 && k * e[i] <= 0.0) ? 1e300 : w[i]);
  return m + kWitnessOffset;
}

void ActiveSetEngine::roots(double, const double* y, double* g) {
  const model::Layout& L = net_.layout();
  double cap = 1.0, release = 1.0;
  if (cols_.D < 0) {
    for (int k = 0; k < np_; ++k) {
      if (capped_[std::size_t(k)]) release = std::min(release, psi_witness(y, k));
      else cap = std::min(cap, p_.psi_max + kWitnessOffset - y[L.psi + k]);
    }
  } else {
    for (int s = 0; s < n_slots_; ++s) {
      const int k = slot_cell_[std::size_t(s)];
      if (capped_[std::size_t(k)]) release = std::min(release, psi_witness(y, k));
      else cap = std::min(cap, p_.psi_max + kWitnessOffset - y[cols_.psi + s]);
    }
  }
  double entry = 1.0;
  if (can_fire_)
    for (int j = 0; j < np_; ++j)
      if (slot_of_[std::size_t(j)] < 0) entry = std::min(entry, I_entry_ - y[L.I + j]);
  double clip = 1.0;
  if (use_clips_ && cols_.W >= 0)
    for (int s = 0; s < n_slots_; ++s) clip = std::min(clip, column_witness(y, s));
  g[0] = cap;
  g[1] = release;
  g[2] = entry;
  g[3] = clip;
}

std::string ActiveSetEngine::active_component_name(int i) const {
  const model::Layout& L = net_.layout();
  if (cols_.D >= 0 && i < cols_.e) {
    if (i < np_) return component_name(L.I + i);
    if (i == cols_.inh) return "inhibition";
    const int b = i < cols_.F ? 0 : (i < cols_.psi ? 1 : 2);
    const int s = i - (b == 0 ? cols_.D : (b == 1 ? cols_.F : cols_.psi));
    return component_name((b == 0 ? L.D : (b == 1 ? L.F : L.psi)) + slot_cell_[std::size_t(s)]);
  }
  if (i < cols_.e) return component_name(i);
  const bool w = cols_.W >= 0 && i >= cols_.W;
  const int k = i - (w ? cols_.W : cols_.e);
  const int cell = slot_cell_[std::size_t(k / na_)];
  return component_name((w ? L.W : L.e) + cell * na_ + k % na_);
}

// ------------------------------------------------------------------------------------------
// Restarts and the active set

double ActiveSetEngine::weight_push(int n) const {
  return p_.eta / (p_.sigma * p_.sigma) * drive_.reward * y_[std::size_t(net_.layout().e + n)];
}

void ActiveSetEngine::update_caps() {
  const model::Layout& L = net_.layout();
  net_.rate(y_.data() + L.I, x_obs_.data());
  for (int k = 0; k < np_; ++k) {  // at the cap with a rising drive: held there
    capped_[std::size_t(k)] = y_[L.psi + k] >= p_.psi_max && net_.psi_drive(p_.psi_max, x_obs_[k]) > 0;
    if (capped_[std::size_t(k)]) y_[L.psi + k] = p_.psi_max;
  }
  if (!use_clips_) return;
  const bool mv = moving();
  for (int s = 0; s < n_slots_; ++s) {
    const int j = slot_cell_[std::size_t(s)];
    for (int i = 0; i < na_; ++i) {
      const int n = j * na_ + i;
      double& w = y_[std::size_t(L.W + n)];
      if (w < 0.0) w = 0.0;
      // A weight at 0 is held unless pushed up (a zero push holds it: nothing moves it then).
      set_clipped(n, mv && w <= 0.0 && weight_push(n) <= 0.0);
    }
  }
}

void ActiveSetEngine::advance_lazy(int j) {
  const double dt = t_ - lazy_t_[std::size_t(j)];
  lazy_t_[std::size_t(j)] = t_;
  if (!(dt > 0.0) || proto_.phase() == Phase::hold) return;  // held: the network is frozen
  const model::Layout& L = net_.layout();
  double* e = y_.data() + L.e + std::size_t(j) * na_;
  bool any = false;
  for (int i = 0; i < na_; ++i) any = any || e[i] != 0.0;
  if (!any) return;
  if (moving()) {
    // The push keeps its direction and decays: its time integral over dt is tau_e (1 - e^{-dt/tau_e}).
    const double A = -p_.tau_e * std::expm1(-dt / p_.tau_e);
    const double k = p_.eta / (p_.sigma * p_.sigma) * drive_.reward;
    for (int i = 0; i < na_; ++i) v_buf_[std::size_t(i)] = k * e[i];
    double* w = y_.data() + L.W + std::size_t(j) * na_;
    if (p_.weight_norm == model::WeightNorm::l2_clip) astats_.closed_form_clips += model::flow_column_l2(na_, w, v_buf_.data(), A);
    else model::flow_column_l1(na_, w, v_buf_.data(), A);
  }
  const double decay = std::exp(-dt / p_.tau_e);
  for (int i = 0; i < na_; ++i) e[i] *= decay;
}

void ActiveSetEngine::sync() {
  for (int j = 0; j < np_; ++j)
    if (slot_of_[std::size_t(j)] < 0) advance_lazy(j);
  sync_place();
}

void ActiveSetEngine::advance_place_lazy(int j) {
  const double dt = t_ - place_t_[std::size_t(j)];
  place_t_[std::size_t(j)] = t_;
  if (!(dt > 0.0) || proto_.phase() == Phase::hold) return;
  const model::Layout& L = net_.layout();
  // x = 0: dD/dt = (1 - D)/tau_D, dF/dt = (U - F)/tau_F, dpsi/dt = (psi_silent - psi)/tau_psi.
  double& D = y_[std::size_t(L.D + j)];
  double& F = y_[std::size_t(L.F + j)];
  double& psi = y_[std::size_t(L.psi + j)];
  D = 1.0 - (1.0 - D) * std::exp(-dt / p_.tau_D);
  F = p_.U + (F - p_.U) * std::exp(-dt / p_.tau_F);
  psi = psi_silent_ + (psi - psi_silent_) * std::exp(-dt / p_.tau_psi);
}

void ActiveSetEngine::sync_place() {
  if (!place_compact_) {
    place_t_.fill(t_);
    return;
  }
  for (int j = 0; j < np_; ++j)
    if (slot_of_[std::size_t(j)] < 0) advance_place_lazy(j);
  place_t_.fill(t_);  // the slotted cells' values (from the integrator) are current too
}

void ActiveSetEngine::choose_slots() {
  const model::Layout& L = net_.layout();
  common::Buffer<unsigned char>& want = want_;
  want.fill(0);
  if (can_fire_) {
    // Where each current is heading: T_j = P_j + lambda psi_j syn_j - inh (I relaxes towards it).
    const model::Drive d = drive_at(t_);
    const double* I = y_.data() + L.I;
    net_.rate(I, x_obs_.data());
    const double inh = L.inh >= 0 ? y_[std::size_t(L.inh)] : 0.0;
    for (int j = 0; j < np_; ++j) {
      double syn = 0;
      if (d.lambda != 0.0)
        for (int m = 0; m < net_.n_neighbours(j); ++m) {
          const int k = net_.neighbour(j, m);
          syn += net_.neighbour_weight(j, m) * x_obs_[k] * y_[L.D + k] * y_[L.F + k];
        }
      const double T = d.place_input[j] + d.lambda * std::min(y_[L.psi + j], p_.psi_max) * syn - inh;
      const bool slotted = slot_of_[std::size_t(j)] >= 0;
      const bool must = enter_[std::size_t(j)] || x_obs_[j] > 0.0 ||
                        I[j] >= I_entry_ - 1e-12 * (1.0 + std::fabs(I_entry_));
      want[std::size_t(j)] = must || (slotted ? (I[j] >= I_drop_ || T >= I_drop_) : T >= I_entry_);
    }
  }
  n_slots_ = 0;
  for (int j = 0; j < np_; ++j) {
    const bool slotted = slot_of_[std::size_t(j)] >= 0;
    if (want[std::size_t(j)] && !slotted) advance_lazy(j);       // bring it up to date
    if (!want[std::size_t(j)] && slotted) lazy_t_[std::size_t(j)] = t_;  // current as of now
    slot_of_[std::size_t(j)] = want[std::size_t(j)] ? n_slots_ : -1;
    if (want[std::size_t(j)]) slot_cell_[std::size_t(n_slots_++)] = j;
  }
  enter_.fill(0);
  cols_.n = n_slots_;
  place_compact_ = compact_ok_ && drive_.lambda == 0.0;
  if (place_compact_) {
    const int base = np_ + (L.inh >= 0 ? 1 : 0);
    cols_.inh = L.inh >= 0 ? np_ : -1;
    cols_.D = base;
    cols_.F = base + n_slots_;
    cols_.psi = base + 2 * n_slots_;
    cols_.e = base + 3 * n_slots_;
  } else {
    cols_.inh = cols_.D = cols_.F = cols_.psi = -1;
    cols_.e = L.head;
  }
  cols_.W = moving() ? cols_.e + n_slots_ * na_ : -1;
}

void ActiveSetEngine::pack(double* out) const {
  const model::Layout& L = net_.layout();
  if (cols_.D >= 0) {
    std::copy(y_.begin() + L.I, y_.begin() + L.I + np_, out);
    if (cols_.inh >= 0) out[cols_.inh] = y_[std::size_t(L.inh)];
    for (int s = 0; s < n_slots_; ++s) {
      const int j = slot_cell_[std::size_t(s)];
      out[cols_.D + s] = y_[std::size_t(L.D + j)];
      out[cols_.F + s] = y_[std::size_t(L.F + j)];
      out[cols_.psi + s] = y_[std::size_t(L.psi + j)];
    }
  } else {
    std::copy(y_.begin(), y_.begin() + L.head, out);
  }
  for (int s = 0; s < n_slots_; ++s) {
    const std::size_t j = std::size_t(slot_cell_[std::size_t(s)]);
    std::copy_n(y_.begin() + L.e + std::ptrdiff_t(j * na_), na_, out + cols_.e + s * na_);
    if (cols_.W >= 0)
      std::copy_n(y_.begin() + L.W + std::ptrdiff_t(j * na_), na_, out + cols_.W + s * na_);
  }
}

void ActiveSetEngine::scatter(const double* y) {
  const model::Layout& L = net_.layout();
  if (cols_.D >= 0) {
    std::copy(y, y + np_, y_.begin() + L.I);
    if (cols_.inh >= 0) y_[std::size_t(L.inh)] = y[cols_.inh];
    for (int s = 0; s < n_slots_; ++s) {
      const int j = slot_cell_[std::size_t(s)];
      y_[std::size_t(L.D + j)] = y[cols_.D + s];
      y_[std::size_t(L.F + j)] = y[cols_.F + s];
      y_[std::size_t(L.psi + j)] = y[cols_.psi + s];
    }
  } else {
    std::copy(y, y + L.head, y_.begin());
  }
  for (int s = 0; s < n_slots_; ++s) {
    const std::size_t j = std::size_t(slot_cell_[std::size_t(s)]);
    std::copy_n(y + cols_.e + s * na_, na_, y_.begin() + L.e + std::ptrdiff_t(j * na_));
    if (cols_.W >= 0)
      std::copy_n(y + cols_.W + s * na_, na_, y_.begin() + L.W + std::ptrdiff_t(j * na_));
  }
}

void ActiveSetEngine::restart() {
  astats_.state_seconds += (t_ - last_size_t_) * double(active_sys_->size());
  astats_.seconds += t_ - last_size_t_;
  last_size_t_ = t_;
  sync_place();
  net_.clamp_bounds(y_.data());
  choose_slots();
  update_caps();
  pack(packed_.data());
  active_->reset(t_, packed_.data());
}

void ActiveSetEngine::process_roots() {
  const std::vector<int>& found = integ_->roots_found();
  const model::Layout& L = net_.layout();
  member_witnesses(integ_->y(), members_.data());  // on the integrated layout at the root
  const double* m = members_.data();
  // The members that crossed: the one nearest (or past) its threshold, and any within 1e-9 of it
  // (they would cross within ~1e-9 s).
  auto crossed = [&](int block, common::Buffer<unsigned char>& out, auto&& member_of) -> const common::Buffer<unsigned char>& {
    int best = -1;
    for (int k = 0; k < np_; ++k)
      if (member_of(k) && (best < 0 || m[block * np_ + k] < m[block * np_ + best])) best = k;
    for (int k = 0; k < np_; ++k)
      out[std::size_t(k)] = member_of(k) && (k == best || m[block * np_ + k] <= kCrossTogether);
    return out;
  };
  if (found[0] || found[1]) {
    const auto& caps = crossed(0, cross_a_, [&](int k) { return found[0] && !capped_[std::size_t(k)]; });
    const auto& rels = crossed(0, cross_b_, [&](int k) { return found[1] && capped_[std::size_t(k)]; });
    for (int k = 0; k < np_; ++k) {
      if (caps[std::size_t(k)]) {
        capped_[std::size_t(k)] = 1;
        y_[L.psi + k] = p_.psi_max;
        ++astats_.psi_events;
      } else if (rels[std::size_t(k)]) {
        capped_[std::size_t(k)] = 0;
        ++astats_.psi_events;
      }
    }
  }
  if (found[2]) {
    const auto& in = crossed(1, cross_a_, [&](int j) { return slot_of_[std::size_t(j)] < 0; });
    for (int j = 0; j < np_; ++j)
      if (in[std::size_t(j)]) {
        enter_[std::size_t(j)] = 1;
        ++astats_.entries;
      }
  }
  if (found[3] && use_clips_ && moving()) {
    const auto& cols = crossed(2, cross_a_, [&](int j) { return slot_of_[std::size_t(j)] >= 0; });
    for (int j = 0; j < np_; ++j) {
      if (!cols[std::size_t(j)]) continue;
      for (int i = 0; i < na_; ++i) {  // free weights at 0 under a downward push are held
        const int n = j * na_ + i;
        if (y_[std::size_t(L.W + n)] <= 1e-9 && weight_push(n) < 0.0 && !clipped_[std::size_t(n)]) {
          ++astats_.clip_events;
          set_clipped(n, true);
          y_[std::size_t(L.W + n)] = 0.0;
        }
      }
    }
  }
  restart();
}

integrate::Stats ActiveSetEngine::stats() const {
  integrate::Stats s = active_->stats();
  s.entries = astats_.entries;
  s.psi_events = astats_.psi_events;
  s.clip_events = astats_.clip_events;
  s.closed_form_clips = astats_.closed_form_clips;
  s.state_seconds = astats_.state_seconds + (t_ - last_size_t_) * double(active_sys_->size());
  s.seconds = astats_.seconds + (t_ - last_size_t_);
  return s;
}

// e frozen: every column's push is constant, so each follows its great circle for A = duration.
void ActiveSetEngine::wall_flow() {
  const model::Layout& L = net_.layout();
  const double k = -p_.eta / (p_.sigma * p_.sigma);  // R = -1
  for (int j = 0; j < np_; ++j) {
    const double* e = y_.data() + L.e + std::size_t(j) * na_;
    double* w = y_.data() + L.W + std::size_t(j) * na_;
    for (int i = 0; i < na_; ++i) v_buf_[std::size_t(i)] = k * e[i];
    if (p_.weight_norm == model::WeightNorm::l2_clip)
      astats_.closed_form_clips += model::flow_column_l2(na_, w, v_buf_.data(), p_.wall_reward_duration);
    else
      model::flow_column_l1(na_, w, v_buf_.data(), p_.wall_reward_duration);
  }
}

}  // namespace revreplay::sim
