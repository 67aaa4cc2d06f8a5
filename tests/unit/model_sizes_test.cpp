// The network's size as parameters (place.grid_n, action.count) and the place-field geometry that
// follows the arena (docs/model.md §N1): the rule at other radii and sizes (centres, spacing,
// widths, nearest_cell), every engine end to end at sizes other than 10 x 10 and 72 (20 is not a
// multiple of 8: the kernels' tails), CVODE and Euler converging at a non-default size, and
// hostile sizes and weights files refused, naming the key or the file, writing nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/errors.hpp"
#include "io/csv.hpp"
#include "model/published_stepper.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

using namespace revreplay;

namespace {

model::Params sized(int grid, int actions, std::vector<std::string> more = {}) {
  more.push_back("place.grid_n=" + std::to_string(grid));
  more.push_back("action.count=" + std::to_string(actions));
  return test::preset("reference", more);
}

// 2 s exploring, a goal visit (2 s of +1 rows: reward, replay, reset), 1.5 s exploring.
std::vector<sim::TrajectoryRow> visit_path() {
  std::vector<sim::TrajectoryRow> rows;
  double t = 0, x = -0.4, y = -0.3, th = 0.9;
  auto drive = [&](double secs, double v, double w, int r) {
    for (int k = 0; k < int(std::lround(secs / 0.01)); ++k) {
      rows.push_back({t, x, y, std::fmod(th + 8 * M_PI, 2 * M_PI), r});
      t = std::round((t + 0.01) * 100) / 100;
      x += v * std::cos(th) * 0.01;
      y += v * std::sin(th) * 0.01;
      th += w * 0.01;
    }
  };
  drive(2.0, 0.2, 0.2, 0);
  drive(2.0, 0.0, 0.0, 1);
  drive(1.5, 0.2, -0.3, 0);
  return rows;
}

const std::vector<std::vector<std::string>> kEngines = {
    {"numerics.integrator=euler"},                                  // the published 10 ms loop
    {"numerics.integrator=euler", "numerics.euler_scheme=plain"},   // plain Euler, full state
    {"numerics.integrator=cvode"},                                  // CVODE, active set
};

}  // namespace

// ---- the geometry rule

TEST(Sizes, DefaultGeometryIsExactlyTheReferenceGrid) {
  const model::Params p = test::preset("reference");
  EXPECT_EQ(model::geometry_scale(p), 1.0);
  const model::Network net(p);
  EXPECT_EQ(net.n_grid(), 10);
  EXPECT_EQ(net.n_place(), 100);
  EXPECT_EQ(net.n_action(), 72);
  EXPECT_EQ(net.spacing(), 0.2);
  EXPECT_EQ(net.field_width(), 0.1);
  for (int k = 0; k < 100; ++k) {  // bit for bit the published centres
    EXPECT_EQ(net.centre_x(k), (k % 10 - 4.5) * 0.2);
    EXPECT_EQ(net.centre_y(k), (4.5 - k / 10) * 0.2);
  }
  for (int i = 0; i < 72; ++i) EXPECT_EQ(net.action_angle(i), i * (5.0 * M_PI / 180.0));
}

