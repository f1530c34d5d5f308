#include "diagnostic_fields.hpp"

namespace dual_memory_policy {
namespace node {

std::string DiagnosticFields::counterSummary() const {
  std::string out;
  for (const DiagnosticField& f : fields_) {
    if (!f.counter) continue;
    if (!out.empty()) out += ", ";
    out += f.key + " " + f.value;
  }
  return out;
}

HealthLevel healthLevel(const Health& h) {
  if (h.nonfinite) return HealthLevel::kError;
  return h.silent || h.overruns ? HealthLevel::kWarn : HealthLevel::kOk;
}

std::string statusMessage(const char* mode, bool enabled, uint64_t policy_version,
                          const Health& h) {
  std::string message = std::string(mode) + (enabled ? ", enabled" : ", disabled") +
                        ", version " + std::to_string(policy_version);
  if (h.withholding) message += ", step quota used: waiting for the trainer's next version";
  if (h.silent) message += ", sensors silent: zero setpoints";
  if (h.nonfinite) message += ", non-finite network output";
  if (h.overruns) message += ", latency overruns";
  return message;
}

}  // namespace node
}  // namespace dual_memory_policy
