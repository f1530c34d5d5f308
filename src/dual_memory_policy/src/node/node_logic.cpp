#include "node_logic.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

namespace dual_memory_policy {
namespace node {

std::string scanGeometryError(int count, double angle_min_rad, double angle_increment_rad,
                              double range_min_m, double range_max_m) {
  char buf[160];
  if (count <= 0) return "no beams";
  if (!std::isfinite(angle_min_rad) || !std::isfinite(angle_increment_rad)) {
    std::snprintf(buf, sizeof(buf), "non-finite angles (angle_min %g, angle_increment %g)",
                  angle_min_rad, angle_increment_rad);
    return buf;
  }
  if (angle_increment_rad <= 0.0) {
    std::snprintf(buf, sizeof(buf), "angle_increment %g <= 0: beams out of order",
                  angle_increment_rad);
    return buf;
  }
  if (!std::isfinite(range_min_m) || !std::isfinite(range_max_m) || range_max_m <= range_min_m) {
    std::snprintf(buf, sizeof(buf), "bad range limits (range_min %g, range_max %g)", range_min_m,
                  range_max_m);
    return buf;
  }
  return "";
}

std::optional<VehicleView> vehicleFromOdometry(const Vector3& position_m,
                                               const Vector3& velocity_body_mps,
                                               const Quaternion& orientation) {
  auto finite = [](const Vector3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  const Eigen::Quaterniond q(orientation.w, orientation.x, orientation.y, orientation.z);
  const double norm = q.norm();
  if (!finite(position_m) || !finite(velocity_body_mps) || !std::isfinite(norm) || norm < 1e-6) {
    return std::nullopt;
  }
  VehicleView v;
  v.orientation = q.normalized();
  v.linear_velocity_body_mps = velocity_body_mps;
  v.position_m = position_m;
  return v;
}

bool EpisodeMemoryRule::needsReset(const std::optional<EpisodeInfo>& episode,
                                   int memory_steps) const {
  if (!started_ || memory_steps >= t_max_) return true;
  if (!episode) return false;
  if (!last_) return true;  // episode information just appeared: align the memory with it
  return episode->episode_id != last_->episode_id || episode->step == 0 || last_->done;
}

bool EpisodeMemoryRule::stepped(const std::optional<EpisodeInfo>& episode, bool was_reset) {
  was_reset = was_reset || forced_reset_;
  forced_reset_ = false;
  started_ = true;
  if (was_reset) {
    memory_start_step_ = episode ? episode->step : 0;
  } else if (episode && last_ && episode->step != last_->step + 1) {
    ++gaps_;
  }
  last_ = episode;
  return was_reset;
}

LatencyWindow::LatencyWindow(size_t capacity, double overrun_threshold_s)
    : ring_(std::max<size_t>(capacity, 1)),
      scratch_(ring_.size()),
      overrun_threshold_s_(overrun_threshold_s) {}

void LatencyWindow::add(double latency_s) noexcept {
  ring_[next_] = latency_s;
  next_ = (next_ + 1) % ring_.size();
  size_ = std::min(size_ + 1, ring_.size());
  ++total_samples_;
  if (latency_s > overrun_threshold_s_) ++total_overruns_;
}

LatencySummary LatencyWindow::summary() {
  LatencySummary s;
  s.samples = size_;
  s.total_samples = total_samples_;
  s.total_overruns = total_overruns_;
  if (size_ == 0) return s;
  std::copy(ring_.begin(), ring_.begin() + static_cast<std::ptrdiff_t>(size_), scratch_.begin());
  const auto end = scratch_.begin() + static_cast<std::ptrdiff_t>(size_);
  std::sort(scratch_.begin(), end);
  // Nearest rank: the smallest sample with at least p of the window at or below it.
  auto rank = [this](double p) {
    const size_t r = static_cast<size_t>(std::ceil(p * static_cast<double>(size_)));
    return scratch_[std::clamp<size_t>(r, 1, size_) - 1];
  };
  s.median_s = rank(0.5);
  s.p99_s = rank(0.99);
  s.max_s = scratch_[size_ - 1];
  s.window_overruns = static_cast<uint64_t>(
      end - std::upper_bound(scratch_.begin(), end, overrun_threshold_s_));
  return s;
}

uint64_t samplerSeed(uint64_t seed) {
  if (seed != 0) return seed;
  std::random_device rd;
  return (static_cast<uint64_t>(rd()) << 32) ^ rd();
}

bool allFinite(const Action& a) noexcept {
  return std::all_of(a.begin(), a.end(), [](float x) { return std::isfinite(x); });
}

std::string goalError(const std::string& frame_id, double x, double y, double z) {
  if (frame_id.empty()) return "no header.frame_id (the frame the goal is given in)";
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return "non-finite position";
  return "";
}

std::string actionScaleError(double scale, bool stream) {
  if (!(scale > 0.0 && scale <= 1.0)) {  // NaN fails too
    std::ostringstream s;
    s << "action_scale must be in (0, 1], got " << scale;
    return s.str();
  }
  if (stream && scale != 1.0) {
    return "action_scale must be 1 with ~stream: the trainer would learn from actions never flown";
  }
  return "";
}

Action scaledSetpoint(const Action& setpoint, double scale) noexcept {
  Action out;
  for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<float>(setpoint[i] * scale);
  return out;
}

bool stepAndRecord(Policy& policy, GaussianSampler* sampler, StepRecord& rec) {
  if (!rec.lstm_h_before.empty()) {
    Eigen::Map<Eigen::VectorXf>(rec.lstm_h_before.data(), rec.lstm_h_before.size()) =
        policy.lstmHidden();
    Eigen::Map<Eigen::VectorXf>(rec.lstm_c_before.data(), rec.lstm_c_before.size()) =
        policy.lstmCell();
  }
  const PolicyOutput out = policy.step(rec.obs);
  rec.mean = out.mean;
  rec.log_std = out.log_std;
  rec.value = out.value;
  rec.gate_mean = out.gate_mean;
  rec.u = sampler ? sampler->sample(out) : out.mean;
  rec.log_prob = gaussianLogProb(rec.u, out.mean, out.log_std);
  return allFinite(rec.u) && allFinite(out.log_std) && std::isfinite(out.value);
}

}  // namespace node
}  // namespace dual_memory_policy
