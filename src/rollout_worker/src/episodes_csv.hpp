// The per-episode CSV of docs/evaluation.md: one row per episode the simulator ended, written
// by the rollout worker (`--episodes_csv FILE`) and read by ppo_trainer.evaluate.
#pragma once

#include <cstdio>
#include <string>

#include "worker.hpp"

namespace rollout_worker {

// The header line (no newline): episode_id,layout,seed,outcome,end_x,...
std::string episodesCsvHeader();
// One row (no newline); path_efficiency is empty unless the episode succeeded.
std::string episodesCsvRow(const EpisodeRow& row);

// Writes the header at construction and flushes every row. Throws std::runtime_error naming
// the path if it cannot be opened or written.
class EpisodesCsvFile {
 public:
  explicit EpisodesCsvFile(const std::string& path);
  ~EpisodesCsvFile();
  EpisodesCsvFile(const EpisodesCsvFile&) = delete;
  EpisodesCsvFile& operator=(const EpisodesCsvFile&) = delete;
  void write(const EpisodeRow& row);

 private:
  void line(const std::string& text);
  std::string path_;
  std::FILE* file_ = nullptr;
};

}  // namespace rollout_worker
