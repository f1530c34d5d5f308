// Live weight swap: a model prepared on a loading thread is adopted between two steps, taking
// over the current model's memory, and the retired model is freed on the loading thread, never
// the stepping one.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <thread>
#include <vector>

#include "dual_memory_policy/policy_swap.hpp"
#include "policy_test_data.hpp"

namespace dmp = dual_memory_policy;

namespace {

using dmp::test::dataFile;
using dmp::test::uniformObservations;

bool sameOutput(const dmp::PolicyOutput& a, const dmp::PolicyOutput& b) {
  return a.mean == b.mean && a.log_std == b.log_std && a.value == b.value &&
         (a.gate_mean == b.gate_mean || (std::isnan(a.gate_mean) && std::isnan(b.gate_mean)));
}

TEST(PolicySwap, test_swap_mid_stream_continues_the_memory_with_the_new_model) {
  const std::vector<float> obs = uniformObservations(80, 4);
  dmp::PolicySwap swap(std::make_unique<dmp::Policy>(dmp::WeightFile::load(dataFile("dual_gate"))));
  dmp::Policy old_run(dmp::WeightFile::load(dataFile("dual_gate")));
  for (int t = 0; t < 50; ++t) {
    swap.current()->step(obs.data() + t * dmp::kObsDim);
    old_run.step(obs.data() + t * dmp::kObsDim);
  }
  EXPECT_FALSE(swap.adoptPending());  // nothing offered yet

  std::thread loader([&swap] {
    swap.offer(std::make_unique<dmp::Policy>(dmp::WeightFile::load(dataFile("dual_sum"))));
  });
  loader.join();
  ASSERT_TRUE(swap.adoptPending());
  EXPECT_TRUE(swap.keptMemory());
  EXPECT_EQ(swap.current()->config().fusion, dmp::Fusion::kSum);
  EXPECT_EQ(swap.current()->stepIndex(), 50);
  EXPECT_EQ(swap.adoptions(), 1u);

  dmp::Policy continued(dmp::WeightFile::load(dataFile("dual_sum")));
  ASSERT_TRUE(continued.continueFrom(old_run));
  dmp::Policy fresh(dmp::WeightFile::load(dataFile("dual_sum")));
  for (int t = 50; t < 80; ++t) {
    const float* o = obs.data() + t * dmp::kObsDim;
    const dmp::PolicyOutput got = swap.current()->step(o);
    EXPECT_TRUE(sameOutput(got, continued.step(o))) << "step " << t;
    EXPECT_FALSE(sameOutput(got, fresh.step(o))) << "step " << t;
  }
  EXPECT_FALSE(swap.adoptPending());
}

TEST(PolicySwap, test_offered_model_with_its_own_memory_takes_the_current_memory_instead) {
  const std::vector<float> obs = uniformObservations(10, 5);
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile("dual_gate"));
  dmp::PolicySwap swap(std::make_unique<dmp::Policy>(file));
  dmp::Policy no_swap(file);
  for (int t = 0; t < 5; ++t) {
    swap.current()->step(obs.data() + t * dmp::kObsDim);
    no_swap.step(obs.data() + t * dmp::kObsDim);
  }
  auto next = std::make_unique<dmp::Policy>(file);
  for (int t = 0; t < 3; ++t) next->step(obs.data() + t * dmp::kObsDim);  // dirty memory
  swap.offer(std::move(next));
  ASSERT_TRUE(swap.adoptPending());
  const dmp::PolicyOutput a = swap.current()->step(obs.data() + 9 * dmp::kObsDim);
  const dmp::PolicyOutput b = no_swap.step(obs.data() + 9 * dmp::kObsDim);
  EXPECT_NEAR(a.value, b.value, 1e-5f);
  for (int i = 0; i < dmp::kActDim; ++i) EXPECT_NEAR(a.mean[i], b.mean[i], 1e-5f);
  EXPECT_EQ(swap.current()->stepIndex(), 6);
}

TEST(PolicySwap, test_swap_to_another_memory_layout_starts_fresh) {
  const std::vector<float> obs = uniformObservations(10, 6);
  dmp::PolicySwap swap(std::make_unique<dmp::Policy>(dmp::WeightFile::load(dataFile("lstm"))));
  for (int t = 0; t < 5; ++t) swap.current()->step(obs.data() + t * dmp::kObsDim);
  swap.offer(std::make_unique<dmp::Policy>(dmp::WeightFile::load(dataFile("dual_gate"))));
  ASSERT_TRUE(swap.adoptPending());
  EXPECT_FALSE(swap.keptMemory());
  EXPECT_EQ(swap.current()->stepIndex(), 0);
}

