#include "episodes_csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace rollout_worker {
namespace {

std::string num(double x) {
  if (std::isnan(x)) return "";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", x);
  return buf;
}

}  // namespace

std::string episodesCsvHeader() {
  return "episode_id,layout,seed,outcome,end_x,end_y,end_z,steps,return,reward_goal,reward_collision,"
         "reward_stability,reward_smoothness,reward_progress,collisions,start_goal_m,path_length_m,"
         "path_efficiency,smoothness_per_m,closest_goal_m,goal_x,goal_y,goal_z";
}

std::string episodesCsvRow(const EpisodeRow& row) {
  const uav_sim::EpisodeSummary& s = row.summary;
  const uav_sim::RewardTerms& r = s.reward;
  std::string out = std::to_string(row.episode_id) + "," + std::to_string(s.layout_id) + "," + std::to_string(s.seed) +
                    "," + uav_sim::outcomeName(s.outcome);
  for (const double x : {s.end_m.x(), s.end_m.y(), s.end_m.z()}) out += "," + num(x);
  out += "," + std::to_string(s.steps);
  for (const double x : {r.total(), r.goal, r.collision, r.stability, r.smoothness, r.progress}) out += "," + num(x);
  out += "," + std::to_string(s.collisions);
  for (const double x : {(s.goal_m - s.start_m).norm(), s.path_length_m, s.pathEfficiency(), s.smoothness_per_m,
                         s.closest_goal_m, s.goal_m.x(), s.goal_m.y(), s.goal_m.z()}) {
    out += "," + num(x);
  }
  return out;
}

EpisodesCsvFile::EpisodesCsvFile(const std::string& path) : path_(path), file_(std::fopen(path.c_str(), "w")) {
  if (file_ == nullptr) throw std::runtime_error("episodes_csv " + path + ": cannot open (" + std::strerror(errno) + ")");
  line(episodesCsvHeader());
}

EpisodesCsvFile::~EpisodesCsvFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void EpisodesCsvFile::write(const EpisodeRow& row) { line(episodesCsvRow(row)); }

void EpisodesCsvFile::line(const std::string& text) {
  if (std::fputs(text.c_str(), file_) < 0 || std::fputc('\n', file_) == EOF || std::fflush(file_) != 0) {
    throw std::runtime_error("episodes_csv " + path_ + ": write failed (" + std::strerror(errno) + ")");
  }
}

}  // namespace rollout_worker
