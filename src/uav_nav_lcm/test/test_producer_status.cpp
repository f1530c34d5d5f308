#include <gtest/gtest.h>

#include <chrono>
#include <climits>
#include <string>
#include <unistd.h>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <uavnav/producer_status.hpp>

#include "uav_nav_lcm/producer_status.hpp"

namespace {

using uav_nav_lcm::QuotaWait;
using uav_nav_lcm::StatusReporter;
using Clock = StatusReporter::Clock;

struct Sent {
  std::vector<uavnav::producer_status> msgs;
  std::vector<int64_t> sessions;
  StatusReporter::Sink sink() {
    return [this](const uavnav::producer_status& m, int64_t session) {
      msgs.push_back(m);
      sessions.push_back(session);
    };
  }
};

QuotaWait waitAt(int64_t steps, int32_t quota = 1056) { return QuotaWait{41, 3, quota, steps, 32}; }

TEST(StatusReporter, test_a_new_wait_is_sent_at_once_with_its_fields_then_repeated_each_period) {
  Sent out;
  StatusReporter r(7, 99, out.sink(), 0.5);
  const Clock::time_point t0 = Clock::now();
  r.waiting(waitAt(1060), t0);
  ASSERT_EQ(out.msgs.size(), 1u);
  const uavnav::producer_status& m = out.msgs[0];
  EXPECT_EQ(m.schema_version, 1);
  EXPECT_EQ(m.producer_id, 7);
  EXPECT_EQ(m.run_id, 99);
  EXPECT_EQ(m.policy_version, 3);
  EXPECT_EQ(m.quota, 1056);
  EXPECT_EQ(m.steps, 1060);
  EXPECT_EQ(m.last_sequence, 32);
  EXPECT_EQ(out.sessions[0], 41);
  r.waiting(waitAt(1060), t0 + std::chrono::milliseconds(499));
  EXPECT_EQ(out.msgs.size(), 1u);
  r.waiting(waitAt(1060), t0 + std::chrono::milliseconds(500));
  EXPECT_EQ(out.msgs.size(), 2u);
  r.waiting(waitAt(1060), t0 + std::chrono::milliseconds(700));
  EXPECT_EQ(out.msgs.size(), 2u);
  EXPECT_EQ(r.sent(), 2);
}

TEST(StatusReporter, test_a_changed_wait_or_a_wait_after_stepping_is_sent_without_delay) {
  Sent out;
  StatusReporter r(7, 99, out.sink(), 10.0);
  const Clock::time_point t0 = Clock::now();
  r.waiting(waitAt(1060), t0);
  r.waiting(waitAt(1200, 1200), t0 + std::chrono::milliseconds(1));  // topped up, used again
  ASSERT_EQ(out.msgs.size(), 2u);
  EXPECT_EQ(out.msgs[1].steps, 1200);
  EXPECT_EQ(out.msgs[1].quota, 1200);
  r.stepping();
  r.waiting(waitAt(1200, 1200), t0 + std::chrono::milliseconds(2));  // same numbers, a new wait
  EXPECT_EQ(out.msgs.size(), 3u);
}

TEST(StatusReporter, test_rejects_an_empty_sink_and_a_period_that_is_not_positive) {
  EXPECT_THROW(StatusReporter(1, 1, StatusReporter::Sink{}), std::invalid_argument);
  Sent out;
  EXPECT_THROW(StatusReporter(1, 1, out.sink(), 0.0), std::invalid_argument);
  EXPECT_THROW(uav_nav_lcm::statusSink(nullptr), std::invalid_argument);
}

TEST(QuotaWait, test_wait_names_the_gates_session_version_largest_quota_and_steps_used) {
  uav_nav_lcm::QuotaGate gate;
  uav_nav_lcm::AnnounceInfo info;
  info.session_id = 41;
  info.version = 3;
  info.quota = 1000;
  gate.onAnnounce(info);
  info.quota = 1056;  // a repeated announce raises the quota
  gate.onAnnounce(info);
  gate.consume(1060);
  EXPECT_EQ(uav_nav_lcm::quotaWait(gate, 32), waitAt(1060, 1056));
}

TEST(QuotaWait, test_quota_beyond_int32_is_reported_as_int32_max) {
  uav_nav_lcm::QuotaGate gate;
  uav_nav_lcm::AnnounceInfo info;
  info.quota = INT32_MAX;
  gate.onAnnounce(info);
  gate.consume(5);
  const QuotaWait w = uav_nav_lcm::quotaWait(gate, -1);
  EXPECT_EQ(w.quota, INT32_MAX);
  EXPECT_EQ(w.steps, 5);
  EXPECT_EQ(w.last_sequence, -1);
}

// Through a real LCM socket: the status arrives sealed for the waiting version's session.
TEST(StatusReporter, test_status_sent_over_lcm_opens_with_the_key_and_decodes) {
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const std::string channel = "STATUSTEST" + std::to_string(getpid()) + "_STATUS";
  const uav_nav_lcm::Key key(32, 0x5a);
  lcm::LCM tx(url), rx(url);
  ASSERT_TRUE(tx.good() && rx.good());
  std::vector<std::vector<uint8_t>> got;
  struct Handler {
    std::vector<std::vector<uint8_t>>* got;
    void on(const lcm::ReceiveBuffer* rb, const std::string&) {
      const auto* p = static_cast<const uint8_t*>(rb->data);
      got->emplace_back(p, p + rb->data_size);
    }
  } handler{&got};
  rx.subscribe(channel, &Handler::on, &handler);
  uav_nav_lcm::SealedPublisher pub(&tx, key, channel);
  StatusReporter r(5, 1234, uav_nav_lcm::statusSink(&pub));
  r.waiting(QuotaWait{777, 9, 528, 530, 16});
  for (int i = 0; i < 40 && got.empty(); ++i) rx.handleTimeout(50);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(pub.published(), 1);
  const uav_nav_lcm::OpenedEnvelope env = uav_nav_lcm::openEnvelope(key, channel, got[0].data(), got[0].size());
  ASSERT_EQ(env.status, uav_nav_lcm::OpenStatus::kOk) << env.error;
  EXPECT_EQ(env.session_id, 777);
  uavnav::producer_status m;
  ASSERT_EQ(m.decode(env.payload.data(), 0, static_cast<int>(env.payload.size())),
            static_cast<int>(env.payload.size()));
  EXPECT_EQ(m.producer_id, 5);
  EXPECT_EQ(m.run_id, 1234);
  EXPECT_EQ(m.policy_version, 9);
  EXPECT_EQ(m.steps, 530);
  EXPECT_EQ(m.last_sequence, 16);
}

}  // namespace
