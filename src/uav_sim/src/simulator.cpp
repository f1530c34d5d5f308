// Simulator: episode set-up, the substep loop (controller -> rotors -> contacts -> ODE step ->
// movers), contact/termination bookkeeping, scan and reward.
#include "uav_sim/simulator.hpp"

#include "random.hpp"
#include "uav_sim/controller.hpp"
#include "uav_sim/endpoints.hpp"
#include "uav_sim/lidar.hpp"
#include "uav_sim/quadrotor.hpp"
#include "uav_sim/reward.hpp"
#include "uav_sim/world.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace uav_sim {
namespace {

constexpr uint64_t kEpisodeSalt = 0x455049534F444500ULL;

double yawOf(const Eigen::Matrix3d& r) { return std::atan2(r(1, 0), r(0, 0)); }

}  // namespace

struct Simulator::Impl {
  explicit Impl(const SimConfig& c)
      : config(c), controller(c.controller, c.vehicle), lidar(c.lidar) {
    if (!(c.physics_rate_hz > 0.0) || !(c.control_rate_hz > 0.0)) {
      throw std::invalid_argument("physics_rate_hz and control_rate_hz must be positive");
    }
    const double ratio = c.physics_rate_hz / c.control_rate_hz;
    substeps = static_cast<int>(std::lround(ratio));
    if (substeps < 1 || std::abs(ratio - substeps) > 1e-9) {
      throw std::invalid_argument("physics_rate_hz must be an integer multiple of control_rate_hz");
    }
    if (c.reward.progress_mode < 0 || c.reward.progress_mode > 2) {
      throw std::invalid_argument(
          "reward.progress_mode must be 0 (distance), 1 (potential) or 2 (corridor distance)");
    }
    // Reward weights are costs (>= 0); widths and the goal radius are lengths (> 0).
    using Named = std::pair<const char*, double>;
    for (const auto& [name, value] : {Named{"progress_lateral_weight", c.reward.progress_lateral_weight},
                                      {"progress_time_cost", c.reward.progress_time_cost},
                                      {"altitude_cost", c.reward.altitude_cost},
                                      {"lateral_cost", c.reward.lateral_cost},
                                      {"goal_shaping_coeff", c.reward.goal_shaping_coeff},
                                      {"clearance_cost", c.reward.clearance_cost}}) {
      if (!(value >= 0.0) || !std::isfinite(value)) {
        throw std::invalid_argument(std::string("reward.") + name + " must be finite and >= 0");
      }
    }
    for (const auto& [name, value] : {Named{"goal_shaping_width_m", c.reward.goal_shaping_width_m},
                                      {"clearance_m", c.reward.clearance_m},
                                      {"goal_radius_m", c.reward.goal_radius_m}}) {
      if (!(value > 0.0) || !std::isfinite(value)) {
        throw std::invalid_argument(std::string("reward.") + name + " must be finite and > 0");
      }
    }
    validateEndpointOptions(c.world);
    next_world = episodeWorldParams(c);
    validateEpisodeWorldParams(next_world);
    dt_s = 1.0 / c.physics_rate_hz;
    configured_goal_radius_m = c.reward.goal_radius_m;
  }

  // At a reset, before its layout is looked up: setEpisodeWorldParams' values take over.
  void applyNextWorld() {
    WorldParams& w = config.world;
    if (w.obstacle_density_per_m2 != next_world.obstacle_density_per_m2 ||
        w.moving_obstacle_count != next_world.moving_obstacle_count) {
      layouts.clear();  // generated with the old density and count
    }
    w.obstacle_density_per_m2 = next_world.obstacle_density_per_m2;
    w.moving_obstacle_count = next_world.moving_obstacle_count;
    w.moving_obstacle_speed_mps = next_world.moving_obstacle_speed_mps;  // read by World's constructor
    config.lidar.noise_sd_m = next_world.lidar_noise_sd_m;
    lidar.setNoiseSd(next_world.lidar_noise_sd_m);
  }

  const Layout& cachedLayout(int layout_id) {
    auto it = layouts.find(layout_id);
    if (it == layouts.end()) {
      it = layouts.emplace(layout_id, generateLayout(layout_id, config.world, config.vehicle.collision_radius_m)).first;
    }
    return it->second;
  }

  double time() const { return static_cast<double>(substep_count) * dt_s; }

