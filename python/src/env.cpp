// revreplay._core.Env: the closed loop of one experiment on a worker thread, stepped by an outside
// agent (the core of revreplay.MazeEnv, python/revreplay/env.py). At every decision the worker
// hands the decision point over and waits for a heading; at the end of a trial it waits to be
// told to go on. A reset in the middle of a trial abandons it at its decision point (as a
// time-out does); reset options set the next trial's start pose and the goal from it on.
#include <array>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <stdexcept>
#include <thread>

#include "common/errors.hpp"
#include "common/number.hpp"
#include "python/src/bindings.hpp"
#include "sim/preflight.hpp"

namespace revreplay::python {
namespace {

using Start = std::array<double, 3>;
using Goal = std::array<double, 2>;

std::string point(const double* v, int n) {
  std::string s = "(";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + number_general(v[i], 9);
  return s + ")";
}

class Env final : public sim::ExperimentObserver {
 public:
  Env(model::Params p, std::uint64_t seed)
      : p_(std::move(p)), kPlace(model::place_count(p_)), kSyn(model::synapse_count(p_)), seed_(seed),
        rates_(std::size_t(kPlace), 0.0) {}
  ~Env() override { shutdown(); }

  // With a seed (or before the first trial, or after the last): experiment `seed` from its first
  // trial (new random weights). Otherwise the next trial of this experiment, abandoning the
  // current one if it is not over. Returns the first decision point (or the trial's end).
  py::dict reset(const std::optional<py::int_>& seed_arg, const std::optional<Start>& start, const std::optional<Goal>& goal) {
    usable("reset");
    std::optional<std::uint64_t> seed;
    if (seed_arg) seed = in_range(*seed_arg, experiment::kSeedRange).cast<std::uint64_t>();
    check_options(start, goal);
    if (seed || !worker_.joinable() || state() == State::finished) {
      shutdown();
      if (seed) seed_ = *seed;
      start_worker(start, goal);
      return wait_post();
    }
    py::object abandoned = py::none();
    if (state() == State::at_decision) {  // the trial ends here, as at a time-out
      {
        std::lock_guard<std::mutex> lock(m_);
        abandon_ = true;
        action_ = std::numeric_limits<double>::quiet_NaN();
        have_action_ = true;
        cv_.notify_all();
      }
      py::dict over = wait_post();
      if (state() != State::trial_over) return over;  // (the experiment's end)
      abandoned = over["trial_record"];
      events_carried_ = over["events"];
    }
    {
      std::lock_guard<std::mutex> lock(m_);
      pending_start_ = start;
      pending_goal_ = goal;
      proceed_ = true;
      cv_.notify_all();
    }
    py::dict d = wait_post();
    d["abandoned_record"] = abandoned;
    return d;
  }

  py::dict step(double heading) {
    usable("step");
    if (!worker_.joinable()) throw InputError("step() before reset()");
    const State st = state();
    if (st == State::trial_over || st == State::finished)
      throw InputError("the trial is over (terminated or truncated): call reset() for the next trial");
    if (!std::isfinite(heading)) throw InputError("heading " + number_fixed(heading) + " must be a finite angle (rad)");
    {
      std::lock_guard<std::mutex> lock(m_);
      action_ = heading;
      have_action_ = true;
      cv_.notify_all();
    }
    return wait_post();
  }

  // The weights (A, N) (action.count, place.grid_n^2; (72, 100) by default) at the last trial boundary: the start of the current trial, or the end
  // of the one just over (the continuous engines bring silent columns up to date only there, so
  // reading them mid-trial would change the numbers).
  py::object weights() {
    std::lock_guard<std::mutex> lock(m_);
    if (W_.empty()) return py::none();
    return weights_array(W_.data(), p_.action_count, kPlace);
  }

  void close() {
    shutdown();
    closed_ = true;
  }

