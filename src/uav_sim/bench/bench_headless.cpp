// Headless simulator throughput on one core: control steps/s (400 Hz physics, 20 substeps,
// controller, contacts, one 360-beam scan per step) with a forward action through the static
// layouts (auto-resetting), the lidar's share of a step, and the same with ODE-ray scans and in
// the dynamic and dense (paper's failure regime) layouts, which decided the lidar caster.
#include "uav_sim/layout.hpp"
#include "uav_sim/lidar.hpp"
#include "uav_sim/simulator.hpp"
#include "uav_sim/world.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <utility>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

void bench(const char* name, double value, const char* unit) {
  std::printf("BENCH {\"name\": \"%s\", \"value\": %.6g, \"unit\": \"%s\"}\n", name, value, unit);
}

struct Sample {
  int layout;
  uav_sim::VehicleState state;
};

struct RunResult {
  double steps_per_s = 0.0;
  uint64_t steps = 0, episodes = 0, goals = 0, crashes = 0;
  std::vector<Sample> samples;
};

// Steps a forward action for duration_s through `layouts`, resetting to the next one at each end.
RunResult run(const uav_sim::SimConfig& config, const std::vector<int>& layouts, double duration_s) {
  uav_sim::Simulator sim(config);
  const uav_sim::Setpoint forward{1.5, 0.0, 0.0, 0.0};
  RunResult r;
  size_t next = 0;
  sim.reset(layouts[next], 0);
  const auto t0 = Clock::now();
  double elapsed = 0.0;
  while (elapsed < duration_s) {
    for (int k = 0; k < 200; ++k) {
      sim.setSetpoint(forward);
      const uav_sim::StepInfo& info = sim.step();
      ++r.steps;
      if (r.steps % 97 == 0 && r.samples.size() < 512) r.samples.push_back({sim.episode().layout_id, sim.state()});
      if (info.done()) {
        ++r.episodes;
        r.goals += info.reached_goal;
        r.crashes += info.crashed || info.out_of_bounds;
        next = (next + 1) % layouts.size();
        sim.reset(layouts[next], r.episodes);
      }
    }
    elapsed = seconds(t0, Clock::now());
  }
  r.steps_per_s = static_cast<double>(r.steps) / elapsed;
  return r;
}

// Mean time of one scan (cast + noise) at the sampled states, in each sample's layout.
double scanMicros(const uav_sim::SimConfig& config, const std::vector<Sample>& samples, bool ode_rays) {
  std::map<int, std::unique_ptr<uav_sim::World>> worlds;
  for (const Sample& s : samples) {
    if (!worlds.count(s.layout)) {
      worlds[s.layout] = std::make_unique<uav_sim::World>(
          config.world, uav_sim::generateLayout(s.layout, config.world, config.vehicle.collision_radius_m), 0);
    }
  }
  uav_sim::Lidar lidar(config.lidar);
  uav_sim::BeamRanges ranges{};
  uav_sim::LidarScan scan;
  std::mt19937_64 rng(1);
  const int reps = 20;
  const auto a = Clock::now();
  for (int rep = 0; rep < reps; ++rep) {
    for (const Sample& s : samples) {
      const uav_sim::World& w = *worlds[s.layout];
      const Eigen::Matrix3d rot = s.state.orientation.toRotationMatrix();
      if (ode_rays) {
        lidar.castOdeRays(w.space(), s.state.position_m, rot, ranges);
      } else {
        lidar.castAnalytic(w.space(), s.state.position_m, rot, ranges);
      }
      lidar.finishScan(ranges, rng, 0.0, scan);
    }
  }
  return 1e6 * seconds(a, Clock::now()) / static_cast<double>(reps * samples.size());
}

}  // namespace