TEST(Sizes, GeometryFollowsTheArenaAndTheGrid) {
  struct Case {
    int n;
    double radius, spacing, width;
  };
  for (const Case c : {Case{20, 1.0, 0.1, 0.05}, Case{5, 1.0, 0.4, 0.2}, Case{10, 2.0, 0.4, 0.2}, Case{15, 1.5, 0.2, 0.1},
                       Case{40, 4.0, 0.2, 0.1}, Case{7, 0.7, 0.2, 0.1}}) {
    SCOPED_TRACE("grid " + std::to_string(c.n) + ", radius " + std::to_string(c.radius));
    const model::Params p = test::preset("reference", {"place.grid_n=" + std::to_string(c.n),
                                                       "arena.radius=" + std::to_string(c.radius),
                                                       "start.x_half=0.1", "start.y_min=-0.1", "start.first_x=0",
                                                       "goal.y=0.3", "goal.half_width=0.05"});
    const model::Network net(p);
    EXPECT_NEAR(net.spacing(), c.spacing, 1e-15);
    EXPECT_NEAR(net.field_width(), c.width, 1e-15);
    EXPECT_EQ(net.n_place(), c.n * c.n);
    // Centres: a grid centred on the origin, row 0 north, col 0 west, (c - (n-1)/2) spacing.
    for (int k = 0; k < net.n_place(); ++k) {
      const int r = k / c.n, col = k % c.n;
      EXPECT_NEAR(net.centre_x(k), (col - 0.5 * (c.n - 1)) * c.spacing, 1e-12);
      EXPECT_NEAR(net.centre_y(k), (0.5 * (c.n - 1) - r) * c.spacing, 1e-12);
      EXPECT_EQ(net.nearest_cell(net.centre_x(k), net.centre_y(k)), k);
      // A point a third of a spacing off the centre is still nearest to it.
      EXPECT_EQ(net.nearest_cell(net.centre_x(k) + c.spacing / 3, net.centre_y(k) - c.spacing / 3), k);
    }
    // Outside the grid: the nearest edge cell.
    EXPECT_EQ(net.nearest_cell(-100, 100), 0);
    EXPECT_EQ(net.nearest_cell(100, -100), net.n_place() - 1);
    // The place input: I_max at a centre, exp(-1/2) I_max one field width away.
    std::vector<double> in(std::size_t(net.n_place()));
    const int mid = (c.n / 2) * c.n + c.n / 2;
    net.place_input(net.centre_x(mid) + c.width, net.centre_y(mid), in.data());
    EXPECT_NEAR(in[std::size_t(mid)], 50.0 * std::exp(-0.5), 1e-12);
  }
}

TEST(Sizes, ConstantDensityKeepsTheInputAtAPoseTheSame) {
  // radius 1.5 with grid_n = 15 (and 2 m with 20): the default spacing and width, so at any pose
  // the same pattern of cells fires as in the reference arena.
  const model::Network ref(test::preset("reference"));
  for (int n : {15, 20}) {
    const model::Network big(test::preset("reference", {"place.grid_n=" + std::to_string(n),
                                                        "arena.radius=" + std::to_string(n / 10.0)}));
    std::vector<double> a(100), b(std::size_t(n * n));
    for (double px : {-0.33, 0.0, 0.41})
      for (double py : {-0.27, 0.05, 0.6}) {
        ref.place_input(px, py, a.data());
        // The same pose relative to the grid: the big grid's centres are shifted by (n - 10)/2 cells.
        const double shift = 0.5 * (n - 10) * 0.2;
        big.place_input(px - shift, py + shift, b.data());
        for (int k = 0; k < 100; ++k) {
          const int r = k / 10, c = k % 10;
          EXPECT_NEAR(b[std::size_t(r * n + c)], a[std::size_t(k)], 1e-9) << n << " " << k;
        }
        double sa = 0, sb = 0;
        for (double v : a) sa += v;
        for (double v : b) sb += v;
        EXPECT_NEAR(sb, sa, 1e-6);  // nothing more fires in the larger grid
      }
  }
}

TEST(Sizes, LayoutAndWorkspaceFollowTheSize) {
  for (auto [g, a] : {std::pair{5, 20}, std::pair{20, 72}, std::pair{10, 144}, std::pair{3, 36}}) {
    const model::Network net(sized(g, a));
    const int N = g * g;
    EXPECT_EQ(net.n_syn(), N * a);
    EXPECT_EQ(net.layout().head, 4 * N);
    EXPECT_EQ(net.layout().size, 4 * N + 2 * N * a);
    const model::Workspace ws = net.workspace();
    EXPECT_EQ(ws.x.size(), std::size_t(N));
    EXPECT_EQ(ws.ytilde.size(), std::size_t(a));
    for (int i = 0; i < a; ++i) EXPECT_NEAR(net.action_angle(i), i * 2 * M_PI / a, 1e-12);
    // The heading code peaks at the cell coding the heading.
    std::vector<double> y(std::size_t(a), 0.0);
    net.heading_code(net.action_angle(a / 3), y.data());
    EXPECT_NEAR(y[std::size_t(a / 3)], 1.0, 1e-15);
  }
}

