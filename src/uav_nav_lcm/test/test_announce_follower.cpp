#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <uavnav/policy_announce.hpp>

#include "uav_nav_lcm/announce_follower.hpp"
#include "uav_nav_lcm/sealed_publisher.hpp"

namespace {

using uav_nav_lcm::AnnounceFollower;
using uav_nav_lcm::AnnounceInfo;

const std::string kUrl = "udpm://239.255.76.67:7667?ttl=0";
const uav_nav_lcm::Key kKey(32, 0x44);

std::string channel() { return "FOLLOWTEST" + std::to_string(getpid()) + "_POLICY"; }

void publishAnnounce(lcm::LCM& tx, int32_t version, int32_t quota) {
  uavnav::policy_announce m;
  m.schema_version = uav_nav_lcm::kSchemaVersion;
  m.version = version;
  for (int i = 0; i < 32; ++i) m.sha256[i] = static_cast<uint8_t>(i);
  m.path = "/tmp/follow_" + std::to_string(version) + ".uavw";
  m.training_step = 0;
  m.default_quota = quota;
  m.n_quotas = 0;
  m.blob_size = 0;
  m.blob_pieces = 0;
  m.curriculum_stage = 0;
  m.goal_radius_m = 0.0;
  m.mover_speed_mps = -1.0;
  const std::vector<uint8_t> data = uav_nav_lcm::seal(kKey, channel(), 5, uav_nav_lcm::encodeMessage(m));
  tx.publish(channel(), data.data(), static_cast<unsigned int>(data.size()));
}

TEST(AnnounceFollower, test_wait_returns_nothing_without_an_announce_within_the_timeout) {
  AnnounceFollower f(kUrl, kKey, channel(), 1);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(f.waitForAnnounce(0.2).has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(200));
}

TEST(AnnounceFollower, test_wait_then_thread_deliver_every_accepted_announce_in_order) {
  lcm::LCM tx(kUrl);
  ASSERT_TRUE(tx.good());
  AnnounceFollower f(kUrl, kKey, channel(), 1);
  publishAnnounce(tx, 1, 100);
  const std::optional<AnnounceInfo> first = f.waitForAnnounce(5.0);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->version, 1);
  EXPECT_EQ(first->quota, 100);

  std::mutex m;
  std::condition_variable cv;
  std::vector<int32_t> versions;
  f.start([&](const AnnounceInfo& info) {
    std::lock_guard<std::mutex> lock(m);
    versions.push_back(info.version);
    cv.notify_all();
  });
  EXPECT_THROW(f.start([](const AnnounceInfo&) {}), std::logic_error);
  publishAnnounce(tx, 2, 200);
  {
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(5), [&] { return !versions.empty(); }));
  }
  f.stop();
  std::lock_guard<std::mutex> lock(m);
  ASSERT_EQ(versions.size(), 1u);
  EXPECT_EQ(versions[0], 2);
  EXPECT_EQ(f.latest()->quota, 200);
}

}  // namespace
