// EpisodeSchedule: the layout round robin and the seed sequence that BatchSimulator and
// uav_sim_node share.
#include "uav_sim/batch_simulator.hpp"
#include "uav_sim/episode_schedule.hpp"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>

using namespace uav_sim;

TEST(EpisodeSchedule, StreamIOfNCyclesTheLayoutsFromIAndStridesTheSeedsByN) {
  EpisodeSchedule s({0, 7, 103}, 100, 1, 4);
  const int layouts[] = {7, 103, 0, 7, 103};
  for (uint64_t k = 0; k < 5; ++k) {
    const EpisodeSpec e = s.next();
    EXPECT_EQ(e.layout_id, layouts[k]) << "episode " << k;
    EXPECT_EQ(e.seed, 100 + 1 + 4 * k) << "episode " << k;
  }
  EXPECT_EQ(s.episodesStarted(), 5u);
}

TEST(EpisodeSchedule, NStreamsCoverEverySeedOnce) {
  std::set<uint64_t> seeds;
  for (uint64_t i = 0; i < 3; ++i) {
    EpisodeSchedule s({2}, 10, i, 3);
    for (int k = 0; k < 4; ++k) EXPECT_TRUE(seeds.insert(s.next().seed).second);
  }
  EXPECT_EQ(seeds.size(), 12u);
  EXPECT_EQ(*seeds.begin(), 10u);
  EXPECT_EQ(*seeds.rbegin(), 21u);
}

TEST(EpisodeSchedule, RefusesNoLayoutsInvalidLayoutsAndStreamsOutOfRange) {
  EXPECT_THROW(EpisodeSchedule({}, 1, 0, 1), std::invalid_argument);
  EXPECT_THROW(EpisodeSchedule({0, 42}, 1, 0, 1), std::invalid_argument);
  EXPECT_THROW(EpisodeSchedule({0}, 1, 2, 2), std::invalid_argument);
  EXPECT_THROW(EpisodeSchedule({0}, 1, 0, 0), std::invalid_argument);
}

TEST(EpisodeSchedule, TheBatchSimulatorsEnvsFollowIt) {
  const int n = 3;
  BatchSimulator batch(SimConfig{}, n, {1, 8, 103}, 555);
  for (int i = 0; i < n; ++i) {
    EpisodeSchedule s({1, 8, 103}, 555, static_cast<uint64_t>(i), n);
    const EpisodeSpec e = s.next();
    EXPECT_EQ(batch.env(i).episode().layout_id, e.layout_id);
    EXPECT_EQ(batch.env(i).episode().seed, e.seed);
  }
  EXPECT_THROW(BatchSimulator(SimConfig{}, 2, {}, 1), std::invalid_argument);
}
