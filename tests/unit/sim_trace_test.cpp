// The network along prescribed paths: reverse replay emerges; CVODE and fine Euler agree;
// Euler converges at first order.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/replay_analysis.hpp"
#include "test_support.hpp"

using namespace revreplay;
using test::kAction;
using test::kPlace;
using test::kSyn;

namespace {

const std::vector<sim::TrajectoryRow>& straight() {
  static const auto rows = io::read_trajectory(test::source("validation/trajectories/straight_goal.csv"));
  return rows;
}

sim::ReplaySequence replay_of(const std::string& preset, const std::vector<std::string>& overrides) {
  const model::Params p = test::preset(preset, overrides);
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, 7);
  test::MemorySink sink;
  sim::TraceSpec spec;
  spec.sample_dt = 0.001;
  sim::run_trace(net, straight(), W0.data(), spec, sink);
  const double t_on = sink.first("reward_on");
  EXPECT_GT(t_on, 0);
  // The injection input is the place input recorded during the reward period.
  std::size_t k = 0;
  while (sink.rates.t[k] < t_on + 0.5) ++k;
  const double t_inj = t_on + p.replay_delay - 0.011;  // both clocks (published t_r starts at 0.01)
  return sim::analyse_replay(sink.rates, t_on, t_inj, t_on + p.reward_duration, sink.place[k].data());
}

}  // namespace

class ReverseReplay : public ::testing::TestWithParam<std::pair<std::string, std::vector<std::string>>> {};

TEST_P(ReverseReplay, PeaksComeInReverseVisitOrderOnlyWithReplay) {
  auto [preset, overrides] = GetParam();
  auto on = overrides;
  on.push_back("replay.enabled=true");
  const sim::ReplaySequence r = replay_of(preset, on);
  EXPECT_GE(r.cells.size(), 6u);
  EXPECT_LE(r.rank_correlation, -0.8) << preset;
  auto off = overrides;
  off.push_back("replay.enabled=false");
  const sim::ReplaySequence n = replay_of(preset, off);
  EXPECT_LT(n.cells.size(), 3u) << "no sequence without replay";
  EXPECT_FALSE(n.rank_correlation <= -0.8);
}

INSTANTIATE_TEST_SUITE_P(
    Engines, ReverseReplay,
    ::testing::Values(std::make_pair(std::string("reference"), std::vector<std::string>{"numerics.integrator=euler"}),
                      std::make_pair(std::string("reference"), std::vector<std::string>{"numerics.integrator=cvode"}),
                      std::make_pair(std::string("paper"), std::vector<std::string>{"numerics.integrator=cvode"})));

namespace {

struct Final {
  std::vector<double> W, e;
  std::vector<std::vector<double>> rates;
};

Final final_state(const std::vector<std::string>& overrides, double t_stop) {
  const model::Params p = test::preset("paper", overrides);
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, 3);
  std::vector<sim::TrajectoryRow> rows;
  for (const auto& r : straight())
    if (r.t <= t_stop + 1e-9) rows.push_back(r);
  test::MemorySink sink;
  sim::TraceSpec spec;
  spec.sample_dt = 0.01;
  const sim::TraceResult res = sim::run_trace(net, rows, W0.data(), spec, sink);
  return {res.W_final, res.e_final, sink.rates.x};
}

double rel_diff(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& ref) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += ref[i] * ref[i];
  }
  return std::sqrt(num / den);
}

double rate_diff(const Final& a, const Final& b) {
  double m = 0;
  for (std::size_t k = 0; k < std::min(a.rates.size(), b.rates.size()); ++k)
    for (int j = 0; j < kPlace; ++j) m = std::max(m, std::fabs(a.rates[k][j] - b.rates[k][j]));
  return m;
}

}  // namespace