  // ---- observer (worker thread)
  bool wants_decisions() const override { return true; }
  bool wants_poses() const override { return true; }
  void pose(const sim::ExperimentSpec&, int, double t, const body::Pose& q, int) override {
    last_pose_ = q;
    last_t_ = t;
  }
  void event(const sim::ExperimentSpec&, int, double t, const std::string& name) override {
    std::lock_guard<std::mutex> lock(m_);
    events_.emplace_back(t, name);
    if (name == "goal") reached_goal_ = true;
  }
  void trial_start(const sim::ExperimentSpec&, int, const double* W) override {
    std::lock_guard<std::mutex> lock(m_);
    W_.assign(W, W + kSyn);
  }
  bool setup_trial(const sim::ExperimentSpec&, int, body::Pose& start, model::task::GoalRegion& goal) override {
    std::lock_guard<std::mutex> lock(m_);
    if (pending_start_) start = {(*pending_start_)[0], (*pending_start_)[1], (*pending_start_)[2]};
    const bool replace = pending_goal_.has_value();
    if (replace) goal = {(*pending_goal_)[0], (*pending_goal_)[1], p_.goal_half_width};
    pending_start_.reset();
    pending_goal_.reset();
    goal_ = goal;
    return replace;
  }
  bool abandon_trial() override {
    std::lock_guard<std::mutex> lock(m_);
    const bool a = abandon_;
    abandon_ = false;
    return a;
  }
  double decide(const sim::ExperimentSpec&, int trial, const sim::DecisionPoint& d) override {
    std::unique_lock<std::mutex> lock(m_);
    dp_ = d;
    std::copy(d.rates, d.rates + kPlace, rates_.begin());
    trial_ = trial;
    last_pose_ = d.pose;
    last_t_ = d.t;
    post(State::at_decision);
    cv_.wait(lock, [&] { return have_action_ || stop_.load(); });
    have_action_ = false;
    state_ = State::running;
    return stop_.load() ? std::numeric_limits<double>::quiet_NaN() : action_;
  }
  void trial_done(const sim::ExperimentSpec&, const sim::TrialRecord& r, const double* W) override {
    std::unique_lock<std::mutex> lock(m_);
    record_ = r;
    trial_ = r.trial;
    W_.assign(W, W + kSyn);
    post(State::trial_over);
    cv_.wait(lock, [&] { return proceed_ || stop_.load(); });
    proceed_ = false;
    reached_goal_ = false;
    state_ = State::running;
  }

 private:
  enum class State { running, at_decision, trial_over, finished };

  void usable(const char* what) const {
    if (closed_) throw std::runtime_error(std::string(what) + "() after close(): make a new MazeEnv");
  }

  // The reset options: a start pose where the body can stand, a goal it can reach.
  void check_options(const std::optional<Start>& start, const std::optional<Goal>& goal) const {
    const std::string arena = " in an arena of radius " + number_general(p_.arena_radius, 9) + " m";
    if (start) {
      for (double v : *start)
        if (!std::isfinite(v)) throw InputError("options['start'] " + point(start->data(), 3) + ": x, y, theta must be finite");
      body::Pose placed;
      if (!sim::can_stand(p_, {(*start)[0], (*start)[1], (*start)[2]}, &placed))
        throw InputError("options['start'] " + point(start->data(), 3) + ": the robot cannot stand there" + arena +
                         "; it would be placed at " + point(&placed.x, 2));
    }
    if (goal) {
      for (double v : *goal)
        if (!std::isfinite(v)) throw InputError("options['goal'] " + point(goal->data(), 2) + ": x, y must be finite");
      if (!sim::can_reach(p_, {(*goal)[0], (*goal)[1], p_.goal_half_width}))
        throw InputError("options['goal'] " + point(goal->data(), 2) + " (half width " + number_general(p_.goal_half_width, 9) +
                         "): the robot cannot reach that square" + arena);
    }
  }

  State state() {
    std::lock_guard<std::mutex> lock(m_);
    return state_;
  }

  void post(State s) {  // (m_ held)
    state_ = s;
    ++seq_;
    cv_.notify_all();
  }

  void start_worker(const std::optional<Start>& start, const std::optional<Goal>& goal) {
    stop_.store(false);
    {
      std::lock_guard<std::mutex> lock(m_);
      state_ = State::running;
      have_action_ = proceed_ = reached_goal_ = abandon_ = false;
      error_ = nullptr;
      events_.clear();
      W_.clear();
      pending_start_ = start;
      pending_goal_ = goal;
      seq_seen_ = seq_;  // what the previous worker posted on its way out is not news
    }
    worker_ = std::thread([this] {
      sim::ExperimentSpec spec;
      spec.seed = seed_;
      spec.trials = 1000000;
      try {
        sim::run_experiment(p_, spec, this, &stop_);
      } catch (...) {
        error_ = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m_);
      post(State::finished);
    });
  }

