// Cost of one right-hand-side evaluation of the network, as the active-set CVODE system sees it:
// exploration (6 slotted columns, W constant) and the replay burst (28 slotted columns with
// their weights, recurrent input on). Run: revreplay_bench --benchmark_filter=Rhs
#include <benchmark/benchmark.h>

#include <numeric>
#include <vector>

#include "io/config.hpp"
#include "model/network.hpp"
#include "sim/trace.hpp"

using namespace revreplay;

namespace {

void run(benchmark::State& state, int slots, bool moving) {
  const model::Params p = io::resolve("reference", {}).params;
  const model::Network net(p);
  const model::Layout& L = net.layout();
  const int kPlace = net.n_place(), kAction = net.n_action(), kSyn = net.n_syn();
  const std::vector<double> W = sim::random_weights(net, 1);
  std::vector<double> full(net.size());
  net.initial_state(full.data(), W.data());
  // Cells 44, 45, ... fire; their neighbours are slotted too.
  std::vector<int> cell(kPlace), slot(kPlace, -1);
  for (int s = 0; s < slots; ++s) {
    cell[s] = 30 + s;
    slot[cell[s]] = s;
  }
  for (int s = 0; s < slots; s += 2) full[L.I + cell[s]] = 20.0 + s;
  const int n = L.head + slots * kAction * (moving ? 2 : 1);
  std::vector<double> y(n), ydot(n);
  std::copy(full.begin(), full.begin() + L.head, y.begin());
  for (int s = 0; s < slots; ++s) {
    for (int i = 0; i < kAction; ++i) y[L.head + s * kAction + i] = -0.01 * (i % 7);
    if (moving) std::copy_n(W.begin() + cell[s] * kAction, kAction, y.begin() + L.head + slots * kAction + s * kAction);
  }
  model::ColumnMap cols;
  cols.n = slots;
  cols.cell = cell.data();
  cols.slot = slot.data();
  cols.e = L.head;
  cols.W = moving ? L.head + slots * kAction : -1;
  cols.W_const = W.data();
  std::vector<double> P(kPlace), yh(kAction), tag(kSyn, 0.1);
  net.place_input(0.1, 0.1, P.data());
  net.heading_code(1.0, yh.data());
  model::Drive d;
  d.place_input = P.data();
  d.y = yh.data();
  d.tag = tag.data();
  if (moving) {
    d.lambda = 1.0;
    d.reward = 1.0;
    d.rule = model::Rule::replay_absolute;
  }
  std::vector<unsigned char> clipped(kSyn, 0);
  d.w_clipped = moving ? clipped.data() : nullptr;
  model::Workspace ws = net.workspace();
  for (auto _ : state) {
    net.rhs(y.data(), ydot.data(), d, ws, cols);
    benchmark::DoNotOptimize(ydot.data());
  }
  state.counters["state"] = n;
}

}  // namespace

static void BM_RhsExplore(benchmark::State& s) { run(s, 6, false); }
static void BM_RhsReplay(benchmark::State& s) { run(s, 28, true); }
BENCHMARK(BM_RhsExplore);
BENCHMARK(BM_RhsReplay);
