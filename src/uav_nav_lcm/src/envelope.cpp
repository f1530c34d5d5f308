#include "uav_nav_lcm/envelope.hpp"

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <cctype>
#include <climits>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <uavnav/signed_envelope.hpp>

namespace uav_nav_lcm {
namespace {

struct MacDeleter {
  void operator()(EVP_MAC* m) const { EVP_MAC_free(m); }
  void operator()(EVP_MAC_CTX* c) const { EVP_MAC_CTX_free(c); }
  void operator()(EVP_MD_CTX* c) const { EVP_MD_CTX_free(c); }
};

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

Key readKeyFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("HMAC key file " + path + ": cannot open");
  std::string hex;
  for (char c; in.get(c);) {
    if (!std::isspace(static_cast<unsigned char>(c))) hex.push_back(c);
  }
  if (hex.size() % 2 != 0) throw std::runtime_error("HMAC key file " + path + ": odd number of hex digits");
  Key key;
  key.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int hi = hexValue(hex[i]);
    const int lo = hexValue(hex[i + 1]);
    if (hi < 0 || lo < 0) throw std::runtime_error("HMAC key file " + path + ": not hex digits");
    key.push_back(static_cast<uint8_t>(hi * 16 + lo));
  }
  if (key.size() < kMinKeyBytes) {
    throw std::runtime_error("HMAC key file " + path + ": " + std::to_string(key.size()) +
                             " bytes, need at least " + std::to_string(kMinKeyBytes));
  }
  return key;
}

Digest sha256(const uint8_t* data, std::size_t size) {
  Digest out{};
  unsigned int len = 0;
  if (EVP_Digest(data, size, out.data(), &len, EVP_sha256(), nullptr) != 1 || len != out.size()) {
    throw std::runtime_error("EVP_Digest(sha256) failed");
  }
  return out;
}

Digest sha256File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("sha256 of " + path + ": cannot open");
  std::unique_ptr<EVP_MD_CTX, MacDeleter> ctx(EVP_MD_CTX_new());
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("EVP_DigestInit(sha256) failed");
  }
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (in.gcount() > 0) EVP_DigestUpdate(ctx.get(), buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw std::runtime_error("sha256 of " + path + ": read error");
  Digest out{};
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx.get(), out.data(), &len);
  return out;
}

int32_t keyIdFor(const Key& key) {
  const Digest d = sha256(key.data(), key.size());
  const uint32_t u = (uint32_t{d[0]} << 24) | (uint32_t{d[1]} << 16) | (uint32_t{d[2]} << 8) | d[3];
  return static_cast<int32_t>(u);
}

Digest envelopeTag(const Key& key, const std::string& channel, int64_t session_id,
                   const uint8_t* payload, std::size_t payload_size) {
  std::unique_ptr<EVP_MAC, MacDeleter> mac(EVP_MAC_fetch(nullptr, "HMAC", nullptr));
  if (!mac) throw std::runtime_error("EVP_MAC_fetch(HMAC) failed");
  std::unique_ptr<EVP_MAC_CTX, MacDeleter> ctx(EVP_MAC_CTX_new(mac.get()));
  char digest_name[] = "SHA256";
  OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest_name, 0),
                         OSSL_PARAM_construct_end()};
  if (!ctx || EVP_MAC_init(ctx.get(), key.data(), key.size(), params) != 1) {
    throw std::runtime_error("EVP_MAC_init(HMAC-SHA256) failed");
  }
  uint8_t session_be[8];
  const auto s = static_cast<uint64_t>(session_id);
  for (int i = 0; i < 8; ++i) session_be[i] = static_cast<uint8_t>(s >> (56 - 8 * i));
  EVP_MAC_update(ctx.get(), reinterpret_cast<const unsigned char*>(channel.data()), channel.size());
  EVP_MAC_update(ctx.get(), session_be, sizeof(session_be));
  EVP_MAC_update(ctx.get(), payload, payload_size);
  Digest out{};
  std::size_t len = 0;
  if (EVP_MAC_final(ctx.get(), out.data(), &len, out.size()) != 1 || len != out.size()) {
    throw std::runtime_error("EVP_MAC_final(HMAC-SHA256) failed");
  }
  return out;
}

std::vector<uint8_t> seal(const Key& key, const std::string& channel, int64_t session_id,
                          const std::vector<uint8_t>& payload) {
  uavnav::signed_envelope env;
  env.schema_version = kSchemaVersion;
  env.key_id = keyIdFor(key);
  env.session_id = session_id;
  env.payload_length = static_cast<int32_t>(payload.size());
  env.payload = payload;
  const Digest tag = envelopeTag(key, channel, session_id, payload.data(), payload.size());
  std::copy(tag.begin(), tag.end(), env.tag);
  std::vector<uint8_t> out(static_cast<std::size_t>(env.getEncodedSize()));
  if (env.encode(out.data(), 0, static_cast<int>(out.size())) != static_cast<int>(out.size())) {
    throw std::runtime_error("signed_envelope encode failed");
  }
  return out;
}

OpenedEnvelope openEnvelope(const Key& key, const std::string& channel, const void* data,
                            std::size_t size) {
  OpenedEnvelope r;
  // The generated decoder trusts payload_length (it resizes to it): check it against the
  // message size first so that garbage cannot make it allocate gigabytes.
  constexpr std::size_t kHead = 8 + 2 + 4 + 8 + 4;  // fingerprint, schema, key id, session, length
  if (size < kHead + kTagBytes || size > static_cast<std::size_t>(INT32_MAX)) {
    r.error = std::to_string(size) + " bytes cannot be a signed_envelope";
    return r;
  }
  const auto* bytes = static_cast<const uint8_t*>(data);
  const uint32_t length = (uint32_t{bytes[22]} << 24) | (uint32_t{bytes[23]} << 16) |
                          (uint32_t{bytes[24]} << 8) | bytes[25];
  if (static_cast<int32_t>(length) < 0 || kHead + length + kTagBytes != size) {
    r.error = "payload_length " + std::to_string(static_cast<int32_t>(length)) +
              " does not match the " + std::to_string(size) + "-byte message";
    return r;
  }
  uavnav::signed_envelope env;
  const int used = env.decode(data, 0, static_cast<int>(size));
  if (used < 0) {
    r.error = "not a signed_envelope (fingerprint mismatch or truncated)";
    return r;
  }
  if (static_cast<std::size_t>(used) != size) {
    r.error = std::to_string(size - static_cast<std::size_t>(used)) + " bytes after the envelope";
    return r;
  }
  if (env.schema_version != kSchemaVersion) {
    r.error = "envelope schema " + std::to_string(env.schema_version);
    return r;
  }
  const Digest tag = envelopeTag(key, channel, env.session_id, env.payload.data(), env.payload.size());
  if (CRYPTO_memcmp(tag.data(), env.tag, kTagBytes) != 0) {
    r.status = OpenStatus::kBadTag;
    std::ostringstream msg;
    msg << "HMAC tag mismatch";
    if (env.key_id != keyIdFor(key)) msg << " (signed with key id " << env.key_id << ", ours is " << keyIdFor(key) << ")";
    r.error = msg.str();
    return r;
  }
  r.status = OpenStatus::kOk;
  r.session_id = env.session_id;
  r.payload = std::move(env.payload);
  return r;
}

}  // namespace uav_nav_lcm
