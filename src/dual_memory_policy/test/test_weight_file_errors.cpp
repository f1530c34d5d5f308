// Malformed weight files are refused with a message that names the fault. Each case is made
// from a good exported file; where a deeper check must be reached, the file is re-signed.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/weight_file.hpp"

namespace dmp = dual_memory_policy;
using nlohmann::json;
using Bytes = std::vector<uint8_t>;

namespace {

Bytes readFile(const std::string& model) {
  std::ifstream in(std::string(DMP_TEST_DATA_DIR) + "/" + model + ".uavw", std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

uint32_t headerLength(const Bytes& b) {
  uint32_t n;
  std::memcpy(&n, b.data() + 12, 4);
  return n;
}

std::string headerText(const Bytes& b) {
  return std::string(b.begin() + 16, b.begin() + 16 + headerLength(b));
}

Bytes tensorData(const Bytes& b) {
  return Bytes(b.begin() + 16 + headerLength(b), b.end() - 32);
}

void resign(Bytes& b) {
  const std::string hex = dmp::sha256Hex(b.data(), b.size() - 32);
  for (size_t i = 0; i < 32; ++i) {
    b[b.size() - 32 + i] = static_cast<uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  }
}

// A signed file from a header text and tensor data.
Bytes assemble(const std::string& header, const Bytes& data) {
  Bytes b = {'U', 'A', 'V', 'D', 'M', 'P', 'W', '1', 1, 0, 0, 0};
  const uint32_t n = static_cast<uint32_t>(header.size());
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(n >> (8 * i)));
  b.insert(b.end(), header.begin(), header.end());
  b.insert(b.end(), data.begin(), data.end());
  b.resize(b.size() + 32);
  resign(b);
  return b;
}

Bytes withHeader(const Bytes& good, const json& header) {
  return assemble(header.dump(), tensorData(good));
}

size_t dataOffsetOf(const Bytes& b, const std::string& name) {
  const json header = json::parse(headerText(b));
  for (const json& t : header["tensors"]) {
    if (t["name"] == name) return 16 + headerLength(b) + t["offset"].get<size_t>();
  }
  ADD_FAILURE() << "no tensor " << name;
  return 0;
}

// Asserts that the bytes are refused and that the message holds every fragment.
void expectRefused(const Bytes& bytes, const std::vector<std::string>& fragments) {
  try {
    dmp::WeightFile::fromBytes(bytes);
    ADD_FAILURE() << "file accepted, expected a refusal naming: " << fragments.front();
  } catch (const dmp::WeightFileError& e) {
    const std::string what = e.what();
    for (const std::string& f : fragments) {
      EXPECT_NE(what.find(f), std::string::npos) << "message \"" << what << "\" lacks \"" << f << "\"";
    }
  }
}

class WeightFileErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    good_ = readFile("dual_gate");
    ASSERT_GT(good_.size(), 1000u);
    header_ = json::parse(headerText(good_));
  }
  Bytes good_;
  json header_;
};

TEST_F(WeightFileErrors, test_good_file_is_accepted) {
  const dmp::WeightFile f = dmp::WeightFile::fromBytes(good_);
  EXPECT_EQ(f.config().variant, dmp::Variant::kDual);
  // Re-assembling with the re-serialised header keeps it acceptable: the edits below are the
  // only faults in their files.
  EXPECT_NO_THROW(dmp::WeightFile::fromBytes(withHeader(good_, header_)));
}

TEST_F(WeightFileErrors, test_truncated_file_is_refused_naming_both_sizes) {
  Bytes b = good_;
  b.resize(b.size() - 1000);
  expectRefused(b, {"file truncated: " + std::to_string(b.size()) + " bytes, header declares " +
                        std::to_string(good_.size())});
}

TEST_F(WeightFileErrors, test_file_shorter_than_preamble_is_refused) {
  expectRefused(Bytes(good_.begin(), good_.begin() + 10), {"file truncated: 10 bytes"});
}

TEST_F(WeightFileErrors, test_file_cut_inside_header_is_refused) {
  expectRefused(Bytes(good_.begin(), good_.begin() + 100), {"file truncated: 100 bytes"});
}

TEST_F(WeightFileErrors, test_trailing_bytes_are_refused) {
  Bytes b = good_;
  b.push_back(0);
  expectRefused(b, {"trailing data"});
}

TEST_F(WeightFileErrors, test_flipped_bit_in_tensor_data_fails_sha256) {
  Bytes b = good_;
  b[dataOffsetOf(b, "lstm.weight_ih_l0") + 1001] ^= 0x04;
  expectRefused(b, {"sha256 mismatch"});
}

