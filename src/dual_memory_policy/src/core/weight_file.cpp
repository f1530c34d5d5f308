// Weight file reader: every check of docs/weight_format.md, in the order listed there, each
// failure a WeightFileError that names the fault.
#include "dual_memory_policy/weight_file.hpp"

#include <openssl/evp.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include "dual_memory_policy/policy.hpp"
#include "uav_nav_lcm/hex.hpp"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the weight file is little-endian");

namespace dual_memory_policy {

namespace {

using nlohmann::json;
using uav_nav_lcm::toHex;
using Shape = std::vector<int64_t>;

constexpr size_t kPreambleBytes = 16;  // magic (8) + version (4) + header length (4)
constexpr size_t kShaBytes = 32;
constexpr float kMaxReferenceTolerance = 1e-3f;

[[noreturn]] void fail(const std::string& message) { throw WeightFileError(message); }

uint32_t readU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

std::string shapeString(const Shape& shape) {
  std::ostringstream s;
  s << '[';
  for (size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  s << ']';
  return s.str();
}

// ---- header JSON: key presence, types and values ----------------------------------------------

const json& key(const json& obj, const std::string& name, const std::string& where = "header") {
  auto it = obj.find(name);
  if (it == obj.end()) fail(where + ": missing key \"" + name + "\"");
  return *it;
}

int64_t intKey(const json& h, const std::string& name, int64_t min_value) {
  const json& v = key(h, name);
  if (!v.is_number_integer()) fail("header: \"" + name + "\" must be an integer, found " + v.dump());
  const int64_t x = v.get<int64_t>();
  if (x < min_value) {
    fail("header: \"" + name + "\" is " + std::to_string(x) + ", must be >= " +
         std::to_string(min_value));
  }
  return x;
}

uint64_t unsignedKey(const json& h, const std::string& name) {
  const json& v = key(h, name);
  if (!v.is_number_unsigned()) {
    fail("header: \"" + name + "\" must be an unsigned integer, found " + v.dump());
  }
  return v.get<uint64_t>();
}

double numberKey(const json& obj, const std::string& name, const std::string& where = "header") {
  const json& v = key(obj, name, where);
  if (!v.is_number()) fail(where + ": \"" + name + "\" must be a number, found " + v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(where + ": \"" + name + "\" must be finite");
  return x;
}

std::string stringKey(const json& obj, const std::string& name,
                      const std::string& where = "header") {
  const json& v = key(obj, name, where);
  if (!v.is_string()) fail(where + ": \"" + name + "\" must be a string, found " + v.dump());
  return v.get<std::string>();
}

void requireEqual(const std::string& name, int64_t found, int64_t expected) {
  if (found != expected) {
    fail("header: \"" + name + "\" is " + std::to_string(found) + ", this format needs " +
         std::to_string(expected));
  }
}

struct TensorEntry {
  std::string name;
  Shape shape;
  uint64_t offset = 0;
  uint64_t bytes = 0;
};

ModelConfig parseConfig(const json& h) {
  static const std::set<std::string> kKeys = {
      "variant", "fusion", "obs_version", "obs_dim", "act_dim", "encoder_sizes", "lstm_hidden", "d_model",
      "n_heads", "ff_dim", "n_layers", "window", "t_max", "layer_norm_eps", "obs_clip",
      "log_std_min", "log_std_max", "action_limits", "policy_version", "training_step",
      "created_by", "tensors", "reference"};
  if (!h.is_object()) fail("header: JSON is not an object");
  for (auto it = h.begin(); it != h.end(); ++it) {
    if (!kKeys.count(it.key())) fail("header: unexpected key \"" + it.key() + "\"");
  }

  ModelConfig c;
  const std::string variant = stringKey(h, "variant");
  if (variant == "mlp") c.variant = Variant::kMlp;
  else if (variant == "lstm") c.variant = Variant::kLstm;
  else if (variant == "transformer") c.variant = Variant::kTransformer;
  else if (variant == "dual") c.variant = Variant::kDual;
  else fail("header: unknown variant \"" + variant + "\" (mlp, lstm, transformer, dual)");

  const json& fusion = key(h, "fusion");
  if (c.variant == Variant::kDual) {
    if (!fusion.is_string()) fail("header: \"fusion\" must be a string for dual, found " + fusion.dump());
    const std::string f = fusion.get<std::string>();
    if (f == "gate") c.fusion = Fusion::kGate;
    else if (f == "sum") c.fusion = Fusion::kSum;
    else if (f == "concat") c.fusion = Fusion::kConcat;
    else fail("header: unknown fusion \"" + f + "\" (gate, sum, concat)");
  } else {
    if (!fusion.is_null()) fail("header: \"fusion\" must be null for " + variant + ", found " + fusion.dump());
    c.fusion = Fusion::kNone;
  }

  // Files written before the layout was versioned carry no "obs_version": they are version 1.
  const int64_t obs_version = h.contains("obs_version") ? intKey(h, "obs_version", 1) : 1;
  if (obs_version < kOldestObsVersion || obs_version > kObsVersion) {
    fail("header: observation version " + std::to_string(obs_version) + ", this build reads versions " +
         std::to_string(kOldestObsVersion) + " to " + std::to_string(kObsVersion) +
         " (docs/design.md, observation): retrain for version " + std::to_string(kObsVersion));
  }
  c.obs_version = static_cast<int>(obs_version);
  c.obs_dim = static_cast<int>(intKey(h, "obs_dim", 1));
  requireEqual("obs_dim", c.obs_dim, kObsDim);
  c.act_dim = static_cast<int>(intKey(h, "act_dim", 1));
  requireEqual("act_dim", c.act_dim, kActDim);

  const json& enc = key(h, "encoder_sizes");
  if (!enc.is_array() || enc.empty()) {
    fail("header: \"encoder_sizes\" must be a non-empty array of integers, found " + enc.dump());
  }
  c.encoder_sizes.clear();
  for (const json& size : enc) {
    if (!size.is_number_integer() || size.get<int64_t>() < 1 || size.get<int64_t>() > 65536) {
      fail("header: \"encoder_sizes\" must hold positive integers, found " + enc.dump());
    }
    c.encoder_sizes.push_back(size.get<int>());
  }
  c.lstm_hidden = static_cast<int>(intKey(h, "lstm_hidden", 1));
  c.d_model = static_cast<int>(intKey(h, "d_model", 1));
  c.n_heads = static_cast<int>(intKey(h, "n_heads", 1));
  c.ff_dim = static_cast<int>(intKey(h, "ff_dim", 1));
  c.n_layers = static_cast<int>(intKey(h, "n_layers", 1));
  c.window = static_cast<int>(intKey(h, "window", 1));
  c.t_max = static_cast<int>(intKey(h, "t_max", 1));
  if (c.d_model % c.n_heads != 0) {
    fail("header: d_model " + std::to_string(c.d_model) + " is not divisible by n_heads " +
         std::to_string(c.n_heads));
  }
  if (c.hasTransformer() && c.embeddingSize() != c.d_model) {
    fail("header: encoder_sizes[-1] (" + std::to_string(c.embeddingSize()) +
         ") must equal d_model (" + std::to_string(c.d_model) + ") for e_t + pe");
  }

  c.layer_norm_eps = static_cast<float>(numberKey(h, "layer_norm_eps"));
  if (!(c.layer_norm_eps > 0.0f)) fail("header: \"layer_norm_eps\" must be > 0");
  c.obs_clip = static_cast<float>(numberKey(h, "obs_clip"));
  if (!(c.obs_clip > 0.0f)) fail("header: \"obs_clip\" must be > 0");
  c.log_std_min = static_cast<float>(numberKey(h, "log_std_min"));
  c.log_std_max = static_cast<float>(numberKey(h, "log_std_max"));
  if (!(c.log_std_min <= c.log_std_max)) fail("header: log_std_min must be <= log_std_max");

  const json& limits = key(h, "action_limits");
  if (!limits.is_array() || limits.size() != static_cast<size_t>(kActDim)) {
    fail("header: \"action_limits\" must be an array of " + std::to_string(kActDim) +
         " numbers, found " + limits.dump());
  }
  for (int i = 0; i < kActDim; ++i) {
    if (!limits[i].is_number() || !(limits[i].get<double>() > 0.0) ||
        !std::isfinite(limits[i].get<double>())) {
      fail("header: \"action_limits\" must hold positive finite numbers, found " + limits.dump());
    }
    c.action_limits[i] = limits[i].get<float>();
  }
  c.policy_version = unsignedKey(h, "policy_version");
  c.training_step = unsignedKey(h, "training_step");
  c.created_by = stringKey(h, "created_by");

  const json& ref = key(h, "reference");
  if (!ref.is_object()) fail("header: \"reference\" must be an object, found " + ref.dump());
  for (auto it = ref.begin(); it != ref.end(); ++it) {
    if (it.key() != "inputs" && it.key() != "outputs" && it.key() != "tolerance") {
      fail("header: reference: unexpected key \"" + it.key() + "\"");
    }
  }
  if (stringKey(ref, "inputs", "header: reference") != kReferenceInputs) {
    fail(std::string("header: reference.inputs must name \"") + kReferenceInputs + "\"");
  }
  if (stringKey(ref, "outputs", "header: reference") != kReferenceOutputs) {
    fail(std::string("header: reference.outputs must name \"") + kReferenceOutputs + "\"");
  }
  c.reference_tolerance = static_cast<float>(numberKey(ref, "tolerance", "header: reference"));
  if (!(c.reference_tolerance > 0.0f) || c.reference_tolerance > kMaxReferenceTolerance) {
    fail("header: reference tolerance " + std::to_string(c.reference_tolerance) +
         " is outside (0, " + std::to_string(kMaxReferenceTolerance) + "]");
  }
  return c;
}

std::vector<TensorEntry> parseTensorList(const json& h) {
  const json& list = key(h, "tensors");
  if (!list.is_array()) fail("header: \"tensors\" must be an array");
  std::vector<TensorEntry> entries;
  std::set<std::string> seen;
  for (size_t i = 0; i < list.size(); ++i) {
    const json& t = list[i];
    const std::string where = "header: tensors[" + std::to_string(i) + "]";
    if (!t.is_object()) fail(where + " must be an object");
    for (auto it = t.begin(); it != t.end(); ++it) {
      if (it.key() != "name" && it.key() != "shape" && it.key() != "offset") {
        fail(where + ": unexpected key \"" + it.key() + "\"");
      }
    }
    TensorEntry e;
    e.name = stringKey(t, "name", where);
    if (!seen.insert(e.name).second) fail("tensor \"" + e.name + "\" is listed twice");
    const json& shape = key(t, "shape", where);
    if (!shape.is_array()) fail("tensor \"" + e.name + "\": shape must be an array");
    uint64_t numel = 1;
    for (const json& dim : shape) {
      if (!dim.is_number_unsigned()) {
        fail("tensor \"" + e.name + "\": shape must hold non-negative integers, found " +
             shape.dump());
      }
      e.shape.push_back(dim.get<int64_t>());
      numel *= dim.get<uint64_t>();
      if (numel > (uint64_t{1} << 40)) fail("tensor \"" + e.name + "\": absurd shape " + shape.dump());
    }
    const json& offset = key(t, "offset", where);
    if (!offset.is_number_unsigned()) {
      fail("tensor \"" + e.name + "\": offset must be an unsigned integer, found " + offset.dump());
    }
    e.offset = offset.get<uint64_t>();
    e.bytes = 4 * numel;
    entries.push_back(std::move(e));
  }
  return entries;
}

void checkExpectedTensors(const ModelConfig& c, const std::vector<TensorEntry>& entries) {
  std::map<std::string, Shape> expected = expectedModelTensors(c);
  std::string missing, unexpected;
  std::map<std::string, const TensorEntry*> by_name;
  for (const TensorEntry& e : entries) by_name[e.name] = &e;
  for (const auto& [name, shape] : expected) {
    if (!by_name.count(name)) {
      missing += (missing.empty() ? "" : ", ") + ("\"" + name + "\" (expected shape " +
                                                  shapeString(shape) + ")");
    }
  }
  for (const TensorEntry& e : entries) {
    if (!expected.count(e.name) && e.name != kReferenceInputs && e.name != kReferenceOutputs) {
      unexpected += (unexpected.empty() ? "" : ", ") + ("\"" + e.name + "\"");
    }
  }
  const std::string mode = std::string(variantName(c.variant)) + "/" + fusionName(c.fusion);
  if (!missing.empty() || !unexpected.empty()) {
    std::string msg = "tensor set does not match variant " + mode + ":";
    if (!missing.empty()) msg += " missing tensor " + missing + ";";
    if (!unexpected.empty()) msg += " unexpected tensor " + unexpected + ";";
    msg.pop_back();
    fail(msg);
  }
  for (const TensorEntry& e : entries) {
    auto it = expected.find(e.name);
    if (it != expected.end() && it->second != e.shape) {
      fail("tensor \"" + e.name + "\": expected shape " + shapeString(it->second) + ", found " +
           shapeString(e.shape));
    }
  }
  for (const char* ref : {kReferenceInputs, kReferenceOutputs}) {
    if (!by_name.count(ref)) fail(std::string("missing tensor \"") + ref + "\"");
  }
  const Shape& in = by_name[kReferenceInputs]->shape;
  const Shape& out = by_name[kReferenceOutputs]->shape;
  if (in.size() != 2 || in[1] != 1 + c.obs_dim) {
    fail(std::string("tensor \"") + kReferenceInputs + "\": expected shape [T, " +
         std::to_string(1 + c.obs_dim) + "], found " + shapeString(in));
  }
  if (in[0] <= 2 * c.window) {
    fail(std::string("tensor \"") + kReferenceInputs + "\": " + std::to_string(in[0]) +
         " rows, the format needs more than 2 * window = " + std::to_string(2 * c.window));
  }
  if (out != Shape{in[0], kOutputCols}) {
    fail(std::string("tensor \"") + kReferenceOutputs + "\": expected shape " +
         shapeString({in[0], kOutputCols}) + ", found " + shapeString(out));
  }
}

void checkFinite(const std::string& name, const Tensor& t, int64_t nan_ok_col, int64_t cols) {
  for (int64_t i = 0; i < t.numel(); ++i) {
    const float v = t.data[i];
    if (std::isfinite(v)) continue;
    if (cols > 0 && i % cols == nan_ok_col && std::isnan(v)) continue;
    std::ostringstream msg;
    msg << "tensor \"" << name << "\" holds a non-finite value (" << v << ") at flat index " << i;
    fail(msg.str());
  }
}

const char* outputColumnName(int col) {
  static const char* names[kOutputCols] = {"mean[0]",    "mean[1]",    "mean[2]",
                                           "mean[3]",    "log_std[0]", "log_std[1]",
                                           "log_std[2]", "log_std[3]", "value",
                                           "gate_mean"};
  return names[col];
}

}  // namespace

std::string sha256Hex(const uint8_t* data, size_t size) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(data, size, md, &len, EVP_sha256(), nullptr) != 1 || len != kShaBytes) {
    fail("OpenSSL EVP_Digest(sha256) failed");
  }
  return toHex(md, len);
}

std::map<std::string, Shape> expectedModelTensors(const ModelConfig& c) {
  const int64_t e1 = c.embeddingSize();
  const int64_t hid = c.lstm_hidden, d = c.d_model, ff = c.ff_dim, a = c.act_dim;
  std::map<std::string, Shape> t = {
      {"obs_mean", {c.obs_dim}},          {"obs_std", {c.obs_dim}},
      {"actor_mean.weight", {a, c.headInputSize()}}, {"actor_mean.bias", {a}},
      {"actor_logstd", {a}},
      {"critic.weight", {1, c.headInputSize()}}, {"critic.bias", {1}},
  };
  int64_t width = c.obs_dim;
  for (size_t i = 0; i < c.encoder_sizes.size(); ++i) {
    const std::string p = "encoder." + std::to_string(2 * i) + ".";  // a ReLU sits between
    t[p + "weight"] = {c.encoder_sizes[i], width};
    t[p + "bias"] = {c.encoder_sizes[i]};
    width = c.encoder_sizes[i];
  }
  if (c.hasLstm()) {
    t["lstm.weight_ih_l0"] = {4 * hid, e1};
    t["lstm.weight_hh_l0"] = {4 * hid, hid};
    t["lstm.bias_ih_l0"] = {4 * hid};
    t["lstm.bias_hh_l0"] = {4 * hid};
  }
  if (c.hasTransformer()) {
    t["pe"] = {c.t_max, d};
    for (int k = 0; k < c.n_layers; ++k) {
      const std::string p = "transformer.layers." + std::to_string(k) + ".";
      t[p + "self_attn.in_proj_weight"] = {3 * d, d};
      t[p + "self_attn.in_proj_bias"] = {3 * d};
      t[p + "self_attn.out_proj.weight"] = {d, d};
      t[p + "self_attn.out_proj.bias"] = {d};
      t[p + "linear1.weight"] = {ff, d};
      t[p + "linear1.bias"] = {ff};
      t[p + "linear2.weight"] = {d, ff};
      t[p + "linear2.bias"] = {d};
      for (const char* norm : {"norm1", "norm2"}) {
        t[p + norm + ".weight"] = {d};
        t[p + norm + ".bias"] = {d};
      }
    }
  }
  if (c.variant == Variant::kDual) {
    t["proj_lstm.weight"] = {d, hid};
    t["proj_lstm.bias"] = {d};
    t["proj_trans.weight"] = {d, d};
    t["proj_trans.bias"] = {d};
    if (c.fusion == Fusion::kGate) {
      t["gate.weight"] = {d, 2 * d};
      t["gate.bias"] = {d};
    } else if (c.fusion == Fusion::kConcat) {
      t["fuse.weight"] = {d, 2 * d};
      t["fuse.bias"] = {d};
    }
  }
  return t;
}

const Tensor& WeightFile::tensor(const std::string& name) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) fail("no tensor \"" + name + "\" in this weight file");
  return it->second;
}

