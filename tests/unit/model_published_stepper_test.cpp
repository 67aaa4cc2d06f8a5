// The published stepper (docs/model.md §N3): hand-computed first iterations, and a golden trace
// from an independent dense numpy implementation (tests/golden/published_oracle.py), to 1e-12.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <fstream>
#include <sstream>

#include "model/published_stepper.hpp"
#include "test_support.hpp"

using namespace revreplay;
using test::kAction;
using test::kPlace;
using test::kSyn;

namespace {

std::vector<std::vector<double>> read_csv(const std::string& path, bool header) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  std::vector<std::vector<double>> rows;
  std::string line;
  if (header) std::getline(f, line);
  while (std::getline(f, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    std::string tok;
    while (std::getline(ss, tok, ',')) r.push_back(std::stod(tok));
    rows.push_back(r);
  }
  return rows;
}

// |a - b| <= 1e-12 max(1, |a|): 1e-12 relative for values of order one and above, absolute below.
void expect_close(const std::vector<double>& a, const double* b, int n, const std::string& what) {
  for (int i = 0; i < n; ++i)
    ASSERT_LE(std::fabs(a[i] - b[i]), 1e-12 * std::max(1.0, std::fabs(a[i]))) << what << " [" << i << "] " << a[i] << " vs " << b[i];
}

double logistic(double a) { return 1.0 / (1.0 + std::exp(-a)); }

}  // namespace

TEST(PublishedStepper, FirstIterationsByHand) {
  const model::Network net(test::preset("reference"));
  std::vector<double> W(kSyn, 1.0 / std::sqrt(72.0));
  model::PublishedStepper st(net, W.data());
  const double px = net.centre_x(45), py = net.centre_y(45), th = 0.3;
  st.step_pose(px, py, th);
  // Iteration 0: I uses I_place' = 0; x = 0; psi moves by dt (psi_ss - psi)/tau + dt 3 sig(-10).
  EXPECT_EQ(st.I()[45], 0.0);
  EXPECT_EQ(st.x()[45], 0.0);
  EXPECT_NEAR(st.psi()[45], 0.1 + 0.01 * 3.0 * logistic(-10.0), 1e-15);
  EXPECT_EQ(st.D()[45], 1.0);
  EXPECT_NEAR(st.F()[45], 0.6, 1e-15);
  EXPECT_NEAR(st.place_input()[45], 50.0, 1e-12);
  EXPECT_NEAR(st.ytilde()[0], logistic(-2.0), 1e-15);  // x' = 0: y~ = sig(c1 (0 - 20))
  EXPECT_NEAR(st.y()[0], std::exp(-(0.3 * 0.3) / std::pow(10 * std::numbers::pi / 180, 2)), 1e-14);
  // Iteration 1: I = 0 + dt/tau_I (I_place' = 50) = 10, x = clip(10 - 2) = 8; D, F use x' = 0.
  st.step_pose(px, py, th);
  EXPECT_NEAR(st.I()[45], 10.0, 1e-12);
  EXPECT_NEAR(st.x()[45], 8.0, 1e-12);
  EXPECT_EQ(st.D()[45], 1.0);
  std::vector<double> e(kSyn);
  st.eligibility(e.data());
  EXPECT_EQ(e[45 * kAction], 0.0);  // x' = 0 still
  // Iteration 2: D = 1 + dt (0 - 8 * 1 * 0.6) = 0.952; e_i,45 = dt (y' - y~') y~' (1 - y~') 8.
  const double y1 = st.y()[0], yt1 = st.ytilde()[0];
  st.step_pose(px, py, th);
  EXPECT_NEAR(st.D()[45], 1.0 - 0.01 * 8.0 * 0.6, 1e-14);
  st.eligibility(e.data());
  EXPECT_NEAR(e[45 * kAction], 0.01 * (y1 - yt1) * yt1 * (1 - yt1) * 8.0, 1e-15);
}

TEST(PublishedStepper, MatchesTheIndependentOracleTo1e12) {
  const std::string dir = test::source("tests/golden/data/");
  const model::Params p = test::preset("reference", {"learn.tau_e=0.2", "learn.eta=0.1", "numerics.integrator=euler"});
  const model::Network net(p);
  const std::vector<sim::TrajectoryRow> rows = io::read_trajectory(dir + "trajectory.csv");
  const std::vector<double> W0 = io::read_weights(dir + "weights.csv", kAction, kPlace);
  test::MemorySink sink;
  sim::TraceSpec spec;
  const sim::TraceResult res = sim::run_trace(net, rows, W0.data(), spec, sink);
  ASSERT_EQ(sink.I.size(), rows.size());
  struct Q {
    const char* name;
    std::function<const double*(std::size_t)> get;
    int n;
  };
  const std::vector<Q> qs = {
      {"currents", [&](std::size_t k) { return sink.I[k].data(); }, kPlace},
      {"rates", [&](std::size_t k) { return sink.rates.x[k].data(); }, kPlace},
      {"psi", [&](std::size_t k) { return sink.psi[k].data(); }, kPlace},
      {"stp_d", [&](std::size_t k) { return sink.D[k].data(); }, kPlace},
      {"stp_f", [&](std::size_t k) { return sink.F[k].data(); }, kPlace},
      {"place_input", [&](std::size_t k) { return sink.place[k].data(); }, kPlace},
      {"action_mean", [&](std::size_t k) { return sink.ytilde[k].data(); }, kAction},
      {"action", [&](std::size_t k) { return sink.y[k].data(); }, kAction},
  };
  for (const Q& q : qs) {
    const auto golden = read_csv(dir + "golden_" + q.name + ".csv", true);
    ASSERT_EQ(golden.size(), rows.size()) << q.name;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      ASSERT_EQ(golden[k][0], rows[k].t);
      std::vector<double> g(golden[k].begin() + 1, golden[k].end());
      expect_close(g, q.get(k), q.n, std::string(q.name) + " row " + std::to_string(k));
    }
  }
  for (const char* name : {"weights_final", "elig_final"}) {
    const auto golden = read_csv(dir + "golden_" + name + ".csv", false);
    const std::vector<double>& ours = std::string(name) == "weights_final" ? res.W_final : res.e_final;
    for (int i = 0; i < kAction; ++i)
      for (int j = 0; j < kPlace; ++j)
        ASSERT_LE(std::fabs(golden[i][j] - ours[j * kAction + i]), 1e-12 * std::max(1.0, std::fabs(golden[i][j])))
            << name << " [" << i << "," << j << "]";
  }
  // The protocol's events on the golden path: arrival at row 150, injection at reward iterations
  // 100-109, reset at iteration 200, a new period at the next row, the wall at row 400.
  EXPECT_NEAR(sink.first("reward_on"), rows[150].t, 1e-12);
  EXPECT_NEAR(sink.first("replay_injection_start"), rows[249].t, 1e-12);
  EXPECT_NEAR(sink.first("replay_injection_end"), rows[259].t, 1e-12);
  EXPECT_NEAR(sink.first("reset"), rows[349].t, 1e-12);
  EXPECT_NEAR(sink.first("wall"), rows[400].t, 1e-12);
}
