#include "demo_file.hpp"

#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace rollout_worker {

namespace dmp = dual_memory_policy;

namespace {

std::string headerJson(const DemoFileInfo& info) {
  std::ostringstream o;
  o.precision(9);
  o << "{\"obs_dim\": " << dmp::kObsDim << ", \"act_dim\": " << dmp::kActDim << ", \"obs_version\": " << info.obs_version
    << ", \"action_limits\": [";
  for (int j = 0; j < dmp::kActDim; ++j) o << (j > 0 ? ", " : "") << info.action_limits[static_cast<size_t>(j)];
  o << "], \"expert\": \"" << info.expert << "\", \"expert_share\": " << info.expert_share << ", \"seed\": " << info.seed
    << ", \"record_bytes\": " << kDemoRecordBytes << "}";
  return o.str();
}

}  // namespace

DemoFile::DemoFile(const std::string& path, const DemoFileInfo& info) : path_(path), file_(std::fopen(path.c_str(), "wb")) {
  if (file_ == nullptr) throw std::runtime_error("demo_out " + path + ": cannot open (" + std::strerror(errno) + ")");
  const std::string json = headerJson(info);
  const auto n = static_cast<uint32_t>(json.size());
  const unsigned char len[4] = {static_cast<unsigned char>(n), static_cast<unsigned char>(n >> 8),
                                static_cast<unsigned char>(n >> 16), static_cast<unsigned char>(n >> 24)};
  put(kDemoMagic, 8);
  put(len, 4);
  put(json.data(), json.size());
}

DemoFile::~DemoFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void DemoFile::put(const void* data, size_t bytes) {
  if (std::fwrite(data, 1, bytes, file_) != bytes) {
    throw std::runtime_error("demo_out " + path_ + ": write failed (" + std::strerror(errno) + ")");
  }
}

// Records are written field by field in the file's little-endian order (this machine's: the
// static_assert below), so no struct padding reaches the file.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "demo files are little-endian");

void DemoFile::write(const DemoRecord& r) {
  put(&r.episode_id, 8);
  put(&r.step, 4);
  put(&r.layout, 4);
  put(&r.movers, 4);
  put(r.obs, 4 * dmp::kObsDim);
  put(r.expert_u.data(), 4 * dmp::kActDim);
  put(r.taken_u.data(), 4 * dmp::kActDim);
  put(&r.reward, 4);
  const uint8_t flags = static_cast<uint8_t>((r.collided ? 1 : 0) | (r.terminated ? 2 : 0) | (r.truncated ? 4 : 0) |
                                             (r.expert_flew ? 8 : 0));
  put(&flags, 1);
  ++records_;
}

void DemoFile::flush() {
  if (std::fflush(file_) != 0) throw std::runtime_error("demo_out " + path_ + ": write failed (" + std::strerror(errno) + ")");
}

}  // namespace rollout_worker