namespace {

std::vector<uint8_t> readWeightFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open weight file \"" + path + "\": " + std::strerror(errno));
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail("cannot read weight file \"" + path + "\"");
  return bytes;
}

}  // namespace

WeightFile WeightFile::load(const std::string& path) { return fromBytes(readWeightFileBytes(path)); }

WeightFile WeightFile::loadAnnounced(const std::string& path, const std::string& sha256_hex, int64_t version) {
  return fromAnnouncedBytes(readWeightFileBytes(path), sha256_hex, version, path);  // read errors name the path
}

WeightFile WeightFile::fromAnnouncedBytes(const std::vector<uint8_t>& bytes, const std::string& sha256_hex,
                                          int64_t version, const std::string& source) {
  try {
    const std::string actual = dual_memory_policy::sha256Hex(bytes.data(), bytes.size());
    if (actual != sha256_hex) fail("SHA-256 " + actual + " differs from the announced " + sha256_hex);
    WeightFile file = parseAndCheckStructure(bytes);
    const ModelConfig& c = file.config();
    if (static_cast<int64_t>(c.policy_version) != version) {
      fail("the file holds policy version " + std::to_string(c.policy_version) + ", announced " +
           std::to_string(version));
    }
    if (c.obs_dim != kObsDim || c.act_dim != kActDim) {
      fail("observation/action size " + std::to_string(c.obs_dim) + "/" + std::to_string(c.act_dim) +
           ", expected " + std::to_string(kObsDim) + "/" + std::to_string(kActDim));
    }
    file.checkReferenceReplay();
    return file;
  } catch (const WeightFileError& e) {
    fail(source + ": " + e.what());
  }
}

