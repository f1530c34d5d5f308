#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include <cmath>

#include <uavnav/policy_announce.hpp>

#include "uav_nav_lcm/announce_receiver.hpp"

namespace {

using uav_nav_lcm::AnnounceReceiver;
using uav_nav_lcm::Key;

const Key kKey(32, 0x33);
const std::string kChannel = "T_POLICY";

std::vector<uint8_t> announce(int32_t version, int64_t session, int32_t default_quota,
                              std::vector<int64_t> ids, std::vector<int32_t> quotas,
                              const Key& key = kKey, int16_t stage = 0, double goal_radius_m = 0.0,
                              double mover_speed_mps = -1.0) {
  uavnav::policy_announce m;
  m.schema_version = 1;
  m.version = version;
  for (int i = 0; i < 32; ++i) m.sha256[i] = static_cast<uint8_t>(i);
  m.path = "/tmp/policy_" + std::to_string(version) + ".uavw";
  m.training_step = 2048 * version;
  m.default_quota = default_quota;
  m.n_quotas = static_cast<int16_t>(ids.size());
  m.producer_ids = ids;
  m.step_quotas = quotas;
  m.blob_size = 0;
  m.blob_pieces = 0;
  m.curriculum_stage = stage;
  m.goal_radius_m = goal_radius_m;
  m.mover_speed_mps = mover_speed_mps;
  std::vector<uint8_t> payload(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(payload.data(), 0, static_cast<int>(payload.size()));
  return uav_nav_lcm::seal(key, kChannel, session, payload);
}

TEST(AnnounceReceiver, test_reports_own_quota_or_default_and_announce_fields) {
  AnnounceReceiver mine(kKey, kChannel, 7);
  AnnounceReceiver other(kKey, kChannel, 8);
  const auto msg = announce(3, 99, 100, {5, 7}, {300, 700});
  const auto a = mine.handle(msg.data(), msg.size());
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->quota, 700);
  EXPECT_EQ(a->version, 3);
  EXPECT_EQ(a->session_id, 99);
  EXPECT_EQ(a->path, "/tmp/policy_3.uavw");
  EXPECT_EQ(a->training_step, 6144);
  EXPECT_EQ(a->sha256[31], 31);
  const auto b = other.handle(msg.data(), msg.size());
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->quota, 100);
  EXPECT_EQ(mine.latest()->version, 3);
}

TEST(AnnounceReceiver, test_counts_and_ignores_bad_tag_garbage_and_older_versions) {
  AnnounceReceiver rx(kKey, kChannel, 1);
  const auto forged = announce(9, 1, 5, {}, {}, Key(32, 0x44));
  std::string why;
  EXPECT_FALSE(rx.handle(forged.data(), forged.size(), &why).has_value());
  EXPECT_NE(why.find("HMAC"), std::string::npos);
  const std::vector<uint8_t> garbage(64, 0xee);
  EXPECT_FALSE(rx.handle(garbage.data(), garbage.size()).has_value());
  const auto v2 = announce(2, 1, 5, {}, {});
  const auto v1 = announce(1, 1, 5, {}, {});
  EXPECT_TRUE(rx.handle(v2.data(), v2.size()).has_value());
  EXPECT_FALSE(rx.handle(v1.data(), v1.size()).has_value());
  const auto new_session_v0 = announce(0, 2, 5, {}, {});
  EXPECT_TRUE(rx.handle(new_session_v0.data(), new_session_v0.size()).has_value());
  const auto k = rx.counters();
  EXPECT_EQ(k.bad_tag, 1);
  EXPECT_EQ(k.decode_failures, 1);
  EXPECT_EQ(k.older, 1);
  EXPECT_EQ(k.accepted, 2);
  EXPECT_EQ(rx.latest()->session_id, 2);
}

TEST(AnnounceReceiver, test_curriculum_stage_is_carried_and_a_radius_out_of_range_is_refused) {
  AnnounceReceiver rx(kKey, kChannel, 1);
  const auto ok = announce(4, 1, 5, {}, {}, kKey, 2, 0.6);
  const auto a = rx.handle(ok.data(), ok.size());
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->curriculum_stage, 2);
  EXPECT_DOUBLE_EQ(a->goal_radius_m, 0.6);
  for (const double bad : {-1.0, 6.0, std::nan("")}) {
    const auto msg = announce(5, 1, 5, {}, {}, kKey, 1, bad);
    std::string why;
    EXPECT_FALSE(rx.handle(msg.data(), msg.size(), &why).has_value()) << bad;
    EXPECT_NE(why.find("out of range"), std::string::npos) << why;
  }
  EXPECT_EQ(rx.latest()->version, 4);  // the refused announces changed nothing
}

TEST(AnnounceReceiver, test_mover_speed_is_carried_and_out_of_range_is_refused) {
  AnnounceReceiver rx(kKey, kChannel, 1);
  const auto own = announce(1, 1, 5, {}, {});
  EXPECT_DOUBLE_EQ(rx.handle(own.data(), own.size())->mover_speed_mps, -1.0);
  const auto ok = announce(4, 1, 5, {}, {}, kKey, 2, 0.0, 0.5);
  const auto a = rx.handle(ok.data(), ok.size());
  ASSERT_TRUE(a.has_value());
  EXPECT_DOUBLE_EQ(a->mover_speed_mps, 0.5);
  for (const double bad : {3.5, std::nan(""), std::numeric_limits<double>::infinity()}) {
    const auto msg = announce(5, 1, 5, {}, {}, kKey, 1, 0.0, bad);
    std::string why;
    EXPECT_FALSE(rx.handle(msg.data(), msg.size(), &why).has_value()) << bad;
    EXPECT_NE(why.find("mover speed"), std::string::npos) << why;
  }
  EXPECT_EQ(rx.latest()->version, 4);
}

TEST(QuotaGate, test_quota_counts_per_version_and_grows_only_within_a_version) {
  uav_nav_lcm::QuotaGate gate;
  EXPECT_EQ(gate.remaining(), 0);
  uav_nav_lcm::AnnounceInfo a;
  a.session_id = 1;
  a.version = 0;
  a.quota = 100;
  EXPECT_TRUE(gate.onAnnounce(a));
  gate.consume(60);
  EXPECT_EQ(gate.remaining(), 40);
  EXPECT_FALSE(gate.onAnnounce(a));  // repeated announce: same count
  EXPECT_EQ(gate.remaining(), 40);
  a.quota = 150;  // top-up of the same version
  EXPECT_FALSE(gate.onAnnounce(a));
  EXPECT_EQ(gate.remaining(), 90);
  a.quota = 10;  // a smaller repeat does not take steps back
  gate.onAnnounce(a);
  EXPECT_EQ(gate.remaining(), 90);
  a.version = 1;
  a.quota = 50;
  EXPECT_TRUE(gate.onAnnounce(a));
  EXPECT_EQ(gate.remaining(), 50);
  EXPECT_EQ(gate.version(), 1);
}

}  // namespace
