#include "sim/network_engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/errors.hpp"
#include "model/weight_flow.hpp"

namespace revreplay::sim {

using model::kAction;
using model::kPlace;
using model::kSyn;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Offset of the bound witnesses: a weight is clipped when it reaches -1e-12, released when its
// push exceeds 1e-12; psi is capped at psi_max + 1e-12 (then set to psi_max).
constexpr double kWitnessOffset = 1e-12;
}  // namespace

// ---- the three systems the integrators see

// Euler, weight-moving phases: the full state.
class NetworkEngine::FullSystem final : public integrate::System {
 public:
  explicit FullSystem(NetworkEngine& e) : e_(e) {}
  int size() const override { return e_.net_.size(); }
  void rhs(double t, const double* y, double* ydot) override { e_.rhs_full(t, y, ydot); }
  std::string component_name(int i) const override { return e_.component_name(i); }

 private:
  NetworkEngine& e_;
};

// Euler, other phases: the state before W, with W held constant.
class NetworkEngine::PrefixSystem final : public integrate::System {
 public:
  explicit PrefixSystem(NetworkEngine& e) : e_(e) {}
  int size() const override { return e_.net_.layout().W; }
  void rhs(double t, const double* y, double* ydot) override { e_.rhs_prefix(t, y, ydot); }
  std::string component_name(int i) const override { return e_.component_name(i); }

 private:
  NetworkEngine& e_;
};

// CVODE: the place-cell block, then the eligibility of the slotted columns, then (while the
// weights move) their weights. Its length changes at restarts.
class NetworkEngine::ActiveSystem final : public integrate::System {
 public:
  explicit ActiveSystem(NetworkEngine& e) : e_(e) {}
  int size() const override {
    const model::ColumnMap& c = e_.cols_;
    return c.e + c.n * kAction * (c.W >= 0 ? 2 : 1);
  }
  int capacity() const override { return e_.net_.size(); }
  void rhs(double t, const double* y, double* ydot) override { e_.rhs_active(t, y, ydot); }
  int n_roots() const override { return e_.n_roots(); }
  void roots(double t, const double* y, double* g) override { e_.roots(t, y, g); }
  std::vector<int> root_directions() const override { return std::vector<int>(std::size_t(e_.n_roots()), -1); }
  void jacobian_diagonal(double t, const double* y, double* diag) override {
    e_.net_.jacobian_diagonal(y, e_.drive_at(t), e_.ws_, e_.cols_, diag);
  }
  std::string component_name(int i) const override { return e_.active_component_name(i); }

 private:
  NetworkEngine& e_;
};

NetworkEngine::NetworkEngine(const model::Network& net, const double* W0, const PoseSource& poses)
    : net_(net), p_(net.params()), poses_(poses), cvode_(p_.integrator == model::Integrator::cvode),
      y_(net.size()), proto_(p_), tag_(kSyn, 0.0) {
  use_caps_ = cvode_;
  use_clips_ = cvode_ && p_.weight_norm == model::WeightNorm::l2_clip;
  clipped_.assign(kSyn, 0);
  diag_scratch_.assign(net.size(), 0.0);
  const integrate::Options opt = integrate::options_from(p_);
  net_.initial_state(y_.data(), W0);
  slot_of_.fill(-1);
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
  compact_ok_ = cvode_ && psi_silent_ < p_.psi_max;  // a silent cell never reaches the cap
  if (cvode_) {
    packed_.assign(net.size(), 0.0);
    active_sys_ = std::make_unique<ActiveSystem>(*this);
    active_ = integrate::make_cvode(*active_sys_, opt);
    integ_ = active_.get();
  } else {
    full_sys_ = std::make_unique<FullSystem>(*this);
    prefix_sys_ = std::make_unique<PrefixSystem>(*this);
    full_ = integrate::make_euler(*full_sys_, opt, &NetworkEngine::project_tramp, this);
    part_ = integrate::make_euler(*prefix_sys_, opt, &NetworkEngine::project_tramp, this);
    integ_ = part_.get();
  }
  drive_.place_input = zeros_.data();
  drive_.y = held_y_.data();
  drive_.tag = tag_.data();
}

NetworkEngine::~NetworkEngine() = default;

// ------------------------------------------------------------------------------------------
// Right-hand sides and witnesses