  EpisodeStart begin(const Layout& layout, const Eigen::Vector3d& start, double yaw, const Eigen::Vector3d& goal,
                     uint64_t seed) {
    ensureOdeInitialised();
    std::mt19937_64 rng(mixSeed(seed ^ kEpisodeSalt));
    const uint64_t mover_seed = rng();
    noise_rng.seed(rng());
    ode_seed = static_cast<unsigned long>(rng() & 0xFFFFFFFFULL);
    other_noise_rng.seed(rng());
    quad.reset();
    world.reset();
    world = std::make_unique<World>(config.world, layout, mover_seed);
    quad = std::make_unique<Quadrotor>(world->odeWorld(), config.vehicle, start, yaw);
    dRandSetSeed(ode_seed);
    controller.reset(yaw);
    setpoint = Setpoint{};
    last_setpoint_time_s = time();
    holding = false;
    prev_step_contact = false;
    contact_steps_in_row = 0;
    prev_goal_distance_m = progressDistance(config.reward, start - goal);
    prev_velocity_mps.setZero();
    config.reward.goal_radius_m = next_goal_radius_m > 0.0 ? next_goal_radius_m : configured_goal_radius_m;
    last = StepInfo{};
    episode.episode_id = ++episode_counter;
    episode.layout_id = layout.id;
    episode.seed = seed;
    episode.start_m = start;
    episode.start_yaw_rad = yaw;
    episode.goal_m = goal;
    takeScan();
    return episode;
  }

  void takeScan() {
    if (config.lidar.caster == LidarCaster::kOdeRays) {
      lidar.castOdeRays(world->space(), quad->position_m(), quad->rotation(), true_ranges);
    } else {
      lidar.castAnalytic(world->space(), quad->position_m(), quad->rotation(), true_ranges);
    }
    lidar.finishScan(true_ranges, noise_rng, time(), scan);
  }

  ControlTarget target(const Eigen::Vector3d& pos, const Eigen::Matrix3d& r) {
    ControlTarget t;
    if (!holding && time() - last_setpoint_time_s > config.controller.setpoint_timeout_s) {
      holding = true;
      hold_position_m = pos;
    }
    if (holding) {
      t.hold_position = true;
      t.hold_position_m = hold_position_m;
      return t;
    }
    // base_stabilized -> odom: rotate by the current yaw only.
    const double yaw = yawOf(r);
    const double c = std::cos(yaw), s = std::sin(yaw);
    t.velocity_world_mps = Eigen::Vector3d(c * setpoint.vx_mps - s * setpoint.vy_mps,
                                           s * setpoint.vx_mps + c * setpoint.vy_mps, setpoint.vz_mps);
    t.yaw_rate_radps = setpoint.yaw_rate_radps;
    return t;
  }

  // The terminal cause after one substep, in this order: floor, tilt, leaving the corridor
  // (back, front, roof, side), goal; kNone if the episode goes on.
  EpisodeOutcome terminalCause(const ContactSummary& contact, const ControlInput& kin, double cos_crash_tilt) const {
    const WorldParams& wp = config.world;
    const Eigen::Vector3d& p = kin.position_m;
    if (contact.floor) return EpisodeOutcome::kCrashedFloor;
    if (kin.rotation(2, 2) < cos_crash_tilt) return EpisodeOutcome::kCrashedTilt;
    if (p.x() < 0.0) return EpisodeOutcome::kOutBack;
    if (p.x() > wp.length_m) return EpisodeOutcome::kOutFront;
    if (p.z() > wp.height_m) return EpisodeOutcome::kOutRoof;
    // The side walls stop the vehicle; only a tunnelling through one gets here.
    if (std::abs(p.y()) > 0.5 * wp.width_m) return EpisodeOutcome::kOutSide;
    if ((p - episode.goal_m).norm() <= config.reward.goal_radius_m) return EpisodeOutcome::kReachedGoal;
    return EpisodeOutcome::kNone;
  }