// A model that records which thread destroys it.
struct Tracked {
  static std::atomic<int> live;
  static std::atomic<int> destroyed_on_stepper;
  static std::thread::id stepper;
  explicit Tracked(int id_in) : id(id_in) { ++live; }
  ~Tracked() {
    --live;
    if (std::this_thread::get_id() == stepper) ++destroyed_on_stepper;
  }
  bool continueFrom(const Tracked&) {
    continuations++;
    return true;
  }
  int id;
  int continuations = 0;
};
std::atomic<int> Tracked::live{0};
std::atomic<int> Tracked::destroyed_on_stepper{0};
std::thread::id Tracked::stepper;

TEST(ModelSwap, test_unadopted_offer_is_replaced_and_freed_by_the_loader) {
  Tracked::stepper = std::this_thread::get_id();
  Tracked::destroyed_on_stepper = 0;
  {
    dmp::ModelSwap<Tracked> swap(std::make_unique<Tracked>(0));
    std::thread loader([&swap] {
      swap.offer(std::make_unique<Tracked>(1));
      swap.offer(std::make_unique<Tracked>(2));  // 1 was never adopted: freed here
    });
    loader.join();
    EXPECT_EQ(Tracked::live, 2);
    ASSERT_TRUE(swap.adoptPending());
    EXPECT_EQ(swap.current()->id, 2);
    EXPECT_EQ(swap.current()->continuations, 1);
    EXPECT_EQ(Tracked::live, 2);  // 0 is retired, waiting for the loader
    std::thread collector([&swap] { swap.collectRetired(); });
    collector.join();
    EXPECT_EQ(Tracked::live, 1);
    EXPECT_EQ(Tracked::destroyed_on_stepper, 0);
  }
  EXPECT_EQ(Tracked::live, 0);
}

TEST(ModelSwap, test_adoption_waits_while_the_loader_has_not_collected) {
  Tracked::stepper = std::this_thread::get_id();
  Tracked::destroyed_on_stepper = 0;
  {
    dmp::ModelSwap<Tracked> swap(std::make_unique<Tracked>(0));
    swap.offer(std::make_unique<Tracked>(1));
    ASSERT_TRUE(swap.adoptPending());  // 0 -> retired slot
    // The loader publishes 2 without collecting first (as if it raced the adoption above).
    std::thread loader([&swap] { swap.offer(std::make_unique<Tracked>(2)); });
    loader.join();  // offer() collected 0, so 2 can be adopted and 1 retired
    ASSERT_TRUE(swap.adoptPending());
    EXPECT_EQ(swap.current()->id, 2);
    EXPECT_EQ(Tracked::live, 2);  // 2 current, 1 retired
    EXPECT_EQ(Tracked::destroyed_on_stepper, 0);
  }
  EXPECT_EQ(Tracked::live, 0);
}

TEST(ModelSwap, test_concurrent_offers_never_free_on_the_stepping_thread) {
  Tracked::stepper = std::this_thread::get_id();
  Tracked::destroyed_on_stepper = 0;
  constexpr int kOffers = 2000;
  {
    dmp::ModelSwap<Tracked> swap(std::make_unique<Tracked>(0));
    std::atomic<bool> done{false};
    std::thread loader([&] {
      for (int i = 1; i <= kOffers; ++i) swap.offer(std::make_unique<Tracked>(i));
      done = true;
    });
    int last_id = 0;
    uint64_t adopted = 0;
    while (!done || swap.adoptPending()) {
      if (swap.adoptPending()) ++adopted;
      EXPECT_GE(swap.current()->id, last_id);  // adoption order follows offer order
      last_id = swap.current()->id;
    }
    loader.join();
    EXPECT_EQ(Tracked::destroyed_on_stepper, 0);
    // The loader is gone: this thread takes its role, so collecting lets held models through.
    for (int round = 0; round < 3; ++round) {
      swap.collectRetired();
      swap.adoptPending();
    }
    EXPECT_EQ(swap.current()->id, kOffers);  // the last offer always wins
    EXPECT_GE(swap.adoptions(), 1u);
    EXPECT_EQ(Tracked::live, 1);  // everything but the current model has been freed
  }
  EXPECT_EQ(Tracked::live, 0);
}

}  // namespace
