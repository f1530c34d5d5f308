#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include "params.hpp"

namespace {

using rollout_worker::loadParams;
using rollout_worker::parseLayouts;
using rollout_worker::WorkerParams;

std::string writeTemp(const std::string& text) {
  char name[] = "/tmp/rollout_worker_params_XXXXXX";
  const int fd = mkstemp(name);
  EXPECT_GE(fd, 0);
  std::ofstream(name) << text;
  close(fd);
  return name;
}

TEST(Params, test_shipped_config_loads_with_the_simulator_defaults) {
  const std::string cfg = std::string(RW_CONFIG_DIR) + "/rollout_worker.yaml";
  const char* argv[] = {"--config", cfg.c_str()};
  const WorkerParams p = loadParams(2, argv);
  EXPECT_EQ(p.num_envs, 16);
  EXPECT_EQ(p.layouts, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(p.channel_prefix, "UAVNAV_");
  EXPECT_DOUBLE_EQ(p.sim.world.goal_x_m, 28.5);
  EXPECT_EQ(p.sim.reward.t_max_steps, 600u);
}

TEST(Params, test_flags_override_the_yaml_file_and_nested_names_reach_the_sim_config) {
  const std::string path = writeTemp("num_envs: 4\nsim:\n  world:\n    length_m: 12.0\n    goal_x_m: 10.5\n");
  const char* argv[] = {"--config", path.c_str(), "--num_envs=8", "--sim.world.obstacle_density_per_m2", "0",
                        "--layouts=0-2,6"};
  const WorkerParams p = loadParams(6, argv);
  std::remove(path.c_str());
  EXPECT_EQ(p.num_envs, 8);
  EXPECT_DOUBLE_EQ(p.sim.world.length_m, 12.0);
  EXPECT_DOUBLE_EQ(p.sim.world.goal_x_m, 10.5);
  EXPECT_DOUBLE_EQ(p.sim.world.obstacle_density_per_m2, 0.0);
  EXPECT_EQ(p.layouts, (std::vector<int>{0, 1, 2, 6}));
}

TEST(Params, test_oracle_fields_reach_the_experts_planner_from_yaml_and_flags) {
  const std::string path = writeTemp("oracle:\n  mover_hard_m: 0.3\n  split_s: [0.4, 0.8, 1.2]\n");
  const char* argv[] = {"--config", path.c_str(), "--oracle.mover_soft_m=0.6", "--oracle.n_vx", "7"};
  const WorkerParams p = loadParams(5, argv);
  std::remove(path.c_str());
  EXPECT_DOUBLE_EQ(p.oracle.mover_hard_m, 0.3);
  EXPECT_DOUBLE_EQ(p.oracle.mover_soft_m, 0.6);
  EXPECT_EQ(p.oracle.n_vx, 7);
  EXPECT_DOUBLE_EQ(p.oracle.split_s[2], 1.2);
  EXPECT_DOUBLE_EQ(p.oracle.lane_margin_m, uav_sim::OracleParams{}.lane_margin_m);  // untouched
  const char* zero_grid[] = {"--oracle.n_vy=0"};
  EXPECT_THROW(loadParams(1, zero_grid), std::invalid_argument);
  const char* not_number[] = {"--oracle.mover_hard_m=0.3m"};
  EXPECT_THROW(loadParams(1, not_number), std::invalid_argument);
  const char* short_list[] = {"--oracle.path_speed_fraction=0.5,1"};
  EXPECT_THROW(loadParams(1, short_list), std::invalid_argument);
  const char* to_flown[] = {"--oracle.switch_to_flown=true"};
  EXPECT_TRUE(loadParams(1, to_flown).oracle.switch_to_flown);
  EXPECT_FALSE(p.oracle.switch_to_flown);
  const char* not_bool[] = {"--oracle.switch_to_flown=maybe"};
  EXPECT_THROW(loadParams(1, not_bool), std::invalid_argument);
  const char* from_scan[] = {"--oracle.movers_from_scan=true"};
  EXPECT_TRUE(loadParams(1, from_scan).oracle.movers_from_scan);
  EXPECT_FALSE(p.oracle.movers_from_scan);
  const char* memory[] = {"--oracle.mover_memory_s=0.5"};
  EXPECT_EQ(loadParams(1, memory).oracle.mover_memory_s, 0.5);
  EXPECT_TRUE(std::isinf(p.oracle.mover_memory_s));
  const char* negative_memory[] = {"--oracle.mover_memory_s=-1"};
  EXPECT_THROW(loadParams(1, negative_memory), std::invalid_argument);
  EXPECT_EQ(rollout_worker::paramNames("oracle.").size(), 31u);
}

TEST(Params, test_unknown_name_is_refused_by_name) {
  const char* argv[] = {"--sim.world.lenght_m=3"};
  try {
    loadParams(1, argv);
    FAIL() << "accepted a misspelt parameter";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sim.world.lenght_m"), std::string::npos) << e.what();
  }
}

TEST(Params, test_malformed_values_and_layouts_are_refused) {
  const char* not_int[] = {"--num_envs=4x"};
  EXPECT_THROW(loadParams(1, not_int), std::invalid_argument);
  const char* zero_envs[] = {"--num_envs=0"};
  EXPECT_THROW(loadParams(1, zero_envs), std::invalid_argument);
  const char* big_chunk[] = {"--steps_per_chunk=33"};
  EXPECT_THROW(loadParams(1, big_chunk), std::invalid_argument);
  const char* goal_outside[] = {"--sim.world.goal_x_m=40"};
  EXPECT_THROW(loadParams(1, goal_outside), std::invalid_argument);
  EXPECT_THROW(parseLayouts("0-5,42"), std::invalid_argument);
  EXPECT_THROW(parseLayouts("3-1"), std::invalid_argument);
  EXPECT_EQ(parseLayouts("[100, 101]"), (std::vector<int>{100, 101}));
}

TEST(Params, test_deterministic_actions_only_with_fixed_weights) {
  const char* streaming[] = {"--deterministic"};
  EXPECT_THROW(loadParams(1, streaming), std::invalid_argument);
  const char* fixed[] = {"--deterministic", "--weights=/some/policy.uavw"};
  const WorkerParams p = loadParams(2, fixed);
  EXPECT_TRUE(p.deterministic);
  EXPECT_EQ(p.weights, "/some/policy.uavw");
}

TEST(Params, test_an_expert_needs_deterministic_and_demo_out_needs_an_expert) {
  const char* sampling[] = {"--weights=/w.uavw", "--expert=oracle"};
  EXPECT_THROW(loadParams(2, sampling), std::invalid_argument);
  const char* unlabelled[] = {"--weights=/w.uavw", "--deterministic", "--demo_out=/tmp/d.bin"};
  EXPECT_THROW(loadParams(3, unlabelled), std::invalid_argument);
  const char* unknown[] = {"--weights=/w.uavw", "--deterministic", "--expert=human"};
  EXPECT_THROW(loadParams(3, unknown), std::invalid_argument);
  const char* share[] = {"--weights=/w.uavw", "--deterministic", "--expert=oracle", "--expert_share=1.01"};
  EXPECT_THROW(loadParams(4, share), std::invalid_argument);
  const char* ok[] = {"--weights=/w.uavw", "--deterministic", "--expert=oracle", "--expert_share=0.25",
                      "--demo_out=/tmp/d.bin"};
  const WorkerParams p = loadParams(5, ok);
  EXPECT_EQ(p.expert, "oracle");
  EXPECT_DOUBLE_EQ(p.expert_share, 0.25);
  EXPECT_EQ(p.demo_out, "/tmp/d.bin");
  EXPECT_DOUBLE_EQ(loadParams(0, nullptr).expert_share, 1.0);
}

TEST(Params, test_drop_fraction_is_zero_by_default_and_must_lie_in_zero_to_one) {
  EXPECT_DOUBLE_EQ(loadParams(0, nullptr).drop_fraction, 0.0);
  const char* fifth[] = {"--drop_fraction=0.2"};
  EXPECT_DOUBLE_EQ(loadParams(1, fifth).drop_fraction, 0.2);
  const char* all[] = {"--drop_fraction=1"};
  EXPECT_THROW(loadParams(1, all), std::invalid_argument);
  const char* negative[] = {"--drop_fraction=-0.1"};
  EXPECT_THROW(loadParams(1, negative), std::invalid_argument);
}

TEST(Params, test_yaml_syntax_error_names_the_file_and_line) {
  const std::string path = writeTemp("num_envs: 4\nsim: [unclosed\n");
  const char* argv[] = {"--config", path.c_str()};
  try {
    loadParams(2, argv);
    FAIL() << "accepted broken YAML";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

}  // namespace
