#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "uav_nav_lcm/envelope.hpp"

namespace {

using uav_nav_lcm::Key;

Key testKey() { return Key(32, 0x5a); }

std::vector<uint8_t> bytesOf(const std::string& s) { return {s.begin(), s.end()}; }

std::string writeTemp(const std::string& text) {
  char name[] = "/tmp/uav_nav_lcm_keyXXXXXX";
  const int fd = mkstemp(name);
  EXPECT_GE(fd, 0);
  std::ofstream(name) << text;
  return name;
}

TEST(Envelope, test_tag_equals_hmac_sha256_reference_vector) {
  // RFC 4231 test case 2 (key "Jefe") spread over channel | session | payload: HMAC input is
  // their concatenation, and the 8 session bytes are big-endian.
  const Key key = bytesOf("Jefe");
  const std::string data = "what do ya want for nothing?";
  int64_t session = 0;
  for (int i = 0; i < 8; ++i) session = (session << 8) | static_cast<uint8_t>(data[4 + static_cast<std::size_t>(i)]);
  const std::vector<uint8_t> payload = bytesOf(data.substr(12));
  const auto tag = uav_nav_lcm::envelopeTag(key, data.substr(0, 4), session, payload.data(), payload.size());
  EXPECT_EQ(uav_nav_lcm::toHex(tag.data(), tag.size()),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
}

TEST(Envelope, test_seal_then_open_returns_payload_and_session) {
  const std::vector<uint8_t> payload = bytesOf("hello chunk");
  const auto msg = uav_nav_lcm::seal(testKey(), "T_ROLLOUT", -42, payload);
  const auto opened = uav_nav_lcm::openEnvelope(testKey(), "T_ROLLOUT", msg.data(), msg.size());
  ASSERT_EQ(opened.status, uav_nav_lcm::OpenStatus::kOk) << opened.error;
  EXPECT_EQ(opened.session_id, -42);
  EXPECT_EQ(opened.payload, payload);
}

TEST(Envelope, test_open_reports_bad_tag_for_flipped_payload_bit_other_channel_or_key) {
  const auto msg = uav_nav_lcm::seal(testKey(), "T_ROLLOUT", 1, bytesOf("payload bytes"));
  auto flipped = msg;
  flipped[30] ^= 0x01;  // inside the payload
  EXPECT_EQ(uav_nav_lcm::openEnvelope(testKey(), "T_ROLLOUT", flipped.data(), flipped.size()).status,
            uav_nav_lcm::OpenStatus::kBadTag);
  EXPECT_EQ(uav_nav_lcm::openEnvelope(testKey(), "T_POLICY", msg.data(), msg.size()).status,
            uav_nav_lcm::OpenStatus::kBadTag);
  const auto other = uav_nav_lcm::openEnvelope(Key(32, 0x11), "T_ROLLOUT", msg.data(), msg.size());
  EXPECT_EQ(other.status, uav_nav_lcm::OpenStatus::kBadTag);
  EXPECT_NE(other.error.find("key id"), std::string::npos) << other.error;
}

TEST(Envelope, test_open_reports_decode_error_for_truncated_garbage_and_lying_length) {
  const auto msg = uav_nav_lcm::seal(testKey(), "C", 1, std::vector<uint8_t>(100, 7));
  EXPECT_EQ(uav_nav_lcm::openEnvelope(testKey(), "C", msg.data(), msg.size() - 1).status,
            uav_nav_lcm::OpenStatus::kDecodeError);
  const std::vector<uint8_t> garbage(200, 0xab);
  EXPECT_EQ(uav_nav_lcm::openEnvelope(testKey(), "C", garbage.data(), garbage.size()).status,
            uav_nav_lcm::OpenStatus::kDecodeError);
  auto lying = msg;
  lying[22] = 0x7f;  // payload_length's top byte: claims ~2 GB
  const auto r = uav_nav_lcm::openEnvelope(testKey(), "C", lying.data(), lying.size());
  EXPECT_EQ(r.status, uav_nav_lcm::OpenStatus::kDecodeError);
  EXPECT_NE(r.error.find("payload_length"), std::string::npos) << r.error;
}

TEST(Envelope, test_read_key_file_parses_hex_with_whitespace_and_rejects_short_or_non_hex) {
  const std::string good = writeTemp("00112233445566778899aabbccddeeff\n  0011\n");
  const Key key = uav_nav_lcm::readKeyFile(good);
  ASSERT_EQ(key.size(), 18u);
  EXPECT_EQ(key[1], 0x11);
  EXPECT_EQ(key[15], 0xff);
  const std::string short_key = writeTemp("0011");
  EXPECT_THROW(uav_nav_lcm::readKeyFile(short_key), std::runtime_error);
  const std::string not_hex = writeTemp("zz112233445566778899aabbccddeeff");
  EXPECT_THROW(uav_nav_lcm::readKeyFile(not_hex), std::runtime_error);
  EXPECT_THROW(uav_nav_lcm::readKeyFile("/nonexistent/key"), std::runtime_error);
  std::remove(good.c_str());
  std::remove(short_key.c_str());
  std::remove(not_hex.c_str());
}

TEST(Envelope, test_sha256_file_matches_known_digest_of_abc) {
  const std::string path = writeTemp("abc");
  const auto d = uav_nav_lcm::sha256File(path);
  EXPECT_EQ(uav_nav_lcm::toHex(d.data(), d.size()),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  std::remove(path.c_str());
}

}  // namespace