// ---- every engine at other sizes

TEST(Sizes, EveryEngineTracesAtOtherSizes) {
  const auto rows = visit_path();
  for (auto [g, a] : {std::pair{10, 72}, std::pair{5, 72}, std::pair{20, 72}, std::pair{10, 36}, std::pair{10, 20},
                      std::pair{10, 144}, std::pair{7, 20}}) {
    for (const auto& eng : kEngines) {
      SCOPED_TRACE("grid " + std::to_string(g) + ", actions " + std::to_string(a) + ", " + eng.back());
      const model::Params p = sized(g, a, eng);
      const bool cvode = eng.back() == "numerics.integrator=cvode";
      const model::Network net(p);
      const std::vector<double> W0 = sim::random_weights(net, 2);
      ASSERT_EQ(W0.size(), std::size_t(g * g * a));
      test::MemorySink sink(net);
      sim::TraceSpec spec;
      spec.sample_dt = 0.01;
      const sim::TraceResult res = sim::run_trace(net, rows, W0.data(), spec, sink);
      ASSERT_FALSE(res.interrupted);
      EXPECT_EQ(res.W_final.size(), std::size_t(g * g * a));
      EXPECT_EQ(res.e_final.size(), std::size_t(g * g * a));
      ASSERT_FALSE(sink.rates.x.empty());
      EXPECT_EQ(sink.rates.x.back().size(), std::size_t(g * g));
      EXPECT_EQ(sink.ytilde.back().size(), std::size_t(a));
      EXPECT_GE(sink.first("reward_on"), 1.99);
      EXPECT_GE(sink.first("reset"), 3.99);
      // The goal visit learnt something, and every column stays on the unit sphere.
      EXPECT_GT(test::rel_l2(res.W_final, W0), 1e-6);
      for (int j = 0; j < g * g; ++j) {
        double n2 = 0;
        for (int i = 0; i < a; ++i) {
          const double w = res.W_final[std::size_t(j * a + i)];
          ASSERT_TRUE(std::isfinite(w));
          ASSERT_GE(w, 0.0);
          n2 += w * w;
        }
        // (CVODE keeps the flow on the sphere to integration accuracy, rtol = 1e-6 by default;
        // the published loop normalises every update, plain Euler projects after every step.)
        EXPECT_NEAR(n2, 1.0, cvode ? 1e-4 : 1e-12) << j;
      }
      // Some place cell fired along the path, and its rate is where the pose was.
      double peak = 0;
      for (const auto& x : sink.rates.x)
        for (double v : x) peak = std::max(peak, v);
      EXPECT_GT(peak, 10.0);
    }
  }
}

TEST(Sizes, EveryEngineRunsTheClosedLoopAtOtherSizes) {
  for (auto [g, a] : {std::pair{5, 20}, std::pair{20, 144}, std::pair{15, 36}}) {
    for (const auto& eng : kEngines) {
      std::vector<std::string> ov = eng;
      ov.push_back("body.model=kinematic");
      if (g == 15) ov.push_back("arena.radius=1.5");  // the constant-density arena
      SCOPED_TRACE("grid " + std::to_string(g) + ", actions " + std::to_string(a) + ", " + eng.back());
      const model::Params p = sized(g, a, ov);
      sim::ExperimentSpec spec;
      spec.trials = 2;
      spec.seed = 4;
      const sim::ExperimentResult r = sim::run_experiment(p, spec);
      ASSERT_FALSE(r.interrupted);
      ASSERT_EQ(r.trials.size(), 2u);
      EXPECT_EQ(r.W_final.size(), std::size_t(g * g * a));
      for (double w : r.W_final) ASSERT_TRUE(std::isfinite(w));
    }
  }
}