int main(int argc, char** argv) {
  const double duration_s = argc > 1 ? std::atof(argv[1]) : 3.0;
  const double side_s = duration_s / 3.0;  // each comparison run
  uav_sim::SimConfig analytic;
  uav_sim::SimConfig ode = analytic;
  ode.lidar.caster = uav_sim::LidarCaster::kOdeRays;
  const std::vector<int> statics = {0, 1, 2, 3, 4, 5};
  const std::vector<int> dynamics = {6, 7, 8, 9, 10, 11};

  const RunResult main_run = run(analytic, statics, duration_s);
  const double step_us = 1e6 / main_run.steps_per_s;
  const double scan_us = scanMicros(analytic, main_run.samples, false);
  const double ode_scan_us = scanMicros(analytic, main_run.samples, true);
  const double physics_us = step_us - scan_us;

  const RunResult static_ode = run(ode, statics, side_s);
  const RunResult dyn = run(analytic, dynamics, side_s);
  const RunResult dyn_ode = run(ode, dynamics, side_s);
  uav_sim::SimConfig dense = analytic;  // the paper's failure regime: 0.12 /m^2, 14 movers
  dense.world.obstacle_density_per_m2 = 0.12;
  dense.world.moving_obstacle_count = 14;
  uav_sim::SimConfig dense_ode = dense;
  dense_ode.lidar.caster = uav_sim::LidarCaster::kOdeRays;
  const RunResult dense_run = run(dense, dynamics, side_s);
  const RunResult dense_ode_run = run(dense_ode, dynamics, side_s);

  std::printf("uav_sim headless (1 thread, %.0f Hz physics, %d substeps/step, %d beams, forward 1.5 m/s)\n",
              analytic.physics_rate_hz, static_cast<int>(analytic.physics_rate_hz / analytic.control_rate_hz),
              uav_sim::kNumBeams);
  std::printf("  static layouts 0-5: %llu steps over %llu episodes (%llu goals, %llu crashed/out)\n",
              static_cast<unsigned long long>(main_run.steps), static_cast<unsigned long long>(main_run.episodes),
              static_cast<unsigned long long>(main_run.goals), static_cast<unsigned long long>(main_run.crashes));
  std::printf("  full step               %8.2f us -> %8.0f steps/s\n", step_us, main_run.steps_per_s);
  std::printf("  scan (analytic)         %8.2f us  = %.1f %% of a step\n", scan_us, 100.0 * scan_us / step_us);
  std::printf("  physics+control         %8.2f us -> %8.0f steps/s (step minus scan)\n", physics_us,
              1e6 / physics_us);
  std::printf("  scan (ODE rays)         %8.2f us\n", ode_scan_us);
  std::printf("  steps/s           analytic    ODE rays\n");
  std::printf("  static 0-5        %8.0f    %8.0f\n", main_run.steps_per_s, static_ode.steps_per_s);
  std::printf("  dynamic 6-11      %8.0f    %8.0f\n", dyn.steps_per_s, dyn_ode.steps_per_s);
  std::printf("  dense (0.12, 14)  %8.0f    %8.0f\n", dense_run.steps_per_s, dense_ode_run.steps_per_s);
  bench("sim.headless.steps_per_s", main_run.steps_per_s, "steps/s");
  bench("sim.headless.lidar_share", scan_us / step_us, "fraction");
  bench("sim.headless.physics_steps_per_s", 1e6 / physics_us, "steps/s");
  bench("sim.headless.scan_analytic_us", scan_us, "us");
  bench("sim.headless.scan_ode_rays_us", ode_scan_us, "us");
  bench("sim.headless.steps_per_s_ode_rays", static_ode.steps_per_s, "steps/s");
  bench("sim.headless.dynamic_steps_per_s", dyn.steps_per_s, "steps/s");
  bench("sim.headless.dynamic_steps_per_s_ode_rays", dyn_ode.steps_per_s, "steps/s");
  bench("sim.headless.dense_steps_per_s", dense_run.steps_per_s, "steps/s");
  bench("sim.headless.dense_steps_per_s_ode_rays", dense_ode_run.steps_per_s, "steps/s");
  return 0;
}
