// Headless simulator throughput on one core: control steps/s (400 Hz physics, 20 substeps,
// controller, contacts, one 360-beam scan per step) with a forward action through the static
// layouts (auto-resetting), the lidar's share of a step, and the ODE-ray caster for comparison.
#include "uav_sim/layout.hpp"
#include "uav_sim/lidar.hpp"
#include "uav_sim/simulator.hpp"
#include "uav_sim/world.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

void bench(const char* name, double value, const char* unit) {
  std::printf("BENCH {\"name\": \"%s\", \"value\": %.6g, \"unit\": \"%s\"}\n", name, value, unit);
}

}  // namespace

int main(int argc, char** argv) {
  const double duration_s = argc > 1 ? std::atof(argv[1]) : 3.0;
  uav_sim::SimConfig config;
  uav_sim::Simulator sim(config);
  const uav_sim::Setpoint forward{1.5, 0.0, 0.0, 0.0};

  // Full steps, auto-resetting through layouts 0..5; sample states for the scan timing below.
  std::vector<uav_sim::VehicleState> samples;
  uint64_t steps = 0, episodes = 0, goals = 0, crashes = 0;
  int layout = 0;
  sim.reset(layout, 0);
  const auto t0 = Clock::now();
  double elapsed = 0.0;
  while (elapsed < duration_s) {
    for (int k = 0; k < 200; ++k) {
      sim.setSetpoint(forward);
      const uav_sim::StepInfo& info = sim.step();
      ++steps;
      if (steps % 97 == 0 && samples.size() < 512) samples.push_back(sim.state());
      if (info.done()) {
        ++episodes;
        goals += info.reached_goal;
        crashes += info.crashed || info.out_of_bounds;
        layout = (layout + 1) % uav_sim::kNumStaticLayouts;
        sim.reset(layout, episodes);
      }
    }
    elapsed = seconds(t0, Clock::now());
  }
  const double step_us = 1e6 * elapsed / static_cast<double>(steps);

  // Scan cost at the sampled states: analytic (what step() uses) and ODE rays, on layout 0.
  uav_sim::World world(config.world, uav_sim::generateLayout(0, config.world, config.vehicle.collision_radius_m), 0);
  uav_sim::Lidar lidar(config.lidar);
  uav_sim::BeamRanges ranges{};
  std::mt19937_64 rng(1);
  uav_sim::LidarScan scan;
  const int reps = 20;
  auto timeScans = [&](bool ode) {
    const auto a = Clock::now();
    for (int r = 0; r < reps; ++r) {
      for (const auto& s : samples) {
        const Eigen::Matrix3d rot = s.orientation.toRotationMatrix();
        if (ode) {
          lidar.castOdeRays(world.space(), s.position_m, rot, ranges);
        } else {
          lidar.castAnalytic(world.space(), s.position_m, rot, ranges);
        }
        lidar.finishScan(ranges, rng, 0.0, scan);
      }
    }
    return 1e6 * seconds(a, Clock::now()) / static_cast<double>(reps * samples.size());
  };
  const double analytic_us = timeScans(false);
  const double ode_us = timeScans(true);
  const double physics_us = std::max(step_us - analytic_us, 1e-9);

  std::printf("uav_sim headless (1 thread, %.0f Hz physics, %d substeps/step, %d beams)\n",
              config.physics_rate_hz, sim.substepsPerStep(), uav_sim::kNumBeams);
  std::printf("  %llu steps in %.2f s over %llu episodes (%llu goals, %llu crashes/out)\n",
              static_cast<unsigned long long>(steps), elapsed, static_cast<unsigned long long>(episodes),
              static_cast<unsigned long long>(goals), static_cast<unsigned long long>(crashes));
  std::printf("  full step             %8.2f us  -> %8.0f steps/s\n", step_us, 1e6 / step_us);
  std::printf("  analytic scan         %8.2f us  (%.1f %% of a step)\n", analytic_us, 100.0 * analytic_us / step_us);
  std::printf("  physics+control only  %8.2f us  -> %8.0f steps/s (step minus scan)\n", physics_us, 1e6 / physics_us);
  std::printf("  ODE-ray scan          %8.2f us  -> a step with ODE rays would run %.0f steps/s\n", ode_us,
              1e6 / (physics_us + ode_us));
  bench("sim.headless.steps_per_s", 1e6 / step_us, "steps/s");
  bench("sim.headless.lidar_share", analytic_us / step_us, "fraction");
  bench("sim.headless.physics_steps_per_s", 1e6 / physics_us, "steps/s");
  bench("sim.headless.scan_analytic_us", analytic_us, "us");
  bench("sim.headless.scan_ode_rays_us", ode_us, "us");
  bench("sim.headless.steps_per_s_with_ode_rays", 1e6 / (physics_us + ode_us), "steps/s");
  return 0;
}
