#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include <uavnav/policy_blob_piece.hpp>

#include "uav_nav_lcm/blob_assembler.hpp"

namespace {

using uav_nav_lcm::AnnounceInfo;
using uav_nav_lcm::BlobAssembler;
using uav_nav_lcm::Key;
using uav_nav_lcm::kMaxBlobPieceBytes;

const Key kKey(32, 0x44);
const std::string kChannel = "T_BLOB";

std::vector<uint8_t> fileBytes(std::size_t n, uint8_t seed) {
  std::vector<uint8_t> b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<uint8_t>(seed + i * 7);
  return b;
}

std::vector<uint8_t> piece(const std::vector<uint8_t>& file, int32_t version, int16_t index, int16_t count,
                           int64_t session, const Key& key = kKey) {
  uavnav::policy_blob_piece m;
  m.schema_version = 1;
  m.version = version;
  m.index = index;
  m.count = count;
  std::size_t begin = static_cast<std::size_t>(index) * kMaxBlobPieceBytes;
  if (begin >= file.size()) begin = 0;  // an index past the file (a forged piece) carries some bytes anyway
  const std::size_t end = std::min(file.size(), begin + kMaxBlobPieceBytes);
  m.data.assign(file.begin() + static_cast<long>(begin), file.begin() + static_cast<long>(end));
  m.length = static_cast<int32_t>(m.data.size());
  std::vector<uint8_t> payload(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(payload.data(), 0, static_cast<int>(payload.size()));
  return uav_nav_lcm::seal(key, kChannel, session, payload);
}

int16_t pieceCount(const std::vector<uint8_t>& file) {
  return static_cast<int16_t>((file.size() + kMaxBlobPieceBytes - 1) / kMaxBlobPieceBytes);
}

AnnounceInfo announceOf(const std::vector<uint8_t>& file, int32_t version, int64_t session) {
  AnnounceInfo info;
  info.session_id = session;
  info.version = version;
  info.sha256 = uav_nav_lcm::sha256(file.data(), file.size());
  info.path = "/not/on/this/host.uavw";
  info.blob_size = static_cast<int32_t>(file.size());
  info.blob_pieces = pieceCount(file);
  return info;
}

TEST(BlobAssembler, test_pieces_in_any_order_with_repeats_give_the_file_once_all_are_in) {
  const auto file = fileBytes(3 * kMaxBlobPieceBytes + 1000, 1);
  const int16_t n = pieceCount(file);
  ASSERT_EQ(n, 4);
  std::vector<int16_t> order = {2, 0, 2, 3};
  BlobAssembler a(kKey, kChannel);
  for (int16_t i : order) {
    const auto msg = piece(file, 5, i, n, 77);
    ASSERT_TRUE(a.handle(msg.data(), msg.size()));
  }
  EXPECT_EQ(a.bytesFor(announceOf(file, 5, 77)), nullptr);  // piece 1 missing
  const auto last = piece(file, 5, 1, n, 77);
  ASSERT_TRUE(a.handle(last.data(), last.size()));
  const auto bytes = a.bytesFor(announceOf(file, 5, 77));
  ASSERT_NE(bytes, nullptr);
  EXPECT_EQ(*bytes, file);
  EXPECT_EQ(a.bytesFor(announceOf(file, 5, 77)), bytes);  // kept for the announce's repeats
  EXPECT_EQ(a.bytesFor(announceOf(file, 5, 78)), nullptr);  // another session's announce
  EXPECT_EQ(a.counters().assembled, 1);
  EXPECT_EQ(a.counters().pieces, 5);
}

TEST(BlobAssembler, test_a_newer_version_replaces_the_pieces_and_an_older_one_is_refused) {
  const auto v1 = fileBytes(2 * kMaxBlobPieceBytes, 1);
  const auto v2 = fileBytes(kMaxBlobPieceBytes + 5, 9);
  BlobAssembler a(kKey, kChannel);
  const auto p = piece(v1, 1, 0, 2, 7);
  ASSERT_TRUE(a.handle(p.data(), p.size()));
  for (int16_t i = 0; i < 2; ++i) {
    const auto q = piece(v2, 2, i, 2, 7);
    ASSERT_TRUE(a.handle(q.data(), q.size()));
  }
  const auto old = piece(v1, 1, 1, 2, 7);
  std::string error;
  EXPECT_FALSE(a.handle(old.data(), old.size(), &error));
  EXPECT_NE(error.find("older version 1"), std::string::npos) << error;
  EXPECT_EQ(a.bytesFor(announceOf(v1, 1, 7)), nullptr);
  ASSERT_NE(a.bytesFor(announceOf(v2, 2, 7)), nullptr);
  EXPECT_EQ(*a.bytesFor(announceOf(v2, 2, 7)), v2);
  EXPECT_EQ(a.counters().older, 1);
}

TEST(BlobAssembler, test_pieces_that_hash_wrong_are_dropped_and_a_good_resend_is_taken) {
  const auto file = fileBytes(kMaxBlobPieceBytes + 10, 3);
  auto bad = file;
  bad[kMaxBlobPieceBytes + 3] ^= 0x01;  // a flipped bit the HMAC cannot see: the trainer's own bytes
  BlobAssembler a(kKey, kChannel);
  for (int16_t i = 0; i < 2; ++i) {
    const auto m = piece(bad, 4, i, 2, 3);
    ASSERT_TRUE(a.handle(m.data(), m.size()));
  }
  EXPECT_EQ(a.bytesFor(announceOf(file, 4, 3)), nullptr);
  EXPECT_EQ(a.counters().sha_mismatches, 1);
  for (int16_t i = 0; i < 2; ++i) {
    const auto m = piece(file, 4, i, 2, 3);
    ASSERT_TRUE(a.handle(m.data(), m.size()));
  }
  ASSERT_NE(a.bytesFor(announceOf(file, 4, 3)), nullptr);
  EXPECT_EQ(*a.bytesFor(announceOf(file, 4, 3)), file);
}

TEST(BlobAssembler, test_forged_garbled_and_invalid_pieces_are_counted_and_kept_out) {
  const auto file = fileBytes(100, 5);
  BlobAssembler a(kKey, kChannel);
  std::string error;
  const auto forged = piece(file, 1, 0, 1, 9, Key(32, 0x55));
  EXPECT_FALSE(a.handle(forged.data(), forged.size(), &error));
  auto garbled = piece(file, 1, 0, 1, 9);
  garbled[garbled.size() / 2] ^= 0xFF;
  EXPECT_FALSE(a.handle(garbled.data(), garbled.size(), &error));
  const auto out_of_range = piece(file, 1, 1, 1, 9);  // index 1 of 1
  EXPECT_FALSE(a.handle(out_of_range.data(), out_of_range.size(), &error));
  EXPECT_NE(error.find("piece 1 of 1"), std::string::npos) << error;
  const std::vector<uint8_t> junk = {1, 2, 3};
  EXPECT_FALSE(a.handle(junk.data(), junk.size(), &error));
  const auto c = a.counters();
  EXPECT_EQ(c.bad_tag + c.decode_failures, 4);
  EXPECT_GE(c.decode_failures, 2);  // the junk and the piece out of range
  EXPECT_EQ(c.pieces, 0);
  EXPECT_EQ(a.bytesFor(announceOf(file, 1, 9)), nullptr);
}

TEST(BlobAssembler, test_an_announce_whose_count_or_size_disagrees_gets_nothing) {
  const auto file = fileBytes(500, 6);
  BlobAssembler a(kKey, kChannel);
  const auto m = piece(file, 2, 0, 1, 4);
  ASSERT_TRUE(a.handle(m.data(), m.size()));
  AnnounceInfo wrong_size = announceOf(file, 2, 4);
  wrong_size.blob_size = 499;
  EXPECT_EQ(a.bytesFor(wrong_size), nullptr);
  const auto again = piece(file, 2, 0, 1, 4);
  ASSERT_TRUE(a.handle(again.data(), again.size()));
  AnnounceInfo wrong_count = announceOf(file, 2, 4);
  wrong_count.blob_pieces = 2;
  EXPECT_EQ(a.bytesFor(wrong_count), nullptr);
  EXPECT_NE(a.bytesFor(announceOf(file, 2, 4)), nullptr);
}

}  // namespace
