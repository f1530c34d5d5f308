// The policy node's diagnostics as one list of key/value fields: the /diagnostics status carries
// every field, the shutdown summary the counters among them, so the two cannot drift apart; and
// the status's level and notes. No ROS headers (test/test_diagnostic_fields.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dual_memory_policy {
namespace node {

struct DiagnosticField {
  std::string key;
  std::string value;
  bool counter = false;  // also in the shutdown summary
};

class DiagnosticFields {
 public:
  void text(std::string key, std::string value) {
    fields_.push_back({std::move(key), std::move(value), false});
  }
  void flag(std::string key, bool value) { text(std::move(key), value ? "true" : "false"); }
  template <typename T>
  void number(std::string key, T value) {
    text(std::move(key), std::to_string(value));
  }
  template <typename T>
  void counter(std::string key, T value) {
    fields_.push_back({std::move(key), std::to_string(value), true});
  }

  const std::vector<DiagnosticField>& fields() const { return fields_; }
  // "steps 12, setpoints 11, ...": the counters, in the list's order.
  std::string counterSummary() const;

 private:
  std::vector<DiagnosticField> fields_;
};

// What the /diagnostics status says about the node's health.
struct Health {
  bool withholding = false;  // ~stream: the step quota is used up
  bool silent = false;       // sensors silent: zero setpoints
  bool nonfinite = false;    // a non-finite output since the last report
  bool overruns = false;     // latency overruns in the window
};
enum class HealthLevel { kOk, kWarn, kError };
// ERROR for a non-finite output, WARN for silence or overruns (withholding is normal), else OK.
HealthLevel healthLevel(const Health& h);
// "explore, enabled, version 3, sensors silent: zero setpoints": the status's message.
std::string statusMessage(const char* mode, bool enabled, uint64_t policy_version,
                          const Health& h);

}  // namespace node
}  // namespace dual_memory_policy
