// Each equation of the network against hand-computed values; steady states; bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>

#include "integrate/integrator.hpp"
#include "integrate/registry.hpp"
#include "model/network.hpp"
#include "test_support.hpp"

using namespace revreplay;
using test::kAction;
using test::kPlace;
using test::kSyn;

namespace {

model::Network reference() { return model::Network(test::preset("reference")); }
double logistic(double a) { return 1.0 / (1.0 + std::exp(-a)); }

}  // namespace

TEST(Network, PlaceFieldGridAndIndexing) {
  const model::Network net = reference();
  EXPECT_NEAR(net.centre_x(0), -0.9, 1e-15);  // col 0 west
  EXPECT_NEAR(net.centre_y(0), 0.9, 1e-15);   // row 0 north
  EXPECT_NEAR(net.centre_x(9), 0.9, 1e-15);
  EXPECT_NEAR(net.centre_y(90), -0.9, 1e-15);
  EXPECT_NEAR(net.centre_x(45), 0.1, 1e-15);  // row 4, col 5
  EXPECT_NEAR(net.centre_y(45), 0.1, 1e-15);
}

TEST(Network, PlaceInputIsGaussianOfDistance) {
  const model::Network net = reference();
  double in[kPlace];
  net.place_input(net.centre_x(45), net.centre_y(45), in);
  EXPECT_NEAR(in[45], 50.0, 1e-12);
  EXPECT_NEAR(in[44], 50.0 * std::exp(-0.04 / 0.02), 1e-12);  // 0.2 m west
  EXPECT_NEAR(in[34], 50.0 * std::exp(-0.08 / 0.02), 1e-12);  // diagonal
  net.place_input(0.0, 0.0, in);
  EXPECT_NEAR(in[45], 50.0 * std::exp(-0.02 / 0.02), 1e-12);  // (0.1, 0.1) from the origin
}

TEST(Network, RecurrentRowsSumToEightPublishedOrOnePaper) {
  const model::Network net = reference();
  EXPECT_EQ(net.n_neighbours(0), 3);
  EXPECT_EQ(net.n_neighbours(5), 5);
  EXPECT_EQ(net.n_neighbours(55), 8);
  for (int j = 0; j < kPlace; ++j) {
    double s = 0;
    for (int m = 0; m < net.n_neighbours(j); ++m) s += net.neighbour_weight(j, m);
    EXPECT_NEAR(s, 8.0, 1e-12) << j;
  }
  EXPECT_NEAR(net.neighbour_weight(0, 0), 8.0 / 3.0, 1e-15);
  const model::Network paper(test::preset("paper"));
  EXPECT_EQ(paper.neighbour_weight(0, 0), 1.0);
  // Neighbours of cell 0 are 1 (E), 10 (S), 11 (SE).
  EXPECT_EQ(net.neighbour(0, 0), 1);
  EXPECT_EQ(net.neighbour(0, 1), 10);
  EXPECT_EQ(net.neighbour(0, 2), 11);
}

TEST(Network, RateIsRectifiedAndBounded) {
  const model::Network net = reference();
  double I[kPlace], x[kPlace];
  std::fill(I, I + kPlace, 0.0);
  I[0] = 1.9;
  I[1] = 12.0;
  I[2] = 250.0;
  net.rate(I, x);
  EXPECT_EQ(x[0], 0.0);
  EXPECT_NEAR(x[1], 10.0, 1e-15);
  EXPECT_EQ(x[2], 100.0);
}

TEST(Network, HeadingCodeWidthsAndWrap) {
  const model::Network net = reference();
  double y[kAction];
  net.heading_code(10.0 * std::numbers::pi / 180.0, y);
  EXPECT_NEAR(y[2], 1.0, 1e-15);                 // cell 2 codes 10 degrees
  EXPECT_NEAR(y[0], std::exp(-1.0), 1e-14);      // 10 degrees away: exp(-1)
  net.heading_code(355.0 * std::numbers::pi / 180.0, y);
  EXPECT_NEAR(y[0], std::exp(-0.25), 1e-14);     // wrapped: 5 degrees
  EXPECT_NEAR(y[36] / std::exp(-(175.0 * 175.0) / 100.0), 1.0, 1e-12);  // 1e-133: relative
  const model::Network paper(test::preset("paper"));
  paper.heading_code(10.0 * std::numbers::pi / 180.0, y);
  EXPECT_NEAR(y[0], std::exp(-0.5), 1e-14);      // exp(-d^2 / (2 theta_d^2))
}

TEST(Network, SigmoidForms) {
  const model::Network net = reference();
  EXPECT_NEAR(model::Network::logistic(net.sigmoid_arg(20.0)), 0.5, 1e-15);
  EXPECT_NEAR(model::Network::logistic(net.sigmoid_arg(0.0)), logistic(-2.0), 1e-15);
  const model::Network lit(test::preset("reference", {"action.sigmoid=literal"}));
  EXPECT_NEAR(model::Network::logistic(lit.sigmoid_arg(0.0)), logistic(20.0), 1e-15);
}