  void shutdown() {
    if (!worker_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_.store(true);
      cv_.notify_all();
    }
    {
      py::gil_scoped_release release;
      worker_.join();
    }
  }

  // Waits for the worker's next decision point or trial end; what it posted, as a dict, with the
  // events since the last post.
  py::dict wait_post() {
    const long seen = seq_seen_;
    const bool ok = wait_interruptibly([&] { return seq_ == seen; }, stop_, m_, cv_);
    if (!ok) {
      shutdown();
      throw py::error_already_set();
    }
    std::lock_guard<std::mutex> lock(m_);
    seq_seen_ = seq_;
    if (state_ == State::finished && error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
    py::dict d;
    d["trial"] = trial_;
    d["goal"] = py::make_tuple(goal_.x, goal_.y, goal_.half_width);
    py::list events = events_carried_.is_none() ? py::list() : py::list(events_carried_);
    events_carried_ = py::none();
    for (const auto& [t, name] : events_) events.append(py::make_tuple(t, name));
    events_.clear();
    d["events"] = events;
    py::array_t<double> r(kPlace);
    std::copy(rates_.begin(), rates_.end(), r.mutable_data());
    d["rates"] = r;
    if (state_ == State::at_decision) {
      d["kind"] = "decision";
      d["t"] = dp_.t;
      d["explore_time"] = dp_.explore_time;
      d["pose"] = py::make_tuple(dp_.pose.x, dp_.pose.y, dp_.pose.theta);
      d["network_heading"] = dp_.network_target;
      d["network_magnitude"] = dp_.network_magnitude;
      d["network_random_walk"] = dp_.random_walk;
    } else {
      d["kind"] = state_ == State::trial_over ? "trial_over" : "finished";
      d["t"] = last_t_;
      d["pose"] = py::make_tuple(last_pose_.x, last_pose_.y, last_pose_.theta);
      d["trial_record"] = trial_dict(record_);
      d["reached_goal"] = reached_goal_;
    }
    return d;
  }

  const model::Params p_;
  const int kPlace, kSyn;  // the network's size
  std::uint64_t seed_;
  std::thread worker_;
  std::atomic<bool> stop_{false};
  std::mutex m_;
  std::condition_variable cv_;
  State state_ = State::running;
  long seq_ = 0, seq_seen_ = 0;
  bool have_action_ = false, proceed_ = false, reached_goal_ = false, abandon_ = false, closed_ = false;
  double action_ = 0;
  sim::DecisionPoint dp_;
  std::vector<double> rates_;  // (N)
  body::Pose last_pose_;
  double last_t_ = 0;
  int trial_ = 0;
  sim::TrialRecord record_;
  std::exception_ptr error_;
  std::vector<std::pair<double, std::string>> events_;  // since the last post
  py::object events_carried_ = py::none();              // an abandoned trial's, for the reset's info
  std::vector<double> W_;                               // column-major, at the last trial boundary
  std::optional<Start> pending_start_;
  std::optional<Goal> pending_goal_;
  model::task::GoalRegion goal_;                        // the current trial's
};

}  // namespace

void bind_env(py::module_& m) {
  py::class_<Env>(m, "Env")
      .def(py::init([](const std::string& preset, const std::vector<std::string>& overrides, const py::int_& seed) {
             return std::make_unique<Env>(resolve(preset, overrides), in_range(seed, experiment::kSeedRange).cast<std::uint64_t>());
           }),
           py::arg("preset"), py::arg("overrides"), py::arg("seed"))
      .def("reset", &Env::reset, py::arg("seed") = py::none(), py::arg("start") = py::none(), py::arg("goal") = py::none())
      .def("step", &Env::step, py::arg("heading"))
      .def("weights", &Env::weights)
      .def("close", &Env::close);
}

}  // namespace revreplay::python
