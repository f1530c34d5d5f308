#include "worker.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dual_memory_policy/announced_weights.hpp"

namespace rollout_worker {

namespace dmp = dual_memory_policy;
namespace lcmp = uav_nav_lcm;

static_assert(sizeof(dmp::Observation) == dmp::kObsDim * sizeof(float),
              "observations must lie back to back: PolicyBatch reads N * 369 floats");

struct RolloutWorker::Loaded {
  std::unique_ptr<dmp::PolicyBatch> policy;
  int lstm_dim = 0;
};

namespace {

uint64_t simSeed(const WorkerParams& p) {
  // Workers of one run differ by producer id; 1000003 keeps their seed ranges apart for ~1M
  // episodes each.
  return p.seed * 7919u + static_cast<uint64_t>(p.producer_id) * 1000003u;
}

std::unique_ptr<uav_sim::BatchSimulator> makeBatch(const WorkerParams& p) {
  if (p.episodes <= 0) return std::make_unique<uav_sim::BatchSimulator>(p.sim, p.num_envs, p.layouts, simSeed(p));
  if (p.layouts.empty()) throw std::invalid_argument("layouts is empty");
  std::vector<uav_sim::EpisodeSpec> list;
  list.reserve(static_cast<size_t>(p.episodes));
  for (int64_t j = 0; j < p.episodes; ++j) {
    list.push_back({p.layouts[static_cast<size_t>(j) % p.layouts.size()], p.seed + static_cast<uint64_t>(j)});
  }
  return std::make_unique<uav_sim::BatchSimulator>(p.sim, p.num_envs, std::move(list));
}

}  // namespace

RolloutWorker::RolloutWorker(const WorkerParams& params, Sink sink, int64_t run_id, EpisodeSink episode_sink,
                             DemoSink demo_sink)
    : params_(params),
      sink_([this, s = std::move(sink)](const uavnav::rollout_chunk& c) {
        ++stats_.chunks;
        s(c);
      }),
      run_id_(run_id),
      num_envs_(params.num_envs),
      sampler_(params.seed * 2654435761u + static_cast<uint64_t>(params.producer_id)),
      sequence_(std::make_shared<lcmp::SequenceCounter>()),
      demo_sink_(std::move(demo_sink)),
      mix_rng_(params.seed * 0xD1B54A32D192ED03ull + static_cast<uint64_t>(params.producer_id)),
      expert_mix_(params.expert_share),
      expert_noise_(0.0f, static_cast<float>(params.expert_noise)) {
  if (num_envs_ < 1) throw std::invalid_argument("num_envs must be >= 1");
  const auto& k = params_.sim.controller;
  limits_ = {static_cast<float>(k.action_vx_max_mps), static_cast<float>(k.action_vy_max_mps),
             static_cast<float>(k.action_vz_max_mps), static_cast<float>(k.action_yaw_rate_max_radps)};
  batch_ = makeBatch(params_);
  const auto n = static_cast<size_t>(num_envs_);
  obs_.resize(n);
  out_.resize(n);
  u_.resize(n);
  log_prob_.assign(n, 0.0f);
  metrics_.resize(n);
  episode_sink_ = std::move(episode_sink);
  if (params_.expert == "oracle") {
    const std::array<double, 4> limits{k.action_vx_max_mps, k.action_vy_max_mps, k.action_vz_max_mps,
                                       k.action_yaw_rate_max_radps};
    for (int i = 0; i < num_envs_; ++i) experts_.push_back(std::make_unique<uav_sim::OraclePilot>(params_.sim, limits, params_.oracle));
    expert_u_.resize(n);
    expert_flew_.assign(n, 0);
  } else if (!params_.expert.empty()) {
    throw std::invalid_argument("unknown expert '" + params_.expert + "'");
  }
  for (int i = 0; i < num_envs_; ++i) beginEpisode(i);  // no writers yet: the metrics only
  setpoints_ = uav_sim::BatchSimulator::Actions::Zero(num_envs_, 4);
}

RolloutWorker::~RolloutWorker() = default;

std::unique_ptr<RolloutWorker::Loaded> RolloutWorker::load(const lcmp::AnnounceInfo& info, std::string* error) const {
  auto refuse = [&](const std::string& why) -> std::unique_ptr<Loaded> {
    if (error != nullptr) *error = info.path + ": " + why;
    return nullptr;
  };
  try {
    const dmp::WeightFile wf = dmp::loadAnnouncedWeights(info, lstm_dim_);
    const dmp::ModelConfig& c = wf.config();
    for (int i = 0; i < dmp::kActDim; ++i) {
      if (std::abs(c.action_limits[static_cast<size_t>(i)] - limits_[static_cast<size_t>(i)]) > 1e-6f) {
        return refuse("action limit " + std::to_string(i) + " is " + std::to_string(c.action_limits[static_cast<size_t>(i)]) +
                      ", the simulator's is " + std::to_string(limits_[static_cast<size_t>(i)]));
      }
    }
    if (static_cast<uint32_t>(c.t_max) < params_.sim.reward.t_max_steps) {
      return refuse("model t_max " + std::to_string(c.t_max) + " is shorter than the episodes (" +
                    std::to_string(params_.sim.reward.t_max_steps) + " steps)");
    }
    auto loaded = std::make_unique<Loaded>();
    loaded->policy = std::make_unique<dmp::PolicyBatch>(wf, num_envs_);
    loaded->lstm_dim = c.lstmStateSize();
    return loaded;
  } catch (const dmp::WeightFileError& e) {  // names the path itself
    if (error != nullptr) *error = e.what();
    return nullptr;
  } catch (const std::exception& e) {
    return refuse(e.what());
  }
}

AnnounceOutcome RolloutWorker::onAnnounce(const lcmp::AnnounceInfo& info, std::string* error) {
  const bool fresh = gate_.onAnnounce(info);
  if (fresh) {
    loaded_matches_gate_ = false;
    // The old policy's steps go out now, signed and versioned as the old policy's.
    if (policy_ != nullptr) settle();
  } else if (loaded_matches_gate_) {
    return AnnounceOutcome::kIgnored;
  }
  std::unique_ptr<Loaded> loaded = load(info, error);
  if (!loaded) {
    ++stats_.refusals;
    return AnnounceOutcome::kRefused;
  }
  if (writers_.empty()) {
    lstm_dim_ = loaded->lstm_dim;
    lcmp::ChunkWriterConfig wc;
    wc.producer_id = params_.producer_id;
    wc.run_id = run_id_;
    wc.obs_dim = dmp::kObsDim;
    wc.lstm_dim = lstm_dim_;
    wc.steps_per_chunk = params_.steps_per_chunk;
    writers_.reserve(static_cast<size_t>(num_envs_));
    for (int i = 0; i < num_envs_; ++i) {
      writers_.emplace_back(wc, sink_, sequence_);
      if (!batch_->idle(i)) writers_.back().beginEpisode(nextEpisodeId(i));
    }
    h_before_.assign(static_cast<size_t>(num_envs_ * lstm_dim_), 0.0f);
    c_before_.assign(static_cast<size_t>(num_envs_ * lstm_dim_), 0.0f);
  } else if (!loaded->policy->continueFrom(*policy_)) {
    // Episodes go on under the new weights with the memory carried over (LSTM state kept,
    // attention rebuilt from each env's last observations), so their chunks keep memory_start;
    // only a model whose memory layout (or observation version) differs starts afresh, and the
    // next chunks say so.
    for (auto& w : writers_) w.resetMemory();
  }
  policy_ = std::move(loaded->policy);
  // The curriculum stage's goal radius (0: the configured one) and mover speed (negative: the
  // configured one), from each env's next episode.
  batch_->setGoalRadius(info.goal_radius_m);
  uav_sim::EpisodeWorldParams world = uav_sim::episodeWorldParams(params_.sim);
  if (info.mover_speed_mps >= 0.0) world.moving_obstacle_speed_mps = info.mover_speed_mps;
  batch_->setEpisodeWorldParams(world);
  version_ = info.version;
  loaded_matches_gate_ = true;
  ++stats_.adoptions;
  return AnnounceOutcome::kAdopted;
}

bool RolloutWorker::canStep() const { return loaded_matches_gate_ && gate_.remaining() > 0; }

int64_t RolloutWorker::quotaRemaining() const { return loaded_matches_gate_ ? gate_.remaining() : 0; }

std::optional<lcmp::QuotaWait> RolloutWorker::waiting() const {
  if (!loaded_matches_gate_ || gate_.remaining() > 0) return std::nullopt;
  return lcmp::quotaWait(gate_, sequence_->peek() - 1);
}

void RolloutWorker::buildObservations() {
  const int obs_version = policy_->config().obs_version;  // the encoding the weights were trained on
  for (int i = 0; i < num_envs_; ++i) {
    const uav_sim::Simulator& sim = batch_->env(i);
    const uav_sim::LidarScan& scan = sim.scan();
    dmp::ScanView sv;
    sv.ranges_m = scan.ranges_m.data();
    sv.count = uav_sim::kNumBeams;
    sv.angle_min_rad = scan.angle_min_rad;
    sv.angle_increment_rad = scan.angle_increment_rad;
    sv.range_min_m = scan.range_min_m;
    sv.range_max_m = scan.range_max_m;
    const uav_sim::VehicleState st = sim.state();
    dmp::VehicleView vv;
    vv.orientation = {st.orientation.w(), st.orientation.x(), st.orientation.y(), st.orientation.z()};
    vv.linear_velocity_body_mps = {st.linear_velocity_body_mps.x(), st.linear_velocity_body_mps.y(),
                                   st.linear_velocity_body_mps.z()};
    vv.position_m = {st.position_m.x(), st.position_m.y(), st.position_m.z()};
    const Eigen::Vector3d& goal = sim.episode().goal_m;
    dmp::buildObservation(sv, vv, {goal.x(), goal.y(), goal.z()}, limits_, obs_version,
                          obs_[static_cast<size_t>(i)]);
  }
}

void RolloutWorker::policyStep() {
  if (lstm_dim_ > 0) {
    for (int i = 0; i < num_envs_; ++i) {
      const auto off = static_cast<size_t>(i * lstm_dim_);
      Eigen::Map<Eigen::VectorXf>(h_before_.data() + off, lstm_dim_) = policy_->lstmHidden(i);
      Eigen::Map<Eigen::VectorXf>(c_before_.data() + off, lstm_dim_) = policy_->lstmCell(i);
    }
  }
  policy_->step(obs_[0].data(), out_.data());
}

void RolloutWorker::labelStep(int i) {
  const auto s = static_cast<size_t>(i);
  const std::array<double, 4> sp = experts_[s]->act(batch_->env(i));
  for (int j = 0; j < dmp::kActDim; ++j) {
    const auto k = static_cast<size_t>(j);
    expert_u_[s][k] = std::clamp(static_cast<float>(sp[k] / limits_[k]), -1.0f, 1.0f);
  }
  expert_flew_[s] = expert_mix_(mix_rng_) ? 1 : 0;
  if (expert_flew_[s] == 0) return;
  u_[s] = expert_u_[s];
  if (params_.expert_noise > 0.0) {
    for (float& x : u_[s]) x = std::clamp(x + expert_noise_(mix_rng_), -1.0f, 1.0f);
  }
}

int64_t RolloutWorker::nextEpisodeId(int i) {
  return params_.episodes > 0 ? batch_->episodeIndex(i) : next_episode_id_++;
}

void RolloutWorker::beginEpisode(int i) {
  const uav_sim::Simulator& sim = batch_->env(i);
  metrics_[static_cast<size_t>(i)].begin(sim.episode(), sim.state(), 1.0 / params_.sim.control_rate_hz);
  if (!experts_.empty()) experts_[static_cast<size_t>(i)]->beginEpisode(sim);
  if (!writers_.empty()) {
    writers_[static_cast<size_t>(i)].beginEpisode(nextEpisodeId(i));
  }
}

void RolloutWorker::endEpisode(int i, lcmp::EndReason reason, float bootstrap_value) {
  lcmp::ChunkWriter& w = writers_[static_cast<size_t>(i)];
  if (!w.inEpisode()) return;
  const int64_t episode_id = w.episodeId();
  const bool had_steps = w.episodeStep() > 0;
  const uav_sim::EpisodeSummary& m = metrics_[static_cast<size_t>(i)].summary();
  const bool by_sim = reason != lcmp::EndReason::kProducer;
  lcmp::EpisodeEnd end;
  end.outcome = by_sim ? static_cast<int8_t>(m.outcome) : 0;
  end.position_m = {static_cast<float>(m.end_m.x()), static_cast<float>(m.end_m.y()), static_cast<float>(m.end_m.z())};
  end.layout = m.layout_id;
  // The env is reset only by the next batch step: its layout is still the ended episode's.
  end.movers = static_cast<int8_t>(batch_->env(i).layout().movers.size());
  w.endEpisode(reason, bootstrap_value, end);
  if (!had_steps) return;
  ++stats_.episodes;
  if (by_sim) {
    ++stats_.finished;
    stats_.return_sum += m.reward.total();
    ++stats_.outcomes[static_cast<size_t>(m.outcome)];
    if (episode_sink_) episode_sink_(EpisodeRow{episode_id, m});
  }
  switch (reason) {
    case lcmp::EndReason::kReachedGoal: ++stats_.goals; break;
    case lcmp::EndReason::kCrashed: ++stats_.crashes; break;
    case lcmp::EndReason::kOutOfBounds: ++stats_.out_of_bounds; break;
    case lcmp::EndReason::kTimeLimit: ++stats_.time_limits; break;
    case lcmp::EndReason::kProducer: ++stats_.producer_ends; break;
    case lcmp::EndReason::kNone: break;
  }
}

int RolloutWorker::tick() {
  if (!canStep()) return 0;
  buildObservations();
  policyStep();
  for (int i = 0; i < num_envs_; ++i) {
    const auto s = static_cast<size_t>(i);
    const uav_sim::StepInfo& last = batch_->env(i).lastStep();
    if (batch_->idle(i) || last.done()) {
      // Terminal observation: its value is this tick's; the batch step below resets the env
      // (or leaves it idle when a fixed episode list is used up).
      if (!batch_->idle(i)) endEpisode(i, lcmp::simulatorEndReason(last), last.terminated ? 0.0f : out_[s].value);
      setpoints_.row(i).setZero();
      continue;
    }
    u_[s] = params_.deterministic ? out_[s].mean : sampler_.sample(out_[s]);
    if (!experts_.empty()) labelStep(i);
    log_prob_[s] = dmp::gaussianLogProb(u_[s], out_[s].mean, out_[s].log_std);
    const dmp::Action sp = dmp::actionToSetpoint(u_[s], limits_);
    for (int j = 0; j < dmp::kActDim; ++j) setpoints_(i, j) = sp[static_cast<size_t>(j)];
    if (!experts_.empty() && expert_flew_[s] == 0) {
      experts_[s]->flew(batch_->env(i), {sp[0], sp[1], sp[2], sp[3]});
    }
  }
  batch_->step(setpoints_);
  int steps = 0;
  for (int i = 0; i < num_envs_; ++i) {
    const auto s = static_cast<size_t>(i);
    if (batch_->wasReset(i)) {
      beginEpisode(i);
      policy_->reset(i);
      continue;
    }
    if (batch_->idle(i)) continue;
    const uav_sim::StepInfo& info = batch_->env(i).lastStep();
    lcmp::StepRecord rec;
    rec.obs = obs_[s].data();
    rec.u = u_[s];
    rec.log_prob = log_prob_[s];
    rec.value = out_[s].value;
    rec.reward = static_cast<float>(info.reward.total());
    const uav_sim::RewardTerms& r = info.reward;
    rec.reward_terms = lcmp::rewardTermArray(r.goal, r.collision, r.stability, r.smoothness, r.progress);
    rec.collided = info.collided;
    rec.terminated = info.terminated;
    rec.truncated = info.truncated;
    rec.policy_version = version_;
    if (lstm_dim_ > 0) {
      rec.lstm_h = h_before_.data() + s * static_cast<size_t>(lstm_dim_);
      rec.lstm_c = c_before_.data() + s * static_cast<size_t>(lstm_dim_);
    }
    if (demo_sink_ && !experts_.empty()) {
      DemoRecord d;
      d.episode_id = writers_[s].episodeId();
      d.step = static_cast<int32_t>(writers_[s].episodeStep());
      d.layout = batch_->env(i).episode().layout_id;
      d.movers = static_cast<int32_t>(batch_->env(i).layout().movers.size());
      d.obs = obs_[s].data();
      d.expert_u = expert_u_[s];
      d.taken_u = u_[s];
      d.reward = rec.reward;
      d.collided = info.collided;
      d.terminated = info.terminated;
      d.truncated = info.truncated;
      d.expert_flew = expert_flew_[s] != 0;
      demo_sink_(d);
    }
    if (!experts_.empty()) stats_.expert_steps += expert_flew_[s];
    writers_[s].addStep(rec);
    metrics_[s].addStep(info, batch_->env(i).state());
    stats_.collisions += info.collided ? 1 : 0;
    // A termination needs no value: end it now so that its chunk leaves with this tick.
    if (info.terminated) endEpisode(i, lcmp::simulatorEndReason(info), 0.0f);
    ++steps;
  }
  ++stats_.ticks;
  stats_.steps += steps;
  gate_.consume(steps);
  if (gate_.remaining() <= 0) settle();
  return steps;
}

void RolloutWorker::settle() {
  bool truncation_waits = false;
  for (int i = 0; i < num_envs_; ++i) {
    const uav_sim::StepInfo& last = batch_->env(i).lastStep();
    truncation_waits |= writers_[static_cast<size_t>(i)].inEpisode() && last.truncated;
  }
  if (truncation_waits) {
    // A value pass that leaves the memory as it is: the envs that go on step from it next.
    buildObservations();
    policy_->evaluate(obs_[0].data(), out_.data());
  }
  for (int i = 0; i < num_envs_; ++i) {
    const uav_sim::StepInfo& last = batch_->env(i).lastStep();
    if (last.truncated) endEpisode(i, lcmp::EndReason::kTimeLimit, out_[static_cast<size_t>(i)].value);
    writers_[static_cast<size_t>(i)].flush();
  }
}

void RolloutWorker::finish() {
  if (policy_ == nullptr) return;
  buildObservations();
  policy_->evaluate(obs_[0].data(), out_.data());
  for (int i = 0; i < num_envs_; ++i) {
    const uav_sim::StepInfo& last = batch_->env(i).lastStep();
    const float v = out_[static_cast<size_t>(i)].value;
    if (last.done()) {
      endEpisode(i, lcmp::simulatorEndReason(last), last.terminated ? 0.0f : v);
    } else {
      endEpisode(i, lcmp::EndReason::kProducer, v);
    }
  }
}

}  // namespace rollout_worker