TEST_F(WeightFileErrors, test_flipped_bit_in_stored_digest_fails_sha256) {
  Bytes b = good_;
  b[b.size() - 5] ^= 0x80;
  expectRefused(b, {"sha256 mismatch"});
}

TEST_F(WeightFileErrors, test_wrong_magic_is_refused) {
  Bytes b = good_;
  b[3] = 'X';
  expectRefused(b, {"bad magic"});
}

TEST_F(WeightFileErrors, test_wrong_version_is_refused) {
  Bytes b = good_;
  b[8] = 2;
  expectRefused(b, {"unsupported format version 2"});
}

TEST_F(WeightFileErrors, test_renamed_tensor_is_refused_naming_missing_and_unexpected) {
  for (json& t : header_["tensors"]) {
    if (t["name"] == "lstm.weight_hh_l0") t["name"] = "lstm.weight_hh_lO";
  }
  expectRefused(withHeader(good_, header_),
                {"missing tensor \"lstm.weight_hh_l0\" (expected shape [512, 128])",
                 "unexpected tensor \"lstm.weight_hh_lO\""});
}

TEST_F(WeightFileErrors, test_wrong_shape_is_refused_naming_expected_and_found) {
  for (json& t : header_["tensors"]) {
    if (t["name"] == "encoder.0.weight") t["shape"] = {371, 256};  // same byte count
  }
  expectRefused(withHeader(good_, header_),
                {"tensor \"encoder.0.weight\": expected shape [256, 371], found [371, 256]"});
}

TEST_F(WeightFileErrors, test_nan_weight_is_refused_naming_the_tensor) {
  Bytes b = good_;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(b.data() + dataOffsetOf(b, "transformer.layers.1.linear1.weight") + 4 * 77, &nan, 4);
  resign(b);
  expectRefused(b, {"tensor \"transformer.layers.1.linear1.weight\" holds a non-finite value",
                    "flat index 77"});
}

TEST_F(WeightFileErrors, test_changed_weight_fails_reference_replay_naming_row_and_column) {
  Bytes b = good_;
  float bias;
  const size_t at = dataOffsetOf(b, "critic.bias");
  std::memcpy(&bias, b.data() + at, 4);
  bias += 0.01f;
  std::memcpy(b.data() + at, &bias, 4);
  resign(b);
  expectRefused(b, {"reference replay diverged at row 0, column 8 (value)", "> tolerance 0.0001"});
}

TEST_F(WeightFileErrors, test_missing_header_key_is_refused) {
  header_.erase("window");
  expectRefused(withHeader(good_, header_), {"header: missing key \"window\""});
}

TEST_F(WeightFileErrors, test_wrongly_typed_header_value_is_refused) {
  header_["t_max"] = "600";
  expectRefused(withHeader(good_, header_), {"\"t_max\" must be an integer"});
}

TEST_F(WeightFileErrors, test_unknown_header_key_is_refused) {
  header_["learning_rate"] = 0.1;
  expectRefused(withHeader(good_, header_), {"unexpected key \"learning_rate\""});
}

TEST_F(WeightFileErrors, test_duplicate_header_key_is_refused) {
  std::string text = headerText(good_);
  text.insert(1, "\"window\": 64, ");
  expectRefused(assemble(text, tensorData(good_)), {"duplicate key \"window\""});
}

TEST_F(WeightFileErrors, test_unparsable_header_is_refused) {
  std::string text = headerText(good_);
  text.pop_back();  // the closing brace
  expectRefused(assemble(text, tensorData(good_)), {"header JSON does not parse"});
}

TEST_F(WeightFileErrors, test_non_contiguous_offsets_are_refused) {
  header_["tensors"][3]["offset"] = header_["tensors"][3]["offset"].get<uint64_t>() + 4;
  const std::string name = header_["tensors"][3]["name"];
  expectRefused(withHeader(good_, header_),
                {"tensor \"" + name + "\": offset", "offsets must be contiguous"});
}

TEST_F(WeightFileErrors, test_tensors_of_another_variant_are_refused) {
  header_["variant"] = "transformer";
  header_["fusion"] = nullptr;
  expectRefused(withHeader(good_, header_),
                {"variant transformer/none", "unexpected tensor \"lstm.weight_ih_l0\"", "\"gate.bias\""});
}

TEST_F(WeightFileErrors, test_fusion_that_does_not_match_the_tensors_is_refused) {
  header_["fusion"] = "concat";
  expectRefused(withHeader(good_, header_),
                {"missing tensor \"fuse.bias\"", "unexpected tensor \"gate.weight\""});
}

