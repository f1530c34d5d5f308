// step(), evaluate(), reset() and continueFrom() allocate nothing, for every variant, one stream
// and 16 streams, across episode resets, the t_max memory horizon and weight swaps. Two independent guards: Eigen's runtime malloc
// check (this binary compiles the core with EIGEN_RUNTIME_NO_MALLOC and asserts on) and a
// counter on every malloc-family call of the process.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <memory>
#include <vector>

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/weight_file.hpp"
#include "policy_test_data.hpp"

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t n, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void __libc_free(void* p);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void countAllocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

// The process's malloc family, forwarding to glibc's allocator (glibc supports replacing it).
extern "C" {
void* malloc(size_t size) noexcept {
  countAllocation();
  return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) noexcept {
  countAllocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) noexcept {
  countAllocation();
  return __libc_realloc(p, size);
}
void* memalign(size_t alignment, size_t size) noexcept {
  countAllocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) noexcept {
  countAllocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) noexcept {
  countAllocation();
  *out = __libc_memalign(alignment, size);
  return *out != nullptr ? 0 : ENOMEM;
}
void free(void* p) noexcept { __libc_free(p); }
}

namespace dmp = dual_memory_policy;

namespace {

// Counts allocations between construction and stop(); arms Eigen's guard meanwhile.
class AllocationWindow {
 public:
  AllocationWindow() {
    g_allocations = 0;
    Eigen::internal::set_is_malloc_allowed(false);
    g_counting = true;
  }
  long stop() {
    g_counting = false;
    Eigen::internal::set_is_malloc_allowed(true);
    return g_allocations.load();
  }
};

class AllocationTest : public ::testing::TestWithParam<std::string> {
 protected:
  dmp::WeightFile load() {
    return dmp::WeightFile::load(dmp::test::dataFile(GetParam()));
  }
};

TEST_P(AllocationTest, test_single_stream_step_and_reset_allocate_nothing) {
  const dmp::WeightFile file = load();
  const int steps = file.config().t_max + 50;  // through the memory horizon
  const std::vector<float> obs = dmp::test::uniformObservations(steps, 1);
  dmp::Policy policy(file);
  float checksum = 0.0f;
  AllocationWindow window;
  for (int t = 0; t < steps; ++t) {
    if (t == 100) policy.reset();
    checksum += policy.step(obs.data() + static_cast<size_t>(t) * dmp::kObsDim).value;
  }
  const long allocations = window.stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(std::isfinite(checksum));
}

TEST_P(AllocationTest, test_batched_step_of_16_streams_allocates_nothing) {
  const dmp::WeightFile file = load();
  constexpr int kStreams = 16;
  const int steps = file.config().t_max + 10;
  const std::vector<float> obs = dmp::test::uniformObservations(kStreams, 2);
  dmp::PolicyBatch batch(file, kStreams);
  std::vector<dmp::PolicyOutput> out(kStreams);
  AllocationWindow window;
  for (int t = 0; t < steps; ++t) {
    batch.reset(t % kStreams);  // staggered episode starts
    batch.step(obs.data(), out.data());
  }
  batch.reset();
  batch.step(obs.data(), out.data());
  const long allocations = window.stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(std::isfinite(out[0].value));
}

TEST_P(AllocationTest, test_value_pass_and_memory_takeover_of_16_streams_allocate_nothing) {
  const dmp::WeightFile file = load();
  const dmp::WeightFile other = dmp::WeightFile::load(std::string(DMP_TEST_DATA_DIR) + "/" +
                                                      GetParam() + "_seed8.uavw");
  constexpr int kStreams = 16;
  const std::vector<float> obs = dmp::test::uniformObservations(kStreams, 3);
  dmp::PolicyBatch a(file, kStreams), b(other, kStreams);
  std::vector<dmp::PolicyOutput> out(kStreams);
  AllocationWindow window;
  for (int t = 0; t < 400; ++t) {
    if (t % 37 == 0) a.reset(t % kStreams);
    a.step(obs.data(), out.data());
    if (t % 50 == 0) a.evaluate(obs.data(), out.data());
  }
  const bool kept = b.continueFrom(a);
  b.step(obs.data(), out.data());
  b.evaluate(obs.data(), out.data());
  const long allocations = window.stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(kept);
  EXPECT_TRUE(std::isfinite(out[0].value));
}

INSTANTIATE_TEST_SUITE_P(AllVariants, AllocationTest,
                         ::testing::Values("mlp", "lstm", "transformer", "dual_gate", "dual_sum",
                                           "dual_concat"));

TEST(AllocationGuards, test_counter_sees_a_heap_allocation) {
  AllocationWindow window;
  auto* p = new std::vector<float>(100);
  const long allocations = window.stop();
  delete p;
  EXPECT_GE(allocations, 2);  // the vector object and its buffer
}

TEST(AllocationGuardsDeathTest, test_eigen_guard_aborts_on_a_dynamic_matrix) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXf m(64, 64);
        m.setZero();
      },
      "heap allocation is forbidden");
}

}  // namespace
