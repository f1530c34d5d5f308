// HMAC-SHA256 signed envelopes around every LCM message of the stack (docs/lcm_protocol.md).
// tag = HMAC-SHA256(key, channel || session_id as 8 bytes big-endian || payload), checked in
// constant time before any payload byte is decoded. OpenSSL does the cryptography.
// All functions are thread-safe (no shared state).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "uav_nav_lcm/hex.hpp"

namespace uav_nav_lcm {

constexpr int16_t kSchemaVersion = 1;
constexpr std::size_t kTagBytes = 32;
constexpr std::size_t kMinKeyBytes = 16;
constexpr const char* kDefaultPrefix = "UAVNAV_";
constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";

using Key = std::vector<uint8_t>;
using Digest = std::array<uint8_t, 32>;

inline std::string rolloutChannel(const std::string& prefix = kDefaultPrefix) { return prefix + "ROLLOUT"; }
inline std::string policyChannel(const std::string& prefix = kDefaultPrefix) { return prefix + "POLICY"; }
inline std::string statusChannel(const std::string& prefix = kDefaultPrefix) { return prefix + "STATUS"; }
// A fixed-weights producer's chunks: no trainer's rollout channel (those end in ROLLOUT) for any
// prefix, so they can never be trained on.
inline std::string fixedRolloutChannel(const std::string& prefix = kDefaultPrefix) { return prefix + "ROLLOUT_FIXED"; }

// The shared key from a text file of hex digits (whitespace ignored), at least kMinKeyBytes.
// Throws std::runtime_error naming the file and the fault.
Key readKeyFile(const std::string& path);

// Public fingerprint of a key: its SHA-256's first 4 bytes as a big-endian int32.
int32_t keyIdFor(const Key& key);

Digest sha256(const uint8_t* data, std::size_t size);
// SHA-256 of a whole file, as announced in policy_announce.sha256. Throws std::runtime_error.
Digest sha256File(const std::string& path);

Digest envelopeTag(const Key& key, const std::string& channel, int64_t session_id,
                   const uint8_t* payload, std::size_t payload_size);

// The encoded signed_envelope carrying payload, ready for lcm::LCM::publish on channel.
std::vector<uint8_t> seal(const Key& key, const std::string& channel, int64_t session_id,
                          const std::vector<uint8_t>& payload);

enum class OpenStatus { kOk, kDecodeError, kBadTag };

struct OpenedEnvelope {
  OpenStatus status = OpenStatus::kDecodeError;
  int64_t session_id = 0;
  std::vector<uint8_t> payload;
  std::string error;  // empty when status is kOk
};

// Decodes and verifies a message received on channel.
OpenedEnvelope openEnvelope(const Key& key, const std::string& channel, const void* data,
                            std::size_t size);

}  // namespace uav_nav_lcm