TEST_F(WeightFileErrors, test_observation_size_other_than_371_is_refused) {
  header_["obs_dim"] = 370;
  expectRefused(withHeader(good_, header_), {"\"obs_dim\" is 370, this format needs 371"});
}

TEST_F(WeightFileErrors, test_other_observation_version_is_refused_naming_both) {
  header_["obs_version"] = 2;  // the unit goal vector of the older layout
  expectRefused(withHeader(good_, header_), {"observation version 2, this build reads versions 3 to 4"});
  header_["obs_version"] = 5;  // a newer build's file
  expectRefused(withHeader(good_, header_), {"observation version 5, this build reads versions 3 to 4"});
  header_.erase("obs_version");  // a file from before the layout was versioned
  expectRefused(withHeader(good_, header_), {"observation version 1, this build reads versions 3 to 4"});
}

TEST_F(WeightFileErrors, test_versions_3_and_4_load_and_name_their_encoding) {
  for (const int version : {3, 4}) {
    header_["obs_version"] = version;
    EXPECT_EQ(dmp::WeightFile::fromBytes(withHeader(good_, header_)).config().obs_version, version);
  }
  // A swap between versions starts a fresh memory: the kept observations are in the old encoding.
  header_["obs_version"] = dmp::kOldestObsVersion;
  dmp::Policy current(dmp::WeightFile::fromBytes(good_));
  dmp::Policy older(dmp::WeightFile::fromBytes(withHeader(good_, header_)));
  dmp::Policy same(dmp::WeightFile::fromBytes(good_));
  const std::array<float, dmp::kObsDim> obs{};
  for (int t = 0; t < 5; ++t) current.step(obs);
  EXPECT_FALSE(older.continueFrom(current));
  EXPECT_EQ(older.stepIndex(), 0);
  EXPECT_TRUE(same.continueFrom(current));
  EXPECT_EQ(same.stepIndex(), 5);
}

TEST_F(WeightFileErrors, test_lax_reference_tolerance_is_refused) {
  header_["reference"]["tolerance"] = 0.5;
  expectRefused(withHeader(good_, header_), {"reference tolerance"});
}

TEST_F(WeightFileErrors, test_nan_gate_in_reference_outputs_of_gated_model_is_refused) {
  Bytes b = good_;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(b.data() + dataOffsetOf(b, "reference.outputs") + 4 * 9, &nan, 4);
  resign(b);
  expectRefused(b, {"tensor \"reference.outputs\" holds a non-finite value", "flat index 9"});
}

TEST(WeightFileLoad, test_missing_file_is_refused_naming_the_path) {
  try {
    dmp::WeightFile::load("/nonexistent/dir/p.uavw");
    ADD_FAILURE() << "no error";
  } catch (const dmp::WeightFileError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open weight file \"/nonexistent/dir/p.uavw\""),
              std::string::npos)
        << e.what();
  }
}

// An announced file: its whole-file SHA-256 and version must match the announce.
class WeightFileAnnounced : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::string(DMP_TEST_DATA_DIR) + "/dual_gate.uavw";
    const Bytes b = readFile("dual_gate");
    sha_ = dmp::sha256Hex(b.data(), b.size());
    version_ = json::parse(headerText(b))["policy_version"].get<int64_t>();
  }
  std::string path_, sha_;
  int64_t version_ = 0;
};

TEST_F(WeightFileAnnounced, test_matching_sha_and_version_are_accepted) {
  EXPECT_EQ(dmp::WeightFile::loadAnnounced(path_, sha_, version_).config().policy_version, version_);
}

TEST_F(WeightFileAnnounced, test_other_sha_is_refused_naming_path_and_both_digests) {
  const std::string other(64, '0');
  try {
    dmp::WeightFile::loadAnnounced(path_, other, version_);
    ADD_FAILURE() << "accepted";
  } catch (const dmp::WeightFileError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find(path_ + ": SHA-256 " + sha_ + " differs from the announced " + other), 0u) << what;
  }
}

TEST_F(WeightFileAnnounced, test_other_version_is_refused_naming_both_versions) {
  try {
    dmp::WeightFile::loadAnnounced(path_, sha_, version_ + 1);
    ADD_FAILURE() << "accepted";
  } catch (const dmp::WeightFileError& e) {
    EXPECT_NE(std::string(e.what()).find("holds policy version " + std::to_string(version_) + ", announced " +
                                         std::to_string(version_ + 1)),
              std::string::npos)
        << e.what();
  }
}

TEST(WeightFileSha, test_sha256_of_known_string) {
  const std::string abc = "abc";
  EXPECT_EQ(dmp::sha256Hex(reinterpret_cast<const uint8_t*>(abc.data()), abc.size()),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