WeightFile WeightFile::fromBytes(const std::vector<uint8_t>& bytes) {
  WeightFile file = parseAndCheckStructure(bytes);
  file.checkReferenceReplay();
  return file;
}

WeightFile WeightFile::parseAndCheckStructure(const std::vector<uint8_t>& bytes) {
  const size_t size = bytes.size();
  if (size < kPreambleBytes) {
    fail("file truncated: " + std::to_string(size) + " bytes, shorter than the " +
         std::to_string(kPreambleBytes) + "-byte preamble");
  }
  if (std::memcmp(bytes.data(), kWeightFileMagic, 8) != 0) {
    fail("bad magic: expected \"UAVDMPW1\", found \"" + toHex(bytes.data(), 8) + "\" (hex)");
  }
  const uint32_t version = readU32(bytes.data() + 8);
  if (version != kWeightFileVersion) {
    fail("unsupported format version " + std::to_string(version) + " (this reader knows " +
         std::to_string(kWeightFileVersion) + ")");
  }
  const size_t header_len = readU32(bytes.data() + 12);
  if (kPreambleBytes + header_len > size) {
    fail("file truncated: " + std::to_string(size) + " bytes, header length alone declares " +
         std::to_string(kPreambleBytes + header_len));
  }
  json header;
  // nlohmann keeps the last of duplicate keys silently; a duplicate is a malformed header here.
  std::vector<std::set<std::string>> open_objects;
  std::string duplicate_key;
  const json::parser_callback_t track_keys = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) open_objects.emplace_back();
    if (event == json::parse_event_t::object_end) open_objects.pop_back();
    if (event == json::parse_event_t::key && !open_objects.back().insert(parsed.get<std::string>()).second &&
        duplicate_key.empty()) {
      duplicate_key = parsed.get<std::string>();
    }
    return true;
  };
  try {
    header = json::parse(bytes.begin() + kPreambleBytes,
                         bytes.begin() + kPreambleBytes + header_len, track_keys);
  } catch (const json::exception& e) {
    fail(std::string("header JSON does not parse: ") + e.what());
  }
  if (!duplicate_key.empty()) fail("header: duplicate key \"" + duplicate_key + "\"");

  WeightFile file;
  try {
    file.config_ = parseConfig(header);
    const std::vector<TensorEntry> entries = parseTensorList(header);
    uint64_t data_bytes = 0;
    for (const TensorEntry& e : entries) data_bytes += e.bytes;
    const uint64_t declared = kPreambleBytes + header_len + data_bytes + kShaBytes;
    if (size < declared) {
      fail("file truncated: " + std::to_string(size) + " bytes, header declares " +
           std::to_string(declared));
    }
    if (size > declared) {
      fail("file has " + std::to_string(size) + " bytes, header declares " +
           std::to_string(declared) + " (trailing data)");
    }
    checkExpectedTensors(file.config_, entries);
    uint64_t next = 0;
    for (const TensorEntry& e : entries) {
      if (e.offset != next) {
        fail("tensor \"" + e.name + "\": offset " + std::to_string(e.offset) +
             ", but the tensors before it end at " + std::to_string(next) +
             " (offsets must be contiguous in list order)");
      }
      next += e.bytes;
    }

    const size_t signed_bytes = size - kShaBytes;
    const std::string stored = toHex(bytes.data() + signed_bytes, kShaBytes);
    const std::string actual = dual_memory_policy::sha256Hex(bytes.data(), signed_bytes);
    if (stored != actual) fail("sha256 mismatch: file says " + stored + ", contents hash to " + actual);
    file.sha256_hex_ = actual;

    const uint8_t* data = bytes.data() + kPreambleBytes + header_len;
    for (const TensorEntry& e : entries) {
      Tensor t;
      t.shape = e.shape;
      t.data.resize(e.bytes / 4);
      std::memcpy(t.data.data(), data + e.offset, e.bytes);
      file.tensors_.emplace(e.name, std::move(t));
    }
  } catch (const json::exception& e) {
    fail(std::string("header: ") + e.what());
  }

  for (const auto& [name, t] : file.tensors_) {
    if (name == kReferenceOutputs) {
      checkFinite(name, t, file.config_.hasGate() ? -1 : kOutputCols - 1, kOutputCols);
    } else {
      checkFinite(name, t, -1, 0);
    }
  }
  const Tensor& in = file.tensors_.at(kReferenceInputs);
  const int64_t cols = in.shape[1];
  bool restart_inside = false;
  for (int64_t r = 0; r < in.shape[0]; ++r) {
    const float flag = in.data[r * cols];
    if (flag != 0.0f && flag != 1.0f) {
      fail("tensor \"reference.inputs\": row " + std::to_string(r) +
           " column 0 (episode start) must be 0 or 1, found " + std::to_string(flag));
    }
    if (r == 0 && flag != 1.0f) fail("tensor \"reference.inputs\": row 0 must start an episode");
    if (r > 0 && flag == 1.0f) restart_inside = true;
  }
  if (!restart_inside) {
    fail("tensor \"reference.inputs\": no episode start after row 0 (the format needs one)");
  }
  return file;
}

