// Lower-case hex of bytes (SHA-256 digests in announces, logs and error messages). Header-only:
// dual_memory_policy's core, which does not link this library, uses the same one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace uav_nav_lcm {

inline std::string toHex(const uint8_t* data, std::size_t size) {
  static const char* digits = "0123456789abcdef";
  std::string s(2 * size, '0');
  for (std::size_t i = 0; i < size; ++i) {
    s[2 * i] = digits[data[i] >> 4];
    s[2 * i + 1] = digits[data[i] & 15];
  }
  return s;
}

}  // namespace uav_nav_lcm