TEST(Network, PopulationVector) {
  const model::Network net = reference();
  double y[kAction] = {};
  y[18] = 1.0;  // 90 degrees
  double a = 0, m = 0;
  net.population_vector(y, a, m);
  EXPECT_NEAR(a, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(m, 1.0, 1e-12);
}

TEST(Network, RightHandSideByHand) {
  const model::Network net = reference();
  const model::Layout& L = net.layout();
  std::vector<double> W(kSyn);
  for (int n = 0; n < kSyn; ++n) W[n] = 0.01 * ((n * 37) % 11 + 1);
  net.normalise_weights(W.data(), true);
  std::vector<double> s(net.size()), d(net.size());
  net.initial_state(s.data(), W.data());
  // Cell 0 active: I = 12 -> x = 10 Hz; D = 0.5, F = 0.8, psi = 2. Cell 1: psi = 3, silent.
  s[L.I + 0] = 12.0;
  s[L.D + 0] = 0.5;
  s[L.F + 0] = 0.8;
  s[L.psi + 0] = 2.0;
  s[L.psi + 1] = 3.0;
  for (int n = 0; n < kSyn; ++n) s[L.e + n] = 0.001 * (n % 7);
  double P[kPlace] = {};
  P[0] = 5.0;
  double y[kAction];
  for (int i = 0; i < kAction; ++i) y[i] = 0.02 * i;
  model::Drive dr;
  dr.place_input = P;
  dr.y = y;
  dr.lambda = 1.0;
  dr.reward = 0.0;
  model::Workspace ws = net.workspace();
  net.rhs(s.data(), d.data(), dr, ws);
  // tau_I dI/dt = -I + psi * lambda * sum w x D F + P
  EXPECT_NEAR(d[L.I + 0], (-12.0 + 0.0 + 5.0) / 0.05, 1e-9);
  EXPECT_NEAR(d[L.I + 1], (0.0 + 3.0 * (8.0 / 5.0) * 10.0 * 0.5 * 0.8) / 0.05, 1e-9);  // cell 1: 5 neighbours
  EXPECT_NEAR(d[L.D + 0], (1 - 0.5) / 1.5 - 10 * 0.5 * 0.8, 1e-12);
  EXPECT_NEAR(d[L.F + 0], (0.6 - 0.8) / 1.0 + 0.6 * 0.2 * 10.0, 1e-12);
  EXPECT_NEAR(d[L.psi + 0], (0.1 - 2.0) / 10.0 + 3.0 * 0.5, 1e-12);
  EXPECT_NEAR(d[L.psi + 1], (0.1 - 3.0) / 10.0 + 3.0 * logistic(-10.0), 1e-12);
  // y~ from column 0 only, then de = -e/tau_e + (y - y~) y~ (1 - y~) x.
  for (int i : {0, 17, 71}) {
    const double yt = logistic(0.1 * (W[i] * 10.0 - 20.0));
    const double g = (y[i] - yt) * yt * (1 - yt);
    EXPECT_NEAR(d[L.e + i], -s[L.e + i] / 1.0 + g * 10.0, 1e-12) << i;
    EXPECT_NEAR(d[L.e + kAction * 5 + i], -s[L.e + kAction * 5 + i], 1e-12) << i;  // silent column
  }
  for (int n = 0; n < kSyn; ++n) ASSERT_EQ(d[L.W + n], 0.0);  // R = 0
}

TEST(Network, WeightFlowStaysOnTheUnitSphereAndNonNegative) {
  const model::Network net = reference();
  const model::Layout& L = net.layout();
  std::vector<double> W(kSyn, 0.0);
  for (int j = 0; j < kPlace; ++j)
    for (int i = 0; i < kAction; ++i) W[j * kAction + i] = (i == 3 ? 0.0 : 1.0 + (i % 5));
  net.normalise_weights(W.data(), true);
  std::vector<double> s(net.size()), d(net.size());
  net.initial_state(s.data(), W.data());
  for (int n = 0; n < kSyn; ++n) s[L.e + n] = std::sin(0.37 * n);
  double P[kPlace] = {}, y[kAction] = {};
  model::Drive dr;
  dr.place_input = P;
  dr.y = y;
  dr.reward = 1.0;
  model::Workspace ws = net.workspace();
  net.rhs(s.data(), d.data(), dr, ws);
  const double k = 0.01 / (0.1 * 0.1);
  for (int j = 0; j < kPlace; ++j) {
    double wd = 0;
    for (int i = 0; i < kAction; ++i) wd += W[j * kAction + i] * d[L.W + j * kAction + i];
    EXPECT_NEAR(wd, 0.0, 1e-12) << j;  // d|w|^2/dt = 0
    const double e3 = s[L.e + j * kAction + 3];
    if (e3 < 0) {
      EXPECT_EQ(d[L.W + j * kAction + 3], 0.0) << j;  // w = 0 with a negative push stays 0
    }
    (void)k;
  }
  // Projection of v = k e onto the tangent space, by hand for column 0.
  double wv = 0, ww = 0;
  for (int i = 0; i < kAction; ++i) {
    double v = k * s[L.e + i];
    if (W[i] <= 0 && v < 0) v = 0;
    wv += W[i] * v;
    ww += W[i] * W[i];
  }
  for (int i : {0, 1, 10}) EXPECT_NEAR(d[L.W + i], k * s[L.e + i] - W[i] * wv / ww, 1e-12);
}

TEST(Network, NormalisationPresets) {
  std::vector<double> W(kSyn);
  for (int n = 0; n < kSyn; ++n) W[n] = (n % 13) - 3.0;
  std::vector<double> A = W, B = W;
  reference().normalise_weights(A.data(), true);
  for (int j = 0; j < kPlace; ++j) {
    double n2 = 0;
    for (int i = 0; i < kAction; ++i) {
      EXPECT_GE(A[j * kAction + i], 0.0);
      n2 += A[j * kAction + i] * A[j * kAction + i];
    }
    EXPECT_NEAR(n2, 1.0, 1e-12);
  }
  model::Network(test::preset("paper")).normalise_weights(B.data(), true);
  for (int j = 0; j < kPlace; ++j) {
    double s = 0;
    for (int i = 0; i < kAction; ++i) s += B[j * kAction + i];
    EXPECT_NEAR(s, 1.0, 1e-12);
  }
}

TEST(Network, SteadyStateWithoutInput) {
  const model::Network net = reference();
  const model::Layout& L = net.layout();
  std::vector<double> W(kSyn, 1.0 / std::sqrt(72.0)), s(net.size()), d(net.size());
  net.initial_state(s.data(), W.data());
  // psi's resting value includes the silent sigmoid: psi* = psi_ss + tau_psi (psi_max - 1) sig(-beta x_psi).
  const double psi_star = 0.1 + 10.0 * 3.0 * logistic(-10.0);
  for (int k = 0; k < kPlace; ++k) s[L.psi + k] = psi_star;
  double P[kPlace] = {}, y[kAction] = {};
  model::Drive dr;
  dr.place_input = P;
  dr.y = y;
  dr.lambda = 1.0;
  model::Workspace ws = net.workspace();
  net.rhs(s.data(), d.data(), dr, ws);
  for (int k = 0; k < kPlace; ++k) {
    EXPECT_EQ(d[L.I + k], 0.0);
    EXPECT_EQ(d[L.D + k], 0.0);
    EXPECT_NEAR(d[L.F + k], 0.0, 1e-16);
    EXPECT_NEAR(d[L.psi + k], 0.0, 1e-15);
  }
  for (int n = 0; n < kSyn; ++n) ASSERT_EQ(d[L.e + n], 0.0);
}

namespace {
// A constant maximal drive on every cell, integrated by both integrators.
struct MaxDrive final : integrate::System {
  const model::Network& net;
  std::array<double, kPlace> P{};
  std::array<double, kAction> y{};
  model::Workspace ws = net.workspace();
  explicit MaxDrive(const model::Network& n) : net(n) { P.fill(400.0); }
  int size() const override { return net.size(); }
  void rhs(double, const double* s, double* d) override {
    model::Drive dr;
    dr.place_input = P.data();
    dr.y = y.data();
    dr.lambda = 1.0;
    net.rhs(s, d, dr, ws);
  }
  void project(double* s) override { net.clamp_bounds(s); }
};
}  // namespace

TEST(Network, DepressionAndFacilitationStayInUnitInterval) {
  const model::Network net = reference();
  const model::Layout& L = net.layout();
  std::vector<double> W(kSyn, 1.0 / std::sqrt(72.0)), s(net.size());
  net.initial_state(s.data(), W.data());
  for (const std::string which : {"cvode", "euler"}) {
    MaxDrive sys(net);
    integrate::Options opt;
    opt.dt = 0.01;
    auto integ = integrate::registry().at(integrate::registry().index_of(which)).make(sys, opt);
    integ->reset(0.0, s.data());
    for (int k = 1; k <= 500; ++k) {
      integ->advance(0.01 * k, 5.0);
      const double* y = integ->y();
      for (int c = 0; c < kPlace; ++c) {
        ASSERT_GE(y[L.D + c], -1e-9) << integ->name() << " t=" << 0.01 * k;
        ASSERT_LE(y[L.D + c], 1.0 + 1e-9);
        ASSERT_GE(y[L.F + c], -1e-9);
        ASSERT_LE(y[L.F + c], 1.0 + 1e-9);
        // psi's cap is tested with the engine (an event under CVODE); here Euler projects.
        if (which == "euler") {
          ASSERT_LE(y[L.psi + c], 4.0);
        }
      }
    }
    // Under saturation D -> 1/(1 + tau_D x F) is small, F -> 1.
    EXPECT_LT(integ->y()[L.D + 0], 0.02);
    EXPECT_GT(integ->y()[L.F + 0], 0.98);
  }
}