  const StepInfo& step() {
    if (last.done()) throw std::logic_error("Simulator::step() after the episode ended: call reset()");
    ensureOdeInitialised();
    const RewardParams& rp = config.reward;
    bool any_contact = false;  // obstacles and walls; the floor is a crash, not a contact
    EpisodeOutcome outcome = EpisodeOutcome::kNone;  // the first terminal cause wins
    const double cos_crash_tilt = std::cos(rp.crash_tilt_rad);
    ControlInput kin = quad->kinematics();
    bool finite = true;
    for (int k = 0; k < substeps; ++k) {
      const Eigen::Vector4d cmd = controller.update(target(kin.position_m, kin.rotation), kin, dt_s);
      quad->applyRotorCommands(cmd, dt_s);
      const ContactSummary contact = world->collide(quad->geom(), quad->body());
      // QuickStep (iterative LCP) measured ~20 % faster than dWorldStep here. It reorders
      // constraints with ODE's process-global RNG: keep this simulator's own stream.
      dRandSetSeed(ode_seed);
      dWorldQuickStep(world->odeWorld(), dt_s);
      ode_seed = dRandGetSeed();
      world->advanceMovers(dt_s);
      ++substep_count;
      any_contact = any_contact || contact.obstacle;

      kin = quad->kinematics();
      if (!(kin.position_m.allFinite() && kin.velocity_world_mps.allFinite() && kin.rotation.allFinite() &&
            kin.angular_velocity_body_radps.allFinite())) {
        // Never expected with soft contacts; ends the episode defined-ly.
        if (outcome == EpisodeOutcome::kNone) outcome = EpisodeOutcome::kCrashedNonFinite;
        finite = false;
        break;
      }
      if (outcome != EpisodeOutcome::kNone) continue;
      outcome = terminalCause(contact, kin, cos_crash_tilt);
    }
    // A press is one collision event lasting crash_contact_s: counted in whole control steps, so
    // the soft contact's substep jitter neither resets nor shortens it.
    contact_steps_in_row = any_contact ? contact_steps_in_row + 1 : 0;
    if (outcome == EpisodeOutcome::kNone &&
        contact_steps_in_row * substeps * dt_s >= rp.crash_contact_s - 0.5 * dt_s) {
      outcome = EpisodeOutcome::kCrashedPress;
    }
    if (finite) takeScan();

    StepInfo info;
    info.step = last.step + 1;
    info.in_contact = any_contact;
    info.collided = any_contact && !prev_step_contact;
    info.crashed = isCrash(outcome);
    info.out_of_bounds = isOutOfBounds(outcome);
    info.reached_goal = outcome == EpisodeOutcome::kReachedGoal;
    info.terminated = outcome != EpisodeOutcome::kNone;
    info.truncated = !info.terminated && info.step >= rp.t_max_steps;
    if (info.truncated) outcome = EpisodeOutcome::kTimeout;
    info.outcome = outcome;
    prev_step_contact = any_contact;

    const Eigen::Matrix3d& r = kin.rotation;
    RewardInputs ri;
    ri.prev_goal_distance_m = prev_goal_distance_m;
    ri.goal_distance_m = progressDistance(rp, kin.position_m - episode.goal_m);
    ri.altitude_error_m = std::abs(kin.position_m.z() - episode.goal_m.z());
    ri.lateral_error_m = std::abs(kin.position_m.y() - episode.goal_m.y());
    if (rp.clearance_cost > 0.0) {  // off (the default): no pass over the beams per step
      ri.nearest_return_m = *std::min_element(true_ranges.begin(), true_ranges.end());
    }
    ri.roll_rad = std::atan2(r(2, 1), r(2, 2));
    ri.pitch_rad = -std::asin(std::clamp(r(2, 0), -1.0, 1.0));
    ri.velocity_world_mps = kin.velocity_world_mps;
    ri.prev_velocity_world_mps = prev_velocity_mps;
    ri.collided = info.collided;
    ri.reached_goal = info.reached_goal;
    ri.crashed_or_out = info.crashed || info.out_of_bounds;
    ri.terminated = info.terminated;
    info.reward = computeReward(rp, ri);
    prev_goal_distance_m = ri.goal_distance_m;
    prev_velocity_mps = ri.velocity_world_mps;
    last = info;
    return last;
  }

  SimConfig config;
  int substeps = 20;
  double dt_s = 0.0025;
  std::map<int, Layout> layouts;  // generated once per id (ordered: deterministic iteration)
  std::unique_ptr<World> world;   // declared before quad: quad's body is destroyed first
  std::unique_ptr<Quadrotor> quad;
  Controller controller;
  Lidar lidar;
  std::mt19937_64 noise_rng;
  std::mt19937_64 other_noise_rng;   // castScan's
  std::vector<double> other_ranges;  // castScan's true ranges
  unsigned long ode_seed = 0;
  BeamRanges true_ranges{};
  LidarScan scan;
  StepInfo last;
  EpisodeStart episode;
  uint64_t substep_count = 0;
  uint32_t episode_counter = 0;
  Setpoint setpoint;
  double last_setpoint_time_s = 0.0;
  bool holding = false;
  Eigen::Vector3d hold_position_m = Eigen::Vector3d::Zero();
  uint64_t rejected = 0;
  bool prev_step_contact = false;
  int contact_steps_in_row = 0;
  double prev_goal_distance_m = 0.0;
  Eigen::Vector3d prev_velocity_mps = Eigen::Vector3d::Zero();
  double configured_goal_radius_m = 0.3;
  double next_goal_radius_m = 0.0;  // 0: the configured one
  EpisodeWorldParams next_world;    // taken at the next reset
};