TEST(Sizes, WrongInitialWeightsForTheNetworkAreRefused) {
  const model::Params p = sized(5, 20, {"body.model=kinematic", "numerics.integrator=euler"});
  const std::vector<double> W(100 * 72, 0.1);  // the default network's
  sim::ExperimentSpec spec;
  spec.trials = 1;
  spec.initial_weights = &W;
  try {
    sim::run_experiment(p, spec);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("7200 values, expected 500"), std::string::npos) << e.what();
  }
}

// ---- CVODE and Euler at a non-default size

TEST(Sizes, FullStateEulerConvergesToCvodeAtANonDefaultSize) {
  // grid 6 x 6 (spacing 1/3 m at radius 1), 20 action cells (tails in every kernel): as the
  // existing ActiveSet test at the default size, Euler's error on the learning halves with dt.
  const auto rows = visit_path();
  auto run = [&](const std::vector<std::string>& ov) {
    const model::Params p = sized(6, 20, ov);
    const model::Network net(p);
    const std::vector<double> W0 = sim::random_weights(net, 5);
    test::MemorySink sink(net);
    sim::TraceSpec spec;
    spec.sample_dt = 0.01;
    sim::TraceResult r = sim::run_trace(net, rows, W0.data(), spec, sink);
    for (std::size_t n = 0; n < r.W_final.size(); ++n) r.W_final[n] -= W0[n];  // the weight change
    return r;
  };
  const sim::TraceResult cv = run({"numerics.integrator=cvode", "numerics.rtol=1e-9", "numerics.atol=1e-11"});
  double err_dw[2], err_e[2];
  for (int r = 0; r < 2; ++r) {
    const sim::TraceResult eu = run({"numerics.integrator=euler", "numerics.euler_scheme=plain",
                                     r == 0 ? "numerics.dt=2e-4" : "numerics.dt=1e-4"});
    err_dw[r] = test::rel_l2(eu.W_final, cv.W_final);
    err_e[r] = test::rel_l2(eu.e_final, cv.e_final);
  }
  EXPECT_LT(err_dw[1], 5e-3);
  EXPECT_LT(err_e[1], 5e-3);
  for (const double* e : {err_dw, err_e}) {
    EXPECT_GT(e[0] / e[1], 1.7);
    EXPECT_LT(e[0] / e[1], 2.3);
  }
}

// ---- hostile sizes and files

