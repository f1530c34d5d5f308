// The one list behind /diagnostics and the shutdown summary, and the status's level and message
// (src/node/diagnostic_fields.hpp).
#include "diagnostic_fields.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace dual_memory_policy {
namespace node {
namespace {

TEST(DiagnosticFields, test_fields_keep_their_order_and_format) {
  DiagnosticFields f;
  f.text("mode", "explore");
  f.flag("enabled", true);
  f.counter("steps", uint64_t{12});
  f.number("stream_version", -1);
  ASSERT_EQ(f.fields().size(), 4u);
  EXPECT_EQ(f.fields()[0].key, "mode");
  EXPECT_EQ(f.fields()[1].value, "true");
  EXPECT_EQ(f.fields()[2].value, "12");
  EXPECT_TRUE(f.fields()[2].counter);
  EXPECT_EQ(f.fields()[3].value, "-1");
  EXPECT_FALSE(f.fields()[3].counter);
}

TEST(DiagnosticFields, test_summary_lists_exactly_the_counters) {
  DiagnosticFields f;
  f.text("mode", "deterministic");
  f.counter("steps", 3);
  f.number("last_value", 0.5);
  f.counter("swaps", 1);
  EXPECT_EQ(f.counterSummary(), "steps 3, swaps 1");
  EXPECT_EQ(DiagnosticFields().counterSummary(), "");
}

TEST(Health, test_non_finite_output_is_an_error_silence_and_overruns_warnings) {
  EXPECT_EQ(healthLevel(Health{}), HealthLevel::kOk);
  EXPECT_EQ(healthLevel(Health{true, false, false, false}), HealthLevel::kOk)
      << "withholding at the quota is normal";
  EXPECT_EQ(healthLevel(Health{false, true, false, false}), HealthLevel::kWarn);
  EXPECT_EQ(healthLevel(Health{false, false, false, true}), HealthLevel::kWarn);
  EXPECT_EQ(healthLevel(Health{false, true, true, true}), HealthLevel::kError);
}

TEST(Health, test_status_message_names_mode_version_and_each_finding) {
  EXPECT_EQ(statusMessage("deterministic", false, 0, Health{}), "deterministic, disabled, version 0");
  EXPECT_EQ(statusMessage("explore", true, 7, Health{true, true, true, true}),
            "explore, enabled, version 7, step quota used: waiting for the trainer's next "
            "version, sensors silent: zero setpoints, non-finite network output, latency overruns");
}

}  // namespace
}  // namespace node
}  // namespace dual_memory_policy
