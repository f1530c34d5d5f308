// Matching scans with the odometry and episode message of their stamp (src/node/scan_sync.hpp).
#include "scan_sync.hpp"

#include <gtest/gtest.h>

namespace dual_memory_policy {
namespace node {
namespace {

EpisodeMessage episodeAt(int64_t stamp_ns, uint32_t id, uint32_t step) {
  EpisodeMessage m;
  m.stamp_ns = stamp_ns;
  m.info = EpisodeInfo{id, step, false};
  m.goal_map_m = Eigen::Vector3d(static_cast<double>(step), 0.0, 0.0);
  return m;
}

TEST(ScanSync, test_no_scan_is_answered_before_odometry) {
  ScanSync sync(false);
  EXPECT_FALSE(sync.scanArrived(100));
  EXPECT_FALSE(sync.takeReady());
  sync.odometryArrived(50);
  EXPECT_TRUE(sync.takeReady());
  EXPECT_FALSE(sync.takeReady()) << "a scan is answered once";
}

TEST(ScanSync, test_real_vehicle_scans_are_answered_at_once_with_older_odometry) {
  ScanSync sync(false);
  sync.odometryArrived(90);
  for (int64_t t = 100; t < 110; ++t) {
    EXPECT_FALSE(sync.scanArrived(t));
    EXPECT_TRUE(sync.takeReady());
    sync.odometryArrived(t + 3);  // never the scan's stamp
  }
  EXPECT_EQ(sync.unsynced(), 0u);
}

TEST(ScanSync, test_once_stamps_are_alike_a_scan_waits_for_odometry_of_its_stamp) {
  ScanSync sync(false);
  sync.odometryArrived(100);
  sync.scanArrived(100);  // same stamp: the simulator
  EXPECT_TRUE(sync.takeReady());
  sync.scanArrived(200);  // its odometry travels on another connection and comes later
  EXPECT_FALSE(sync.takeReady());
  sync.odometryArrived(200);
  EXPECT_TRUE(sync.takeReady());
}

TEST(ScanSync, test_a_live_episode_topic_makes_the_scan_wait_for_its_episode_message) {
  ScanSync sync(false);
  sync.episodeArrived(episodeAt(100, 1, 0));
  sync.odometryArrived(200);
  sync.scanArrived(200);
  EXPECT_FALSE(sync.takeReady()) << "the newest episode message is older than the scan";
  sync.episodeArrived(episodeAt(200, 1, 1));
  EXPECT_TRUE(sync.takeReady());
}

TEST(ScanSync, test_streaming_waits_for_the_first_episode_message) {
  ScanSync sync(true);
  sync.odometryArrived(100);
  sync.scanArrived(100);
  EXPECT_FALSE(sync.takeReady());
  sync.episodeArrived(episodeAt(100, 1, 0));
  EXPECT_TRUE(sync.takeReady());
}

TEST(ScanSync, test_newer_scan_makes_the_waiting_one_unsynced_but_a_republished_one_does_not) {
  ScanSync sync(false);
  sync.odometryArrived(100);
  sync.scanArrived(100);
  ASSERT_TRUE(sync.takeReady());
  sync.scanArrived(200);  // waits for odometry 200, which never comes
  EXPECT_FALSE(sync.takeReady());
  EXPECT_FALSE(sync.scanArrived(200)) << "the simulator republishing the waiting scan";
  EXPECT_TRUE(sync.scanArrived(300));
  EXPECT_EQ(sync.unsynced(), 1u);
  EXPECT_FALSE(sync.takeReady()) << "the new scan waits for its own odometry";
  sync.odometryArrived(300);
  EXPECT_TRUE(sync.takeReady());
  EXPECT_FALSE(sync.scanArrived(400)) << "nothing was pending: not unsynced";
}

TEST(ScanSync, test_episode_for_a_stamp_is_the_exact_message_else_the_newest) {
  ScanSync sync(false);
  EXPECT_EQ(sync.episodeFor(100), nullptr);
  for (uint32_t s = 0; s < 5; ++s) sync.episodeArrived(episodeAt(100 * (s + 1), 1, s));
  ASSERT_NE(sync.episodeFor(300), nullptr);
  EXPECT_EQ(sync.episodeFor(300)->info.step, 2u);
  EXPECT_DOUBLE_EQ(sync.episodeFor(300)->goal_map_m.x(), 2.0);
  EXPECT_EQ(sync.episodeFor(999)->info.step, 4u);
  ASSERT_NE(sync.exactEpisode(200), nullptr);
  EXPECT_EQ(sync.exactEpisode(200)->info.step, 1u);
  EXPECT_EQ(sync.exactEpisode(999), nullptr);
}

TEST(ScanSync, test_episode_ring_keeps_the_last_eight_messages) {
  ScanSync sync(false);
  for (uint32_t s = 0; s < 10; ++s) sync.episodeArrived(episodeAt(100 * (s + 1), 1, s));
  EXPECT_EQ(sync.exactEpisode(200), nullptr);
  ASSERT_NE(sync.exactEpisode(300), nullptr);
  EXPECT_EQ(sync.episodeFor(200)->info.step, 9u) << "forgotten: the newest stands in";
}

}  // namespace
}  // namespace node
}  // namespace dual_memory_policy
