#include "uav_nav_lcm/blob_assembler.hpp"

#include <stdexcept>

#include <uavnav/policy_blob_piece.hpp>

namespace uav_nav_lcm {

BlobAssembler::BlobAssembler(Key key, std::string channel) : key_(std::move(key)), channel_(std::move(channel)) {}

bool BlobAssembler::handle(const void* data, std::size_t size, std::string* error) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto fail = [&](int64_t BlobCounters::*counter, const std::string& why) {
    ++(counters_.*counter);
    if (error != nullptr) *error = why;
    return false;
  };
  const OpenedEnvelope env = openEnvelope(key_, channel_, data, size);
  if (env.status == OpenStatus::kBadTag) return fail(&BlobCounters::bad_tag, env.error);
  if (env.status != OpenStatus::kOk) return fail(&BlobCounters::decode_failures, env.error);
  uavnav::policy_blob_piece msg;
  int used = -1;
  try {
    used = msg.decode(env.payload.data(), 0, static_cast<int>(env.payload.size()));
  } catch (const std::exception& e) {
    return fail(&BlobCounters::decode_failures, std::string("policy_blob_piece: ") + e.what());
  }
  if (used < 0 || static_cast<std::size_t>(used) != env.payload.size()) {
    return fail(&BlobCounters::decode_failures, "policy_blob_piece does not decode");
  }
  if (msg.schema_version != kBlobSchemaVersion || msg.version < 0 || msg.count < 1 || msg.index < 0 ||
      msg.index >= msg.count || msg.length < 1 || msg.length > kMaxBlobPieceBytes) {
    return fail(&BlobCounters::decode_failures,
                "policy_blob_piece: schema " + std::to_string(msg.schema_version) + ", piece " +
                    std::to_string(msg.index) + " of " + std::to_string(msg.count) + ", " +
                    std::to_string(msg.length) + " bytes (at most " + std::to_string(kMaxBlobPieceBytes) + ")");
  }
  if (env.session_id == session_id_ && msg.version < version_) {
    return fail(&BlobCounters::older, "piece of older version " + std::to_string(msg.version));
  }
  if (env.session_id != session_id_ || msg.version != version_ || msg.count != count_) {
    session_id_ = env.session_id;
    version_ = msg.version;
    count_ = msg.count;
    pieces_.clear();
    assembled_.reset();
  }
  ++counters_.pieces;
  if (!assembled_) pieces_[msg.index] = std::move(msg.data);
  return true;
}

BlobAssembler::Bytes BlobAssembler::bytesFor(const AnnounceInfo& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.session_id != session_id_ || info.version != version_ || info.blob_pieces != count_) return nullptr;
  if (assembled_) return assembled_;
  if (pieces_.size() != static_cast<std::size_t>(count_)) return nullptr;
  auto bytes = std::make_shared<std::vector<uint8_t>>();
  bytes->reserve(static_cast<std::size_t>(info.blob_size > 0 ? info.blob_size : 0));
  for (const auto& piece : pieces_) bytes->insert(bytes->end(), piece.second.begin(), piece.second.end());
  pieces_.clear();
  if (bytes->size() != static_cast<std::size_t>(info.blob_size) || sha256(bytes->data(), bytes->size()) != info.sha256) {
    ++counters_.sha_mismatches;
    return nullptr;
  }
  ++counters_.assembled;
  assembled_ = std::move(bytes);
  return assembled_;
}

BlobCounters BlobAssembler::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

void BlobAssembler::subscribe(lcm::LCM* lc) {
  if (lc == nullptr) throw std::invalid_argument("BlobAssembler::subscribe: null lcm::LCM");
  lc->subscribe(channel_, &BlobAssembler::onMessage, this);
}

void BlobAssembler::onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  if (channel != channel_) return;
  handle(rbuf->data, rbuf->data_size);
}

}  // namespace uav_nav_lcm
