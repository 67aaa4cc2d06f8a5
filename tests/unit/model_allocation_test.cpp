// Nothing allocates inside a right-hand side or a step of the published loop, at the default size
// and at others (the workspaces are sized at construction): operator new is counted here.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "model/published_stepper.hpp"
#include "test_support.hpp"

namespace {
std::atomic<long> g_news{0};
}  // namespace

// Every non-aligned form is replaced, as one malloc/free family: a form left to the library (or
// to AddressSanitizer's interceptors, which tag operator new and malloc apart) would pair its
// allocation with this file's free — e.g. SUNDIALS' vectors come from new(std::nothrow) and are
// freed by plain delete. The aligned forms stay the library's, a family of their own.
namespace {
void* counted(std::size_t n) noexcept {
  g_news.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
}  // namespace
void* operator new(std::size_t n) {
  if (void* p = counted(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (void* p = counted(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted(n); }
// (The replacement family is malloc/free by design; GCC cannot see that it is one family.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop

using namespace revreplay;

TEST(Allocation, NoneInARightHandSideOrAPublishedStep) {
  {  // the counter sees an allocation, in every form
    const long c0 = g_news.load();
    int* q = new int(1);
    void* r = ::operator new[](12);  // called, not new-expressions: the compiler may not elide them
    void* t = ::operator new(4, std::nothrow);
    EXPECT_EQ(g_news.load() - c0, 3);
    delete q;
    ::operator delete[](r);
    ::operator delete(t, std::nothrow);
  }
  for (auto [g, a] : {std::pair{10, 72}, std::pair{7, 20}, std::pair{12, 36}}) {
    SCOPED_TRACE("grid " + std::to_string(g) + ", actions " + std::to_string(a));
    const model::Params p = test::preset("reference", {"place.grid_n=" + std::to_string(g), "action.count=" + std::to_string(a)});
    const model::Network net(p);
    const std::vector<double> W = sim::random_weights(net, 1);
    std::vector<double> s(std::size_t(net.size())), out(s.size()), P(std::size_t(net.n_place())), y(std::size_t(a), 0.0);
    std::vector<double> tag(std::size_t(net.n_syn()), 0.1);
    net.initial_state(s.data(), W.data());
    for (int j = 0; j < net.n_place(); j += 3) s[std::size_t(net.layout().I + j)] = 5.0 + j % 17;  // some cells fire
    net.place_input(0.1, -0.2, P.data());
    net.heading_code(1.0, y.data());
    model::Workspace ws = net.workspace();
    model::Drive d;
    d.place_input = P.data();
    d.y = y.data();
    d.tag = tag.data();
    model::PublishedStepper st(net, W.data());
    model::StepDrive reward;
    reward.pose_driven = false;
    reward.reward = 1.0;
    reward.lambda = 1.0;
    reward.injection = P.data();
    reward.rule = model::Rule::replay_absolute;
    const long before = g_news.load();
    for (int k = 0; k < 20; ++k) {
      d.rule = model::Rule::explore;
      d.lambda = 0.0;
      d.reward = 0.0;
      net.rhs(s.data(), out.data(), d, ws);
      d.rule = model::Rule::replay_absolute;
      d.lambda = 1.0;
      d.reward = 1.0;
      net.rhs(s.data(), out.data(), d, ws);
      st.step_pose(0.01 * k, -0.2, 1.0);
    }
    st.freeze_tag();
    for (int k = 0; k < 20; ++k) st.step(reward);
    EXPECT_EQ(g_news.load() - before, 0);
  }
}
