#include "uav_nav_lcm/sealed_publisher.hpp"

namespace uav_nav_lcm {

SealedPublisher::SealedPublisher(lcm::LCM* lcm, Key key, std::string channel)
    : lcm_(lcm), key_(std::move(key)), channel_(std::move(channel)) {
  if (lcm_ == nullptr) throw std::invalid_argument("SealedPublisher: null lcm::LCM");
}

bool SealedPublisher::publish(int64_t session_id, const std::vector<uint8_t>& payload) {
  const std::vector<uint8_t> data = seal(key_, channel_, session_id, payload);
  const bool ok = lcm_->publish(channel_, data.data(), static_cast<unsigned int>(data.size())) == 0;
  ++(ok ? published_ : failures_);
  return ok;
}

}  // namespace uav_nav_lcm
