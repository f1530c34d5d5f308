// policy_replay WEIGHTS IN.npy OUT.npy: streams a recorded observation table through the C++
// policy (no ROS master needed). IN is float32 (T, 1 + kObsDim = 372), column 0 = 1 where an episode starts;
// OUT is float32 (T, 10): mean(4), log_std(4), value, gate_mean (NaN without a gate).
#include <xtensor/xadapt.hpp>
#include <xtensor/xarray.hpp>
#include <xtensor/xnpy.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/weight_file.hpp"

namespace dmp = dual_memory_policy;

namespace {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Loads IN.npy as a row-major float32 (T, 1 + kObsDim = 372) table, refusing anything else by name.
std::vector<float> loadInput(const std::string& path, size_t& rows) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw InputError("cannot open " + path);
  xt::xarray<float, xt::layout_type::row_major> table;
  try {
    table = xt::load_npy<float>(stream);
  } catch (const std::runtime_error& e) {
    throw InputError(path + " is not a float32 .npy file: " + e.what());
  }
  if (stream.fail()) throw InputError(path + " is truncated (data shorter than its header says)");
  const size_t cols = 1 + dmp::kObsDim;
  if (table.dimension() != 2 || table.shape()[1] != cols || table.shape()[0] == 0) {
    std::string shape;
    for (size_t d : table.shape()) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    throw InputError(path + " must have shape (T >= 1, " + std::to_string(cols) + "), found (" +
                     shape + ")");
  }
  rows = table.shape()[0];
  std::vector<float> data(table.begin(), table.end());
  for (size_t r = 0; r < rows; ++r) {
    const float flag = data[r * cols];
    if (flag != 0.0f && flag != 1.0f) {
      throw InputError(path + ": row " + std::to_string(r) +
                       " column 0 (episode start) must be 0 or 1, found " + std::to_string(flag));
    }
    for (size_t c = 1; c < cols; ++c) {
      if (!std::isfinite(data[r * cols + c])) {
        throw InputError(path + ": row " + std::to_string(r) + " column " + std::to_string(c) +
                         " is not finite");
      }
    }
  }
  return data;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s WEIGHTS IN.npy OUT.npy\n", argv[0]);
    return 2;
  }
  try {
    const dmp::WeightFile weights = dmp::WeightFile::load(argv[1]);
    size_t rows = 0;
    const std::vector<float> in = loadInput(argv[2], rows);
    std::vector<float> out(rows * dmp::kOutputCols);
    dmp::Policy policy(weights);
    dmp::replaySequence(policy, in.data(), static_cast<int64_t>(rows), out.data());
    const std::vector<size_t> shape = {rows, static_cast<size_t>(dmp::kOutputCols)};
    xt::dump_npy(argv[3], xt::adapt(out, shape));
    std::printf("policy_replay: %zu rows through %s/%s (sha256 %s) -> %s\n", rows,
                dmp::variantName(weights.config().variant), dmp::fusionName(weights.config().fusion),
                weights.sha256Hex().c_str(), argv[3]);
    return 0;
  } catch (const dmp::WeightFileError& e) {
    std::fprintf(stderr, "policy_replay: weight file refused: %s\n", e.what());
  } catch (const InputError& e) {
    std::fprintf(stderr, "policy_replay: bad input: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "policy_replay: %s\n", e.what());
  }
  return 1;
}
