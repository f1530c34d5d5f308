// Sensor silence (src/node/sensor_watch.hpp).
#include "sensor_watch.hpp"

#include <gtest/gtest.h>

namespace dual_memory_policy {
namespace node {
namespace {

constexpr int64_t kMs = 1000000;

TEST(SensorWatch, test_sensors_never_received_are_silent) {
  SensorWatch w(0.25);
  EXPECT_EQ(w.silence(1000 * kMs), "no valid scan received yet");
  w.scanReceived(1000 * kMs);
  EXPECT_EQ(w.silence(1000 * kMs), "no valid odometry received yet");
  w.odometryReceived(1000 * kMs);
  EXPECT_EQ(w.silence(1000 * kMs), "");
}

TEST(SensorWatch, test_the_watchdog_waits_a_timeout_from_its_first_clocked_tick_for_the_first_sensors) {
  SensorWatch w(0.25);
  EXPECT_EQ(w.watchdog(0), "") << "no clock yet (sim time before the first /clock)";
  EXPECT_EQ(w.watchdog(50 * kMs), "");
  EXPECT_EQ(w.watchdog(300 * kMs), "") << "a lockstep clock that waits at 0.05 s never gets here";
  EXPECT_EQ(w.watchdog(301 * kMs), "no valid scan received yet");
  EXPECT_TRUE(w.silent());
  w.scanReceived(400 * kMs);
  EXPECT_EQ(w.watchdog(400 * kMs), "no valid odometry received yet");
  EXPECT_EQ(w.timeouts(), 1u);
}

TEST(SensorWatch, test_silence_after_the_timeout_names_the_sensor_and_its_age) {
  SensorWatch w(0.25);
  w.scanReceived(1000 * kMs);
  w.odometryReceived(1200 * kMs);
  EXPECT_EQ(w.silence(1240 * kMs), "");
  EXPECT_EQ(w.silence(1300 * kMs), "no valid scan for 0.30 s");
  w.scanReceived(1300 * kMs);
  EXPECT_EQ(w.silence(1500 * kMs), "no valid odometry for 0.30 s");
}

TEST(SensorWatch, test_watchdog_counts_one_timeout_per_silence) {
  SensorWatch w(0.25);
  w.scanReceived(1000 * kMs);
  w.odometryReceived(1000 * kMs);
  EXPECT_EQ(w.watchdog(1100 * kMs), "");
  EXPECT_FALSE(w.silent());
  for (int64_t t = 1300; t < 1500; t += 50) EXPECT_NE(w.watchdog(t * kMs), "");
  EXPECT_TRUE(w.silent());
  EXPECT_EQ(w.timeouts(), 1u);
}

TEST(SensorWatch, test_first_answer_after_a_silence_resumes_then_answers_are_live) {
  SensorWatch w(0.25);
  w.scanReceived(1000 * kMs);
  w.odometryReceived(1000 * kMs);
  EXPECT_EQ(w.answering(1100 * kMs), SensorWatch::Answering::kLive);
  w.watchdog(1400 * kMs);
  EXPECT_EQ(w.answering(1400 * kMs), SensorWatch::Answering::kSilent);
  EXPECT_TRUE(w.silent()) << "a silent answer does not end the silence";
  w.scanReceived(1500 * kMs);
  w.odometryReceived(1500 * kMs);
  EXPECT_EQ(w.answering(1500 * kMs), SensorWatch::Answering::kResumed);
  EXPECT_FALSE(w.silent());
  EXPECT_EQ(w.answering(1510 * kMs), SensorWatch::Answering::kLive);
}

TEST(SensorWatch, test_silence_the_watchdog_never_saw_does_not_resume) {
  SensorWatch w(0.25);
  w.scanReceived(1000 * kMs);
  w.odometryReceived(1000 * kMs);
  EXPECT_EQ(w.answering(2000 * kMs), SensorWatch::Answering::kSilent);
  w.scanReceived(2000 * kMs);
  w.odometryReceived(2000 * kMs);
  EXPECT_EQ(w.answering(2000 * kMs), SensorWatch::Answering::kLive);
  EXPECT_EQ(w.timeouts(), 0u);
}

}  // namespace
}  // namespace node
}  // namespace dual_memory_policy