Simulator::Simulator(const SimConfig& config) : impl_(std::make_unique<Impl>(config)) { reset(0, 0); }

Simulator::~Simulator() = default;

EpisodeStart Simulator::reset(int layout_id, uint64_t seed) {
  if (!isValidLayout(layout_id)) throw std::invalid_argument("invalid layout id " + std::to_string(layout_id));
  impl_->applyNextWorld();
  const Layout& layout = impl_->cachedLayout(layout_id);
  std::mt19937_64 rng(mixSeed(seed) ^ mixSeed(static_cast<uint64_t>(layout_id)));
  const Endpoints e = drawEndpoints(rng, layout, impl_->config.world, impl_->config.vehicle.collision_radius_m);
  return impl_->begin(layout, e.start_m, 0.0, e.goal_m, seed);
}

EpisodeStart Simulator::reset(const CustomEpisode& custom, uint64_t seed) {
  impl_->applyNextWorld();
  return impl_->begin(custom.layout, custom.start_m, custom.start_yaw_rad, custom.goal_m, seed);
}

bool Simulator::setSetpoint(const Setpoint& sp) {
  const double v[4] = {sp.vx_mps, sp.vy_mps, sp.vz_mps, sp.yaw_rate_radps};
  for (const double x : v) {
    if (!std::isfinite(x) || std::abs(x) > impl_->config.controller.absurd_setpoint_limit) {
      ++impl_->rejected;
      return false;
    }
  }
  impl_->setpoint = impl_->controller.limitSetpoint(sp);
  impl_->last_setpoint_time_s = impl_->time();
  impl_->holding = false;
  return true;
}

const StepInfo& Simulator::step() { return impl_->step(); }
const LidarScan& Simulator::scan() const { return impl_->scan; }

void Simulator::castScan(RayLidar& lidar, std::vector<float>& ranges_m) {
  ensureOdeInitialised();
  lidar.cast(impl_->world->space(), impl_->quad->position_m(), impl_->quad->rotation(), impl_->other_ranges);
  const LidarParams& params = impl_->config.lidar;
  const Ziggurat& gauss = Ziggurat::instance();
  ranges_m.resize(impl_->other_ranges.size());
  for (size_t i = 0; i < ranges_m.size(); ++i) {
    ranges_m[i] = finishRange(impl_->other_ranges[i], params.noise_sd_m * gauss(impl_->other_noise_rng), params);
  }
}
VehicleState Simulator::state() const { return impl_->quad->state(); }
const StepInfo& Simulator::lastStep() const { return impl_->last; }
const EpisodeStart& Simulator::episode() const { return impl_->episode; }
double Simulator::time_s() const { return impl_->time(); }
bool Simulator::holdingPosition() const { return impl_->holding; }
uint64_t Simulator::rejectedSetpoints() const { return impl_->rejected; }
const SimConfig& Simulator::config() const { return impl_->config; }

void Simulator::setGoalRadius(double radius_m) {
  if (!std::isfinite(radius_m) || radius_m < 0.0) {
    throw std::invalid_argument("goal radius must be 0 (the configured one) or finite and > 0, got " +
                                std::to_string(radius_m));
  }
  impl_->next_goal_radius_m = radius_m;
}
void Simulator::setEpisodeWorldParams(const EpisodeWorldParams& params) {
  validateEpisodeWorldParams(params);
  impl_->next_world = params;
}

const EpisodeWorldParams& Simulator::nextEpisodeWorldParams() const { return impl_->next_world; }

const Layout& Simulator::layout() const { return impl_->world->layout(); }
Eigen::Vector4d Simulator::rotorSpeeds_radps() const { return impl_->quad->rotorSpeeds_radps(); }
double Simulator::totalThrust_N() const { return impl_->quad->totalThrust_N(); }
int Simulator::substepsPerStep() const { return impl_->substeps; }

std::vector<Eigen::Vector2d> Simulator::moverPositions_m() const {
  std::vector<Eigen::Vector2d> out;
  for (size_t i = 0; i < impl_->world->layout().movers.size(); ++i) {
    out.push_back(impl_->world->moverPosition_m(static_cast<int>(i)));
  }
  return out;
}

void Simulator::placeVehicle(const VehicleState& state) {
  ensureOdeInitialised();
  impl_->quad->setState(state);
  impl_->takeScan();
}

}  // namespace uav_sim