void WeightFile::checkReferenceReplay() {
  const Tensor& in = tensor(kReferenceInputs);
  const Tensor& expected = tensor(kReferenceOutputs);
  const int64_t rows = in.shape[0];
  std::vector<float> actual(static_cast<size_t>(rows * kOutputCols));
  Policy policy(*this);
  replaySequence(policy, in.data.data(), rows, actual.data());
  const float tol = config_.reference_tolerance;
  float max_diff = 0.0f;
  for (int64_t r = 0; r < rows; ++r) {
    for (int col = 0; col < kOutputCols; ++col) {
      const float a = actual[r * kOutputCols + col];
      const float e = expected.data[r * kOutputCols + col];
      if (std::isnan(a) && std::isnan(e)) continue;
      const float diff = std::fabs(a - e);
      if (!(diff <= tol)) {
        std::ostringstream msg;
        msg.precision(9);
        msg << "reference replay diverged at row " << r << ", column " << col << " ("
            << outputColumnName(col) << "): C++ " << a << " vs file " << e << " (|diff| " << diff;
        msg.precision(6);
        msg << " > tolerance " << tol << ")";
        fail(msg.str());
      }
      max_diff = std::max(max_diff, diff);
    }
  }
  reference_max_abs_diff_ = max_diff;
}

}  // namespace dual_memory_policy
