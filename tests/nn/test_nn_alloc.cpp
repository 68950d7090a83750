// Network::infer is allocation-free: every malloc and operator new in the process is counted
// while it runs. (Skipped under sanitizers, which own malloc.)
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <pamctl/estimators/nn.hpp>
#include <vector>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define PAMCTL_NN_COUNT_MALLOC 0
#else
#define PAMCTL_NN_COUNT_MALLOC 1
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

#if PAMCTL_NN_COUNT_MALLOC
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_malloc(size);
}
void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  if (void* p = __libc_malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace pamctl::nn {
namespace {

TEST(NnAlloc, InferNeverAllocates) {
  if (!PAMCTL_NN_COUNT_MALLOC) GTEST_SKIP() << "sanitizer build owns malloc";
  // The counter itself works: a vector allocates.
  g_counting = true;
  { std::vector<int> v(10); }
  g_counting = false;
  ASSERT_GT(g_allocations.load(), 0);

  for (NetworkSpec spec : {NetworkSpec::paper_lstm(), NetworkSpec::paper_mlp()}) {
    Network net(spec, 1);
    auto ws = net.make_workspace();
    std::vector<float> window(static_cast<std::size_t>(spec.lookback * spec.inputs), 0.3f);
    std::vector<float> out(static_cast<std::size_t>(spec.outputs));
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 3; ++i) net.infer(window.data(), out.data(), *ws);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0);
    EXPECT_TRUE(std::isfinite(out[0]));
  }
}

}  // namespace
}  // namespace pamctl::nn
