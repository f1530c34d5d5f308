// Producer side of the weight blob (docs/lcm_protocol.md, "policy_blob_piece"): a producer that
// cannot read the announced path (`weights_transport: blob`) takes the file from the trainer's
// policy_blob_piece messages on <prefix>BLOB, verifies and reassembles them, and hands the bytes
// over only when they are complete for an announce and their SHA-256 equals the announced one.
//
// Threads: handle() and the lcm callback run on the thread that calls lcm::LCM::handle*(); every
// other method may be called from any thread (a mutex guards the state).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/envelope.hpp"

namespace uav_nav_lcm {

constexpr int32_t kMaxBlobPieceBytes = 48 * 1024;  // policy_blob_piece.lcm: one datagram each
constexpr int16_t kBlobSchemaVersion = 1;

inline std::string blobChannel(const std::string& prefix = kDefaultPrefix) { return prefix + "BLOB"; }

struct BlobCounters {
  int64_t pieces = 0;           // verified, decoded and kept (duplicates included)
  int64_t bad_tag = 0;
  int64_t decode_failures = 0;  // garbage, wrong type, invalid piece
  int64_t older = 0;            // of an older version of the current session
  int64_t sha_mismatches = 0;   // complete pieces whose SHA-256 was not the announced one (dropped)
  int64_t assembled = 0;        // files handed over
};

class BlobAssembler {
 public:
  using Bytes = std::shared_ptr<const std::vector<uint8_t>>;

  BlobAssembler(Key key, std::string channel);

  // Verifies and decodes one raw message received on the channel and keeps its piece (pieces of
  // a newer version or another session replace the ones held). False if it was refused
  // (*error says why).
  bool handle(const void* data, std::size_t size, std::string* error = nullptr);
  void subscribe(lcm::LCM* lc);

  // The announced file, once every piece of (session, version) is in, the count and size agree
  // with the announce and the SHA-256 is the announced one; null otherwise. Pieces that are
  // complete but hash wrong are dropped so that the trainer's next sending is taken afresh.
  Bytes bytesFor(const AnnounceInfo& info);

  BlobCounters counters() const;

 private:
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);

  Key key_;
  std::string channel_;
  mutable std::mutex mutex_;
  int64_t session_id_ = 0;
  int32_t version_ = -1;
  int16_t count_ = 0;
  std::map<int16_t, std::vector<uint8_t>> pieces_;
  Bytes assembled_;  // of (session_id_, version_), kept for the repeats of its announce
  BlobCounters counters_;
};

}  // namespace uav_nav_lcm