TEST(Integrators, CvodeTightAndFineEulerAgreeOnThePaperModel) {
  // Through the goal visit with its replay (the path ends 0.5 s after the reset).
  const Final cv = final_state({"numerics.integrator=cvode", "numerics.rtol=1e-8", "numerics.atol=1e-10"}, 8.57);
  const Final eu = final_state({"numerics.integrator=euler", "numerics.dt=1e-4"}, 8.57);
  // The weight change of the visit, and the rates (Hz) at every sample.
  const model::Network net(test::preset("paper"));
  const std::vector<double> W0 = sim::random_weights(net, 3);
  std::vector<double> dcv(kSyn), deu(kSyn);
  for (int n = 0; n < kSyn; ++n) {
    dcv[n] = cv.W[n] - W0[n];
    deu[n] = eu.W[n] - W0[n];
  }
  // Euler at dt = 1e-4 is first-order accurate: measured 0.2 % (L2) and 0.8 Hz (max) on the
  // rates against CVODE at rtol 1e-10, halving with dt.
  EXPECT_LT(rel_diff(dcv, deu, dcv), 5e-3);
  EXPECT_LT(rate_diff(cv, eu), 1.5);  // Hz, on rates up to 100 Hz during the replay
  double num = 0, den = 0;
  for (std::size_t k = 0; k < cv.rates.size(); ++k)
    for (int j = 0; j < kPlace; ++j) {
      num += std::pow(cv.rates[k][j] - eu.rates[k][j], 2);
      den += std::pow(cv.rates[k][j], 2);
    }
  EXPECT_LT(std::sqrt(num / den), 5e-3);
}

TEST(Integrators, EulerErrorShrinksLinearlyWithDt) {
  // A smooth exploration segment (no events), against a tight CVODE solution.
  const double t_stop = 5.0;
  const Final ref = final_state({"numerics.integrator=cvode", "numerics.rtol=1e-10", "numerics.atol=1e-12"}, t_stop);
  std::vector<double> err;
  for (double dt : {2e-3, 1e-3, 5e-4}) {
    const Final eu = final_state({"numerics.integrator=euler", "numerics.dt=" + std::to_string(dt)}, t_stop);
    err.push_back(rel_diff(eu.e, ref.e, ref.e));
  }
  for (std::size_t k = 1; k < err.size(); ++k) {
    const double order = std::log2(err[k - 1] / err[k]);
    EXPECT_GT(order, 0.8) << err[k - 1] << " -> " << err[k];
    EXPECT_LT(order, 1.2) << err[k - 1] << " -> " << err[k];
  }
}

TEST(Integrators, CvodeErrorTracksTolerance) {
  const double t_stop = 5.0;
  const Final ref = final_state({"numerics.integrator=cvode", "numerics.rtol=1e-11", "numerics.atol=1e-13"}, t_stop);
  const Final loose = final_state({"numerics.integrator=cvode", "numerics.rtol=1e-5", "numerics.atol=1e-7"}, t_stop);
  const Final tight = final_state({"numerics.integrator=cvode", "numerics.rtol=1e-8", "numerics.atol=1e-10"}, t_stop);
  const double el = rel_diff(loose.e, ref.e, ref.e), et = rel_diff(tight.e, ref.e, ref.e);
  EXPECT_LT(et, el / 50) << el << " " << et;
}

TEST(Bounds, PsiCapIsAnEventUnderCvode) {
  // Parked on a field centre for 4 s: the cell's psi rises to psi_max and must stay there
  // exactly, then relax once the robot has left.
  const model::Params p = test::preset("reference");
  const model::Network net(p);
  std::vector<sim::TrajectoryRow> rows;
  for (int k = 0; k <= 600; ++k) {
    const double t = 0.01 * k;
    const double x = k <= 400 ? net.centre_x(45) : net.centre_x(45) + 0.2 * (t - 4.0);
    rows.push_back({t, x, net.centre_y(45), 0.0, 0});
  }
  const std::vector<double> W0 = sim::random_weights(net, 1);
  test::MemorySink sink;
  sim::TraceSpec spec;
  const sim::TraceResult res = sim::run_trace(net, rows, W0.data(), spec, sink);
  double top = 0;
  for (const auto& psi : sink.psi) {
    ASSERT_LE(psi[45], p.psi_max);
    top = std::max(top, psi[45]);
  }
  EXPECT_EQ(top, p.psi_max);
  EXPECT_LT(sink.psi.back()[45], p.psi_max);
  EXPECT_GE(res.stats.resets, 2);  // capped, then released
}
