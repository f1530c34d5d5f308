// Reader of the policy weight file (docs/weight_format.md, version 1). A WeightFile exists only
// after every check passed, the replay of the embedded reference sequences included, so a
// Policy built from one computes what the trainer's model computes.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "dual_memory_policy/model_config.hpp"

namespace dual_memory_policy {

// Every refusal of a weight file; what() names the fault (tensor, shapes, row/column, ...).
class WeightFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Tensor {
  std::vector<int64_t> shape;
  std::vector<float> data;  // C order
  int64_t numel() const { return static_cast<int64_t>(data.size()); }
};

constexpr char kWeightFileMagic[9] = "UAVDMPW1";
constexpr uint32_t kWeightFileVersion = 1;
constexpr char kReferenceInputs[] = "reference.inputs";
constexpr char kReferenceOutputs[] = "reference.outputs";

class WeightFile {
 public:
  // Reads and fully checks a file; throws WeightFileError (unreadable file included).
  static WeightFile load(const std::string& path);
  // Same checks on a file's bytes.
  static WeightFile fromBytes(const std::vector<uint8_t>& bytes);
  // A file a trainer announced with the SHA-256 (hex) of the whole file and its policy version:
  // hashes and parses the same bytes (the file cannot change in between), checks the version
  // and the observation/action sizes, then everything load() checks. The producers' one way of
  // adopting an announced file.
  static WeightFile loadAnnounced(const std::string& path, const std::string& sha256_hex, int64_t version);
  // The same checks on an announced file's bytes that came otherwise (in blob pieces); errors
  // name `source`.
  static WeightFile fromAnnouncedBytes(const std::vector<uint8_t>& bytes, const std::string& sha256_hex,
                                       int64_t version, const std::string& source);

  const ModelConfig& config() const { return config_; }
  const std::string& sha256Hex() const { return sha256_hex_; }
  bool has(const std::string& name) const { return tensors_.count(name) != 0; }
  // Throws WeightFileError if absent.
  const Tensor& tensor(const std::string& name) const;
  const float* data(const std::string& name) const { return tensor(name).data.data(); }
  // The largest |C++ - reference| seen while replaying the reference sequences.
  float referenceMaxAbsDiff() const { return reference_max_abs_diff_; }

 private:
  WeightFile() = default;
  // All checks up to finiteness; the reference replay needs a parsed file to build a model.
  static WeightFile parseAndCheckStructure(const std::vector<uint8_t>& bytes);
  void checkReferenceReplay();

  ModelConfig config_;
  std::map<std::string, Tensor> tensors_;
  std::string sha256_hex_;
  float reference_max_abs_diff_ = 0.0f;
};

// The model tensors (name -> shape) a file of this configuration must hold besides the two
// reference tensors (docs/model.md); list order in the file is free.
std::map<std::string, std::vector<int64_t>> expectedModelTensors(const ModelConfig& config);

// Hex SHA-256 (OpenSSL EVP) of a byte range.
std::string sha256Hex(const uint8_t* data, size_t size);

}  // namespace dual_memory_policy