model::Drive NetworkEngine::drive_at(double t) {
  model::Drive d = drive_;
  if (use_caps_) d.psi_capped = capped_.data();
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

void NetworkEngine::rhs_full(double t, const double* y, double* ydot) { net_.rhs(y, ydot, drive_at(t), ws_); }

void NetworkEngine::rhs_prefix(double t, const double* y, double* ydot) {
  net_.rhs(y, ydot, drive_at(t), ws_, y_.data() + net_.layout().W);
}

void NetworkEngine::rhs_active(double t, const double* y, double* ydot) {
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
void NetworkEngine::member_witnesses(const double* y, double* g) const {
  const model::Layout& L = net_.layout();
  for (int k = 0; k < kPlace; ++k) g[k] = psi_witness(y, k);
  double* ge = g + kPlace;
  for (int j = 0; j < kPlace; ++j)
    ge[j] = (slot_of_[std::size_t(j)] >= 0 || !can_fire_) ? kInf : I_entry_ - y[L.I + j];
  double* gw = g + 2 * kPlace;
  std::fill(gw, gw + kPlace, kInf);
  if (!use_clips_ || cols_.W < 0) return;
  for (int s = 0; s < n_slots_; ++s) gw[slot_cell_[std::size_t(s)]] = column_witness(y, s);
}

double NetworkEngine::psi_of(const double* y, int k, bool& present) const {
  present = true;
  if (cols_.D < 0) return y[net_.layout().psi + k];
  const int s = slot_of_[std::size_t(k)];
  present = s >= 0;
  return present ? y[cols_.psi + s] : 0.0;
}

double NetworkEngine::psi_witness(const double* y, int k) const {
  const model::Layout& L = net_.layout();
  bool present = false;
  const double psi = psi_of(y, k, present);
  if (!present) return kInf;  // a silent cell in the compact block: it cannot reach the cap
  if (!capped_[std::size_t(k)]) return p_.psi_max + kWitnessOffset - psi;
  const double x = std::clamp(p_.alpha * (y[L.I + k] - p_.epsilon), 0.0, p_.rate_max);
  return net_.psi_drive(p_.psi_max, x) + kWitnessOffset;
}

double NetworkEngine::column_witness(const double* y, int s) const {
  const int j = slot_cell_[std::size_t(s)];
  const double* w = y + cols_.W + std::size_t(s) * kAction;
  const double* e = y + cols_.e + std::size_t(s) * kAction;
  const unsigned char* held = clipped_.data() + std::size_t(j) * kAction;
  const double k = p_.eta / (p_.sigma * p_.sigma) * drive_.reward;
  double m = 1e300;
#pragma omp simd reduction(min : m)
  for (int i = 0; i < kAction; ++i) m = std::min(m, (held[i] && k * e[i] <= 0.0) ? 1e300 : w[i]);
  return m + kWitnessOffset;
}

void NetworkEngine::roots(double, const double* y, double* g) {
  const model::Layout& L = net_.layout();
  double cap = 1.0, release = 1.0;
  if (cols_.D < 0) {
    for (int k = 0; k < kPlace; ++k) {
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
    for (int j = 0; j < kPlace; ++j)
      if (slot_of_[std::size_t(j)] < 0) entry = std::min(entry, I_entry_ - y[L.I + j]);
  double clip = 1.0;
  if (use_clips_ && cols_.W >= 0)
    for (int s = 0; s < n_slots_; ++s) clip = std::min(clip, column_witness(y, s));
  g[0] = cap;
  g[1] = release;
  g[2] = entry;
  g[3] = clip;
}

std::string NetworkEngine::component_name(int i) const {
  const model::Layout& L = net_.layout();
  auto cell = [](const char* n, int k) { return std::string(n) + "[" + std::to_string(k) + "]"; };
  auto syn = [](const char* n, int k) {
    return std::string(n) + "[action " + std::to_string(k % kAction) + ", place " + std::to_string(k / kAction) + "]";
  };
  if (i < L.D) return cell("I", i - L.I);
  if (i < L.F) return cell("D", i - L.D);
  if (i < L.psi) return cell("F", i - L.F);
  if (i < L.psi + kPlace) return cell("psi", i - L.psi);
  if (L.inh >= 0 && i == L.inh) return "inhibition";
  if (i < L.W) return syn("e", i - L.e);
  return syn("W", i - L.W);
}

std::string NetworkEngine::active_component_name(int i) const {
  const model::Layout& L = net_.layout();
  if (cols_.D >= 0 && i < cols_.e) {
    if (i < kPlace) return component_name(L.I + i);
    if (i == cols_.inh) return "inhibition";
    const int b = i < cols_.F ? 0 : (i < cols_.psi ? 1 : 2);
    const int s = i - (b == 0 ? cols_.D : (b == 1 ? cols_.F : cols_.psi));
    return component_name((b == 0 ? L.D : (b == 1 ? L.F : L.psi)) + slot_cell_[std::size_t(s)]);
  }
  if (i < cols_.e) return component_name(i);
  const bool w = cols_.W >= 0 && i >= cols_.W;
  const int k = i - (w ? cols_.W : cols_.e);
  const int cell = slot_cell_[std::size_t(k / kAction)];
  return component_name((w ? L.W : L.e) + cell * kAction + k % kAction);
}

// ------------------------------------------------------------------------------------------
// Restarts and the active set

double NetworkEngine::weight_push(int n) const {
  return p_.eta / (p_.sigma * p_.sigma) * drive_.reward * y_[std::size_t(net_.layout().e + n)];
}

void NetworkEngine::update_caps() {
  if (!use_caps_) return;
  const model::Layout& L = net_.layout();
  net_.rate(y_.data() + L.I, x_obs_.data());
  for (int k = 0; k < kPlace; ++k) {  // at the cap with a rising drive: held there
    capped_[std::size_t(k)] = y_[L.psi + k] >= p_.psi_max && net_.psi_drive(p_.psi_max, x_obs_[k]) > 0;
    if (capped_[std::size_t(k)]) y_[L.psi + k] = p_.psi_max;
  }
  if (!use_clips_) return;
  const bool mv = moving();
  for (int s = 0; s < n_slots_; ++s) {
    const int j = slot_cell_[std::size_t(s)];
    for (int i = 0; i < kAction; ++i) {
      const int n = j * kAction + i;
      double& w = y_[std::size_t(L.W + n)];
      if (w < 0.0) w = 0.0;
      // A weight at 0 is held unless pushed up (a zero push holds it: nothing moves it then).
      clipped_[std::size_t(n)] = mv && w <= 0.0 && weight_push(n) <= 0.0;
    }
  }
}

void NetworkEngine::advance_lazy(int j) {
  const double dt = t_ - lazy_t_[std::size_t(j)];
  lazy_t_[std::size_t(j)] = t_;
  if (!(dt > 0.0) || proto_.phase() == Phase::hold) return;  // held: the network is frozen
  const model::Layout& L = net_.layout();
  double* e = y_.data() + L.e + std::size_t(j) * kAction;
  bool any = false;
  for (int i = 0; i < kAction; ++i) any = any || e[i] != 0.0;
  if (!any) return;
  if (moving()) {
    // The push keeps its direction and decays: its time integral over dt is tau_e (1 - e^{-dt/tau_e}).
    const double A = -p_.tau_e * std::expm1(-dt / p_.tau_e);
    const double k = p_.eta / (p_.sigma * p_.sigma) * drive_.reward;
    for (int i = 0; i < kAction; ++i) v_buf_[std::size_t(i)] = k * e[i];
    double* w = y_.data() + L.W + std::size_t(j) * kAction;
    if (p_.weight_norm == model::WeightNorm::l2_clip) astats_.closed_form_clips += model::flow_column_l2(w, v_buf_.data(), A);
    else model::flow_column_l1(w, v_buf_.data(), A);
  }
  const double decay = std::exp(-dt / p_.tau_e);
  for (int i = 0; i < kAction; ++i) e[i] *= decay;
}

void NetworkEngine::sync() {
  if (!cvode_) return;
  for (int j = 0; j < kPlace; ++j)
    if (slot_of_[std::size_t(j)] < 0) advance_lazy(j);
  sync_place();
}

void NetworkEngine::advance_place_lazy(int j) {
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

void NetworkEngine::sync_place() {
  if (!place_compact_) {
    place_t_.fill(t_);
    return;
  }
  for (int j = 0; j < kPlace; ++j)
    if (slot_of_[std::size_t(j)] < 0) advance_place_lazy(j);
  place_t_.fill(t_);  // the slotted cells' values (from the integrator) are current too
}

void NetworkEngine::choose_slots() {
  const model::Layout& L = net_.layout();
  std::array<unsigned char, kPlace> want{};
  if (can_fire_) {
    // Where each current is heading: T_j = P_j + lambda psi_j syn_j - inh (I relaxes towards it).
    const model::Drive d = drive_at(t_);
    const double* I = y_.data() + L.I;
    net_.rate(I, x_obs_.data());
    const double inh = L.inh >= 0 ? y_[std::size_t(L.inh)] : 0.0;
    for (int j = 0; j < kPlace; ++j) {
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
  for (int j = 0; j < kPlace; ++j) {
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
    const int base = kPlace + (L.inh >= 0 ? 1 : 0);
    cols_.inh = L.inh >= 0 ? kPlace : -1;
    cols_.D = base;
    cols_.F = base + n_slots_;
    cols_.psi = base + 2 * n_slots_;
    cols_.e = base + 3 * n_slots_;
  } else {
    cols_.inh = cols_.D = cols_.F = cols_.psi = -1;
    cols_.e = L.head;
  }
  cols_.W = moving() ? cols_.e + n_slots_ * kAction : -1;
}

void NetworkEngine::pack(double* out) const {
  const model::Layout& L = net_.layout();
  if (cols_.D >= 0) {
    std::copy(y_.begin() + L.I, y_.begin() + L.I + kPlace, out);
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
    std::copy_n(y_.begin() + L.e + std::ptrdiff_t(j * kAction), kAction, out + cols_.e + s * kAction);
    if (cols_.W >= 0)
      std::copy_n(y_.begin() + L.W + std::ptrdiff_t(j * kAction), kAction, out + cols_.W + s * kAction);
  }
}

void NetworkEngine::scatter(const double* y) {
  const model::Layout& L = net_.layout();
  if (!cvode_) {
    const int n = integ_ == full_.get() ? net_.size() : L.W;
    std::copy(y, y + n, y_.begin());
    return;
  }
  if (cols_.D >= 0) {
    std::copy(y, y + kPlace, y_.begin() + L.I);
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
    std::copy_n(y + cols_.e + s * kAction, kAction, y_.begin() + L.e + std::ptrdiff_t(j * kAction));
    if (cols_.W >= 0)
      std::copy_n(y + cols_.W + s * kAction, kAction, y_.begin() + L.W + std::ptrdiff_t(j * kAction));
  }
}

void NetworkEngine::restart() {
  if (cvode_) {
    astats_.state_seconds += (t_ - last_size_t_) * double(active_sys_->size());
    astats_.seconds += t_ - last_size_t_;
    last_size_t_ = t_;
  }
  if (cvode_) sync_place();
  net_.clamp_bounds(y_.data());
  if (cvode_) choose_slots();
  update_caps();
    if (cvode_) {
    pack(packed_.data());
    active_->reset(t_, packed_.data());
    return;
  }
  integ_ = drive_.reward != 0.0 ? full_.get() : part_.get();
  integ_->reset(t_, y_.data());
}

bool NetworkEngine::process_roots() {
  const std::vector<int>& found = integ_->roots_found();
  const model::Layout& L = net_.layout();
  member_witnesses(integ_->y(), members_.data());  // on the integrated layout at the root
  const double* m = members_.data();
  // The members that crossed: the one nearest (or past) its threshold, and any within 1e-9 of it
  // (they would cross within ~1e-9 s).
  auto crossed = [&](int block, auto&& member_of) {
    int best = -1;
    for (int k = 0; k < kPlace; ++k)
      if (member_of(k) && (best < 0 || m[block * kPlace + k] < m[block * kPlace + best])) best = k;
    std::array<unsigned char, kPlace> out{};
    for (int k = 0; k < kPlace; ++k)
      out[std::size_t(k)] = member_of(k) && (k == best || m[block * kPlace + k] <= 1e-9);
    return out;
  };
  if (found[0] || found[1]) {
    const auto caps = crossed(0, [&](int k) { return found[0] && !capped_[std::size_t(k)]; });
    const auto rels = crossed(0, [&](int k) { return found[1] && capped_[std::size_t(k)]; });
    for (int k = 0; k < kPlace; ++k) {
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
    const auto in = crossed(1, [&](int j) { return slot_of_[std::size_t(j)] < 0; });
    for (int j = 0; j < kPlace; ++j)
      if (in[std::size_t(j)]) {
        enter_[std::size_t(j)] = 1;
        ++astats_.entries;
      }
  }
  if (found[3] && use_clips_ && moving()) {
    const auto cols = crossed(2, [&](int j) { return slot_of_[std::size_t(j)] >= 0; });
    for (int j = 0; j < kPlace; ++j) {
      if (!cols[std::size_t(j)]) continue;
      for (int i = 0; i < kAction; ++i) {  // free weights at 0 under a downward push are held
        const int n = j * kAction + i;
        if (y_[std::size_t(L.W + n)] <= 1e-9 && weight_push(n) < 0.0 && !clipped_[std::size_t(n)]) {
          ++astats_.clip_events;
          clipped_[std::size_t(n)] = 1;
          y_[std::size_t(L.W + n)] = 0.0;
        }
      }
    }
  }
  restart();
  return true;
}

integrate::Stats NetworkEngine::stats() const {
  if (cvode_) {
    integrate::Stats s = active_->stats();
    s.entries = astats_.entries;
    s.psi_events = astats_.psi_events;
    s.clip_events = astats_.clip_events;
    s.closed_form_clips = astats_.closed_form_clips;
    s.state_seconds = astats_.state_seconds + (t_ - last_size_t_) * double(active_sys_->size());
    s.seconds = astats_.seconds + (t_ - last_size_t_);
    return s;
  }
  integrate::Stats s = full_->stats();
  s += part_->stats();
  return s;
}

// ------------------------------------------------------------------------------------------
// Protocol

void NetworkEngine::start(double t0) {
  t_ = t0;
  last_size_t_ = t0;
  lazy_t_.fill(t0);
  place_t_.fill(t0);
  proto_.trial_reset();
  apply_drive();
  const body::Pose p = poses_.pose_at(t0);
  net_.place_input(p.x, p.y, last_place_.data());
  restart_path();
  restart();
}

void NetworkEngine::record_path() {
  for (; double(path_k_) * kPathDt <= t_; ++path_k_) {
    const body::Pose q = poses_.pose_at(double(path_k_) * kPathDt);
    proto_.visit(net_.nearest_cell(q.x, q.y));
  }
}

void NetworkEngine::restart_path() {
  proto_.clear_path();
  path_k_ = long(std::ceil(t_ / kPathDt));
}

// The right-hand side's drive from the protocol's: the tag, the held y and the segment's place
// input are the engine's (the pose's place input and heading code are filled in by drive_at).
void NetworkEngine::apply_drive() {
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

void NetworkEngine::project(double* y) const {
  const model::Layout& L = net_.layout();
  net_.clamp_bounds(y);
  if (drive_.reward != 0.0 && p_.weight_norm == model::WeightNorm::l2_clip)
    net_.normalise_weights(y + L.W, false);
}

void NetworkEngine::project_weights_unit() {
  if (p_.weight_norm == model::WeightNorm::l2_clip) net_.normalise_weights(y_.data() + net_.layout().W, false);
}

double NetworkEngine::next_internal_time() const { return proto_.next_switch(t_); }

NetworkEngine::Stop NetworkEngine::advance(double target, double horizon) {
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

void NetworkEngine::begin_reward() {
  check_finite("reward onset");  // (synced)
  const model::Layout& L = net_.layout();
  // Tag T = tag sgn(e(t_on)), sgn(0) = 0.
  const double* e = y_.data() + L.e;
  for (int n = 0; n < kSyn; ++n) tag_[std::size_t(n)] = e[n] > 0 ? p_.tag : (e[n] < 0 ? -p_.tag : 0.0);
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
void NetworkEngine::process_internal() {
  const Protocol::Switch s = proto_.switch_at(t_);
  if (s != Protocol::Switch::segment) sync();
  apply_drive();
  if (s == Protocol::Switch::period_end) reset_psi_elig("reset");
  else restart();
}

const double* NetworkEngine::segment_input() {
  const int cell = proto_.plan()[proto_.segment()].cell;
  if (cell == model::replay::kOnsetPose) return injection_.data();
  net_.place_input(net_.centre_x(cell), net_.centre_y(cell), cell_input_.data());
  return cell_input_.data();
}

void NetworkEngine::begin_wall() {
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
    if (cvode_) wall_flow_closed_form();
    else wall_flow_euler();
  }
  apply_drive();  // frozen
  reset_psi_elig("wall_reset");
}

// e frozen: every column's push is constant, so each follows its great circle for A = duration.
void NetworkEngine::wall_flow_closed_form() {
  const model::Layout& L = net_.layout();
  const double k = -p_.eta / (p_.sigma * p_.sigma);  // R = -1
  for (int j = 0; j < kPlace; ++j) {
    const double* e = y_.data() + L.e + std::size_t(j) * kAction;
    double* w = y_.data() + L.W + std::size_t(j) * kAction;
    for (int i = 0; i < kAction; ++i) v_buf_[std::size_t(i)] = k * e[i];
    if (p_.weight_norm == model::WeightNorm::l2_clip)
      astats_.closed_form_clips += model::flow_column_l2(w, v_buf_.data(), p_.wall_reward_duration);
    else
      model::flow_column_l1(w, v_buf_.data(), p_.wall_reward_duration);
  }
}

// Plain Euler: the same flow on Euler's grid over the virtual time [0, duration].
void NetworkEngine::wall_flow_euler() {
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

void NetworkEngine::end_hold() {
  if (proto_.phase() != Phase::hold) return;
  lazy_t_.fill(t_);  // nothing moved while held
  place_t_.fill(t_);
  restart_path();  // the manoeuvre's poses were not the network's input
  proto_.end_hold(t_);
  apply_drive();
  restart();
}

void NetworkEngine::apply_signal(int reward) {
  const SignalActions a = proto_.on_signal(reward);
  if (a.end_hold) end_hold();
  if (a.begin_wall) begin_wall();
  if (a.begin_reward) begin_reward();
}

void NetworkEngine::reset_psi_elig(const char* why) {
  sync();
  const model::Layout& L = net_.layout();
  std::fill(y_.begin() + L.psi, y_.begin() + L.psi + kPlace, p_.psi_ss);
  std::fill(y_.begin() + L.e, y_.begin() + L.e + kSyn, 0.0);
  lazy_t_.fill(t_);
  place_t_.fill(t_);
  restart_path();
  proto_.reset(t_, why);
  if (proto_.phase() != Phase::hold) restart();
}

void NetworkEngine::trial_reset() {
  sync();
  const model::Layout& L = net_.layout();
  if (p_.trial_reset == model::TrialReset::all) {
    std::vector<double> W(y_.begin() + L.W, y_.begin() + L.W + kSyn);
    net_.initial_state(y_.data(), W.data());
    held_y_.fill(0.0);
  }
  proto_.trial_reset();
  apply_drive();
  reset_psi_elig(nullptr);
}

void NetworkEngine::set_held_y(const double* y) {
  std::copy(y, y + kAction, held_y_.begin());
  if (p_.exploration_y == model::ExplorationY::sample && proto_.phase() == Phase::explore) restart();
}

void NetworkEngine::pose_jumped() {
  if (proto_.phase() != Phase::hold) restart();
}

// ------------------------------------------------------------------------------------------
// Observation

const double* NetworkEngine::weights() {
  sync();
  return y_.data() + net_.layout().W;
}

const double* NetworkEngine::eligibility() {
  sync();
  return y_.data() + net_.layout().e;
}

const double* NetworkEngine::ytilde_now() {
  // The firing cells are slotted, so their weights in y_ are current.
  net_.rate(y_.data() + net_.layout().I, x_obs_.data());
  net_.collect_active(x_obs_.data(), ws_);
  net_.action_mean(y_.data() + net_.layout().W, x_obs_.data(), ws_, yt_obs_.data());
  return yt_obs_.data();
}

const Observation& NetworkEngine::observe() {
  if (cvode_) sync_place();  // silent cells' D, F, psi (compact block)
  const model::Layout& L = net_.layout();
  const double* s = y_.data();
  ytilde_now();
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
      std::array<double, kAction> yrep;
      net_.action_replay(s + L.W, tag_.data(), x, ws_, yrep.data());
      for (int i = 0; i < kAction; ++i)
        y_obs_[std::size_t(i)] = drive_.rule == model::Rule::replay_absolute ? yt_obs_[std::size_t(i)] + yrep[std::size_t(i)]
                                                                             : yrep[std::size_t(i)];
    }
  }
  obs_.t = t_;
  obs_.I = s + L.I;
  obs_.x = x;
  for (int k = 0; k < kPlace; ++k) psi_obs_[std::size_t(k)] = std::min(s[L.psi + k], p_.psi_max);
  obs_.psi = psi_obs_.data();
  obs_.D = s + L.D;
  obs_.F = s + L.F;
  obs_.place_input = last_place_.data();
  obs_.ytilde = yt_obs_.data();
  obs_.y = y_obs_.data();
  // Cheap guard at every observation: the place-cell block and y~ (which reads W).
  for (int k = 0; k < L.head; ++k)
    if (!std::isfinite(s[k])) check_finite("observation");
  for (int i = 0; i < kAction; ++i)
    if (!std::isfinite(yt_obs_[std::size_t(i)])) check_finite("observation");
  return obs_;
}

void NetworkEngine::check_finite(const char* where) {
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
