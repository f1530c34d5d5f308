#include "experience_streamer.hpp"

#include <cmath>
#include <stdexcept>

namespace dual_memory_policy {
namespace node {
namespace lcmp = uav_nav_lcm;

// ---- ExperienceStream ---------------------------------------------------------------------------

ExperienceStream::ExperienceStream(int64_t producer_id, int64_t run_id, Sink sink,
                                   lcmp::StatusReporter::Sink status_sink)
    : producer_id_(producer_id),
      run_id_(run_id),
      sink_(std::move(sink)),
      sequence_(std::make_shared<lcmp::SequenceCounter>()),
      status_(producer_id, run_id, std::move(status_sink)) {
  if (!sink_) throw std::invalid_argument("ExperienceStream: empty sink");
}

void ExperienceStream::onPolicyAdopted(const AnnouncedVersion& announced, int lstm_dim) {
  if (writer_ == nullptr) {
    lcmp::ChunkWriterConfig wc;
    wc.producer_id = producer_id_;
    wc.run_id = run_id_;
    wc.obs_dim = kObsDim;
    wc.lstm_dim = lstm_dim;
    lstm_dim_ = lstm_dim;
    writer_ = std::make_unique<lcmp::ChunkWriter>(wc, [this](const uavnav::rollout_chunk& c) {
      ++counters_.chunks;
      sink_(c, announced_.session_id);
    }, sequence_);
  } else if (lstm_dim != lstm_dim_) {
    throw std::invalid_argument("ExperienceStream: LSTM size " + std::to_string(lstm_dim) +
                                " differs from the streamed model's " + std::to_string(lstm_dim_));
  } else {
    writer_->flush();  // the old version's steps leave signed with the old session
  }
  announced_ = announced;
  lcmp::AnnounceInfo info;
  info.session_id = announced.session_id;
  info.version = announced.version;
  info.quota = announced.quota;
  gate_.onAnnounce(info);
  flushed_ = false;
  ++counters_.adoptions;
}

void ExperienceStream::onAnnounce(const lcmp::AnnounceInfo& info) {
  if (writer_ == nullptr || info.session_id != announced_.session_id ||
      info.version != announced_.version) {
    return;
  }
  gate_.onAnnounce(info);
}

ExperienceStream::Joined ExperienceStream::observe(const StepOutcome* outcome) {
  if (!pending_) return Joined::kNothing;
  const Pending& p = *pending_;
  const bool ends = outcome != nullptr && (outcome->terminated || outcome->truncated);
  if (outcome == nullptr || outcome->episode_id != p.episode.episode_id ||
      outcome->step != p.episode.step + 1 || (ends && outcome->outcome == 0)) {
    breakEpisode();
    return Joined::kBroken;
  }
  // The memory restarted at this step inside the episode (a swap, a reset after a fault).
  if (p.memory_reset && writer_->episodeStep() > 0) writer_->resetMemory();
  lcmp::StepRecord rec;
  rec.obs = p.obs.data();
  rec.u = p.u;
  rec.log_prob = p.log_prob;
  rec.value = p.value;
  rec.reward = outcome->reward;
  rec.reward_terms = outcome->reward_terms;
  rec.collided = outcome->collided;
  rec.terminated = outcome->terminated;
  rec.truncated = outcome->truncated && !outcome->terminated;
  rec.policy_version = p.version;
  if (lstm_dim_ > 0) {
    rec.lstm_h = p.lstm_h.data();
    rec.lstm_c = p.lstm_c.data();
  }
  writer_->addStep(rec);
  ++counters_.steps;
  last_value_ = p.value;
  spare_ = std::move(*pending_);
  pending_.reset();
  // The episode message names the layout but not how many movers its world has (the
  // simulator's mover count is its own configuration): end_movers says unknown.
  end_ = lcmp::EpisodeEnd{static_cast<int8_t>(outcome->outcome), outcome->position_m, outcome->layout_id, -1};
  if (rec.terminated) {
    writer_->endEpisode(lcmp::simulatorEndReason(*outcome), 0.0f, end_);
    writer_episode_.reset();
    ++counters_.episodes;
    return Joined::kEnded;
  }
  if (rec.truncated) {
    awaits_bootstrap_ = true;
    return Joined::kAwaitsBootstrap;
  }
  return Joined::kContinues;
}

bool ExperienceStream::continues(const EpisodeInfo& episode) const {
  return writer_episode_ && *writer_episode_ == episode.episode_id && episode.step == next_step_;
}

bool ExperienceStream::needsMemoryReset(const EpisodeInfo& episode) const {
  // Step 0 always starts with fresh memory (EpisodeMemoryRule).
  return episode.step != 0 && !continues(episode);
}

bool ExperienceStream::mayAct() {
  if (writer_ != nullptr && gate_.remaining() > 0) {
    status_.stepping();
    return true;
  }
  if (writer_ != nullptr && !flushed_) {
    writer_->flush();
    flushed_ = true;
  }
  reportStatus();
  return false;
}

std::optional<lcmp::QuotaWait> ExperienceStream::waiting() const {
  if (writer_ == nullptr || gate_.remaining() > 0 || !flushed_) return std::nullopt;
  return lcmp::quotaWait(gate_, sequence_->peek() - 1);
}

void ExperienceStream::reportStatus(lcmp::StatusReporter::Clock::time_point now) {
  if (const auto w = waiting()) status_.waiting(*w, now);
}

void ExperienceStream::acted(const StepRecord& rec) {
  if (writer_ == nullptr) throw std::logic_error("ExperienceStream::acted before any adopted policy");
  if (awaits_bootstrap_) {
    // The truncated episode's terminal value never came: V of its last step stands in.
    writer_->endEpisode(lcmp::EndReason::kTimeLimit, last_value_, end_);
    awaits_bootstrap_ = false;
    writer_episode_.reset();
    ++counters_.episodes;
    ++counters_.breaks;
  }
  if (!rec.episode) {
    breakEpisode();
    return;
  }
  const EpisodeInfo& episode = *rec.episode;
  if (!continues(episode)) {
    if (!rec.memory_reset) {
      // A chunk that starts here needs memory that starts here (its context would be wrong).
      breakEpisode();
      return;
    }
    writer_->beginEpisode(next_episode_id_++);  // an abandoned episode's held steps leave first
    writer_episode_ = episode.episode_id;
  }
  Pending p = std::move(spare_);
  p.obs = rec.obs;
  p.u = rec.u;
  p.log_prob = rec.log_prob;
  p.value = rec.value;
  p.version = static_cast<int32_t>(rec.policy_version);
  p.episode = episode;
  p.memory_reset = rec.memory_reset;
  p.lstm_h.assign(rec.lstm_h_before.begin(), rec.lstm_h_before.end());
  p.lstm_c.assign(rec.lstm_c_before.begin(), rec.lstm_c_before.end());
  pending_ = std::move(p);
  next_step_ = episode.step + 1;
  gate_.consume(1);
  flushed_ = false;
}

void ExperienceStream::terminalValue(float value) {
  if (!awaits_bootstrap_) return;
  awaits_bootstrap_ = false;
  writer_->endEpisode(lcmp::EndReason::kTimeLimit, std::isfinite(value) ? value : last_value_, end_);
  writer_episode_.reset();
  ++counters_.episodes;
}

void ExperienceStream::breakEpisode() {
  ++counters_.breaks;
  if (pending_) {
    spare_ = std::move(*pending_);
    pending_.reset();
  }
  if (writer_ != nullptr) {
    if (awaits_bootstrap_) {
      writer_->endEpisode(lcmp::EndReason::kTimeLimit, last_value_, end_);
      awaits_bootstrap_ = false;
      ++counters_.episodes;
    } else {
      writer_->flush();
    }
  }
  writer_episode_.reset();
}

void ExperienceStream::flush() {
  if (writer_ != nullptr) writer_->flush();
}

}  // namespace node
}  // namespace dual_memory_policy