TEST(Sizes, HostileSizesAreRefusedNamingTheKey) {
  for (const char* bad : {"place.grid_n=0", "place.grid_n=1", "place.grid_n=-4", "place.grid_n=100000", "place.grid_n=3.5",
                          "action.count=0", "action.count=-1", "action.count=3", "action.count=1e9"}) {
    try {
      io::resolve("reference", {bad});
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      const std::string key = std::string(bad).substr(0, std::string(bad).find('='));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  // Each within its range, together too many synapses: validate() names both keys and the bound.
  try {
    io::resolve("reference", {"place.grid_n=200", "action.count=72"});
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("place.grid_n"), std::string::npos) << m;
    EXPECT_NE(m.find("action.count"), std::string::npos) << m;
    EXPECT_NE(m.find("1000000"), std::string::npos) << m;
  }
  // The largest network the brief asks for resolves: 80 x 80 place cells, 72 action cells.
  EXPECT_NO_THROW(io::resolve("reference", {"place.grid_n=80", "action.count=72"}));
  // The Network refuses a size it cannot hold even when handed a Params directly.
  model::Params p = test::preset("reference");
  p.grid_n = 1;
  EXPECT_THROW(model::Network{p}, InputError);
  p.grid_n = 10;
  p.action_count = 0;
  EXPECT_THROW(model::Network{p}, InputError);
}

TEST(Sizes, AWeightsFileOfAnotherShapeIsRefusedNamingFileAndShapes) {
  std::string text;
  for (int i = 0; i < 72; ++i) {
    for (int j = 0; j < 100; ++j) text += (j ? ",0." : "0.") + std::to_string(1 + (i + j) % 9);
    text += "\n";
  }
  EXPECT_EQ(io::parse_weights(text, "w.csv", 72, 100).size(), 7200u);
  try {
    io::parse_weights(text, "w.csv", 20, 25);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("w.csv"), std::string::npos) << m;
    EXPECT_NE(m.find("72 rows x 100 columns"), std::string::npos) << m;  // found
    EXPECT_NE(m.find("20 rows x 25 columns"), std::string::npos) << m;   // expected
  }
  // Ragged rows: the line, its count and the first row's.
  try {
    io::parse_weights("0.1,0.2\n0.3\n", "r.csv", 2, 2);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r.csv:2"), std::string::npos) << e.what();
  }
  // The command line: trace --weights of the default shape on a 5 x 5 grid writes nothing.
  test::TempDir tmp;
  test::write_file(tmp.str("w.csv"), text);
  const std::string out = tmp.str("out");
  std::string err;
  const int rc = test::run_cli("trace --trajectory " + test::source("validation/trajectories/straight_goal.csv") +
                                   " --weights " + tmp.str("w.csv") + " --set place.grid_n=5 --out " + out,
                               &err);
  EXPECT_EQ(rc, 2) << err;
  EXPECT_NE(err.find(tmp.str("w.csv")), std::string::npos) << err;
  EXPECT_NE(err.find("72 rows x 100 columns"), std::string::npos) << err;
  EXPECT_NE(err.find("72 rows x 25 columns"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // A hostile size on the command line: refused, nothing written.
  for (const char* bad : {"place.grid_n=0", "action.count=0", "place.grid_n=1"}) {
    EXPECT_EQ(test::run_cli(std::string("run --experiments 1 --trials 1 --quiet --set ") + bad + " --out " + out, &err), 2);
    EXPECT_NE(err.find(std::string(bad).substr(0, std::string(bad).find('='))), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

// ---- the outputs' shapes

TEST(Sizes, OutputsFollowTheSize) {
  test::TempDir tmp;
  const std::string traj = test::source("validation/trajectories/straight_goal.csv");
  // trace: CSV headers, matrices, HDF5 attributes.
  ASSERT_EQ(test::run_cli("trace --trajectory " + traj + " --set place.grid_n=4 --set action.count=20 --integrator euler"
                          " --snapshot-at 1 --out " + tmp.str("tr")), 0);
  auto header = [](const std::string& path) {
    const std::string s = test::slurp(path);
    return s.substr(0, s.find('\n'));
  };
  auto columns = [](const std::string& line) { return 1 + std::count(line.begin(), line.end(), ','); };
  EXPECT_EQ(columns(header(tmp.str("tr/rates.csv"))), 1 + 16);
  EXPECT_EQ(header(tmp.str("tr/rates.csv")).substr(header(tmp.str("tr/rates.csv")).rfind(',') + 1), "rate_15");
  EXPECT_EQ(columns(header(tmp.str("tr/action.csv"))), 1 + 20);
  for (const char* m : {"tr/weights_final.csv", "tr/elig_final.csv", "tr/weights_t1.csv"}) {
    const std::string s = test::slurp(tmp.str(m));
    EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 20) << m;
    EXPECT_EQ(columns(s.substr(0, s.find('\n'))), 16) << m;
  }
  // run --record-activity: the rates' columns and the cells' table.
  ASSERT_EQ(test::run_cli("run --experiments 1 --trials 1 --quiet --body kinematic --integrator euler --record-activity"
                          " --record-weights --set place.grid_n=6 --set action.count=36 --out " + tmp.str("run")), 0);
  EXPECT_EQ(columns(header(tmp.str("run/activity/exp_00000.csv"))), 8 + 36);
  const std::string cells = test::slurp(tmp.str("run/activity/cells.csv"));
  EXPECT_EQ(std::count(cells.begin(), cells.end(), '\n'), 1 + 36);
  const std::string w0 = test::slurp(tmp.str("run/weights/exp_00000_trial_00.csv"));
  EXPECT_EQ(std::count(w0.begin(), w0.end(), '\n'), 36);
  EXPECT_EQ(columns(w0.substr(0, w0.find('\n'))), 36);
}
