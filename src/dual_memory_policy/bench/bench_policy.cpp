// Benchmark of the C++ policy step (DESIGN 5): per-step latency of one stream per variant (dual
// with the gate; the other fusions too) and the per-environment cost of stepping 16 streams at
// once. Episodes run to t_max (600) as in flight, so the attention window is full for most
// steps; observations cycle through the weight file's reference inputs.
//
//   bench_policy [--weights-dir DIR] [--steps N] [--warmup N]
//
// Prints a table and BENCH lines: policy.<variant>.step_median / .step_p99 / .step_max (us),
// policy.<variant>.batched16_per_env (us); and the observation builder's cost per version,
// observation.v<N>.build_median (us): one 360-beam scan into the 371 inputs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "dual_memory_policy/observation.hpp"
#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/weight_file.hpp"

namespace dmp = dual_memory_policy;
using Clock = std::chrono::steady_clock;

namespace {

struct Stats {
  double median_us, p99_us, max_us;
};

Stats summarise(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  const auto at = [&](double q) { return us[static_cast<size_t>(q * (us.size() - 1))]; };
  return {at(0.5), at(0.99), us.back()};
}

void benchLine(const std::string& name, double value, const char* unit) {
  std::printf("BENCH {\"name\": \"%s\", \"value\": %.3f, \"unit\": \"%s\"}\n", name.c_str(), value,
              unit);
}

// Observation rows (without the start flag) of the file's reference inputs.
std::vector<float> observationPool(const dmp::WeightFile& file) {
  const dmp::Tensor& in = file.tensor(dmp::kReferenceInputs);
  const int64_t rows = in.shape[0];
  std::vector<float> pool(static_cast<size_t>(rows) * dmp::kObsDim);
  for (int64_t r = 0; r < rows; ++r) {
    std::memcpy(&pool[r * dmp::kObsDim], &in.data[r * (1 + dmp::kObsDim) + 1],
                sizeof(float) * dmp::kObsDim);
  }
  return pool;
}

Stats benchSingle(const dmp::WeightFile& file, int warmup, int steps, float& sink) {
  const std::vector<float> pool = observationPool(file);
  const int rows = static_cast<int>(pool.size() / dmp::kObsDim);
  dmp::Policy policy(file);
  for (int t = 0; t < warmup; ++t) sink += policy.step(&pool[(t % rows) * dmp::kObsDim]).value;
  std::vector<double> us(steps);
  for (int t = 0; t < steps; ++t) {
    const float* obs = &pool[((warmup + t) % rows) * dmp::kObsDim];
    const auto t0 = Clock::now();
    sink += policy.step(obs).value;
    us[t] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  }
  return summarise(us);
}

// Median wall time of one batched step divided by the stream count.
double benchBatched(const dmp::WeightFile& file, int streams, int warmup, int steps, float& sink) {
  const std::vector<float> pool = observationPool(file);
  const int rows = static_cast<int>(pool.size() / dmp::kObsDim);
  dmp::PolicyBatch batch(file, streams);
  std::vector<float> obs(static_cast<size_t>(streams) * dmp::kObsDim);
  std::vector<dmp::PolicyOutput> out(streams);
  const auto fill = [&](int t) {
    for (int s = 0; s < streams; ++s) {
      std::memcpy(&obs[s * dmp::kObsDim], &pool[((t + 11 * s) % rows) * dmp::kObsDim],
                  sizeof(float) * dmp::kObsDim);
    }
  };
  // Streams start at different episode steps, like environments that reset at different times.
  for (int t = 0; t < warmup; ++t) {
    for (int s = 0; s < streams; ++s) {
      if (t == s * 7) batch.reset(s);
    }
    fill(t);
    batch.step(obs.data(), out.data());
  }
  std::vector<double> us(steps);
  for (int t = 0; t < steps; ++t) {
    fill(warmup + t);
    const auto t0 = Clock::now();
    batch.step(obs.data(), out.data());
    us[t] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    sink += out[t % streams].value;
  }
  return summarise(us).median_us / streams;
}

// Median time of one buildObservation call (samples of 100 calls, so the clock's cost is
// spread) on a scan whose ranges sweep 0.2-6 m, with no-return and too-close beams among them.
double benchObservation(int obs_version, int samples, float& sink) {
  std::array<float, dmp::kLidarBins> ranges{};
  for (int i = 0; i < dmp::kLidarBins; ++i) ranges[i] = 0.2f + 5.8f * static_cast<float>(i % 97) / 96.0f;
  ranges[7] = INFINITY;
  ranges[11] = 0.01f;
  dmp::ScanView scan;
  scan.ranges_m = ranges.data();
  scan.count = dmp::kLidarBins;
  dmp::VehicleView vehicle;
  vehicle.orientation = {0.99, 0.01, -0.02, 0.1};
  vehicle.linear_velocity_body_mps = {1.2, -0.3, 0.1};
  vehicle.position_m = {4.0, 0.5, 1.5};
  const dmp::Vector3 goal{28.5, 0.0, 1.5};
  const std::array<float, dmp::kActDim> limits{3.0f, 1.0f, 1.0f, 1.0f};
  dmp::Observation obs{};
  constexpr int kCallsPerSample = 100;
  std::vector<double> us(samples);
  for (int k = 0; k < samples; ++k) {
    const auto t0 = Clock::now();
    for (int c = 0; c < kCallsPerSample; ++c) {
      ranges[c % dmp::kLidarBins] += 1e-6f;  // a new scan each call: nothing to hoist out
      dmp::buildObservation(scan, vehicle, goal, limits, obs_version, obs);
      sink += obs[c % dmp::kObsDim];
    }
    us[k] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / kCallsPerSample;
  }
  return summarise(us).median_us;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = DMP_WEIGHTS_DIR;
  int steps = 3000, warmup = 300;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--weights-dir") dir = argv[i + 1];
    else if (flag == "--steps") steps = std::max(100, std::atoi(argv[i + 1]));
    else if (flag == "--warmup") warmup = std::max(0, std::atoi(argv[i + 1]));
    else {
      std::fprintf(stderr, "usage: %s [--weights-dir DIR] [--steps N] [--warmup N]\n", argv[0]);
      return 2;
    }
  }
  constexpr int kStreams = 16;
  struct Case {
    const char* name;
    const char* file;
  };
  const Case cases[] = {{"mlp", "mlp"},          {"lstm", "lstm"},         {"transformer", "transformer"},
                        {"dual", "dual_gate"},   {"dual_sum", "dual_sum"}, {"dual_concat", "dual_concat"}};
  std::printf("C++ policy step (Eigen %d.%d.%d, float32, AVX2/FMA), one thread, W=64, t_max=600; "
              "%d steps after %d warm-up; batched: %d streams\n",
              EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, steps, warmup, kStreams);
  std::printf("%-12s %10s %9s %9s %18s\n", "variant", "median us", "p99 us", "max us",
              "batched16 us/env");
  float sink = 0.0f;
  try {
    for (const Case& c : cases) {
      const dmp::WeightFile file = dmp::WeightFile::load(dir + "/" + c.file + ".uavw");
      const Stats s = benchSingle(file, warmup, steps, sink);
      const double per_env = benchBatched(file, kStreams, 100, std::max(200, steps / 5), sink);
      std::printf("%-12s %10.1f %9.1f %9.1f %18.1f\n", c.name, s.median_us, s.p99_us, s.max_us,
                  per_env);
      const std::string p = std::string("policy.") + c.name;
      benchLine(p + ".step_median", s.median_us, "us");
      benchLine(p + ".step_p99", s.p99_us, "us");
      benchLine(p + ".step_max", s.max_us, "us");
      benchLine(p + ".batched16_per_env", per_env, "us");
    }
    std::printf("\nobservation builder (one 360-beam scan -> %d inputs), median per call:\n", dmp::kObsDim);
    for (int version = dmp::kOldestObsVersion; version <= dmp::kObsVersion; ++version) {
      const double us = benchObservation(version, std::max(100, steps / 10), sink);
      std::printf("  v%d %.2f us\n", version, us);
      benchLine("observation.v" + std::to_string(version) + ".build_median", us, "us");
    }
  } catch (const dmp::WeightFileError& e) {
    std::fprintf(stderr, "bench_policy: %s\n", e.what());
    return 1;
  }
  return sink == 12345.678f ? 3 : 0;  // keeps the outputs observable to the optimiser
}
