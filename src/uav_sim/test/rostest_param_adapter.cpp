// Parameter adapter against a real parameter server: config/uav_sim.yaml must hold exactly the
// defaults of config.hpp (so the YAML and a bare rosrun fly the same vehicle), and bad values
// must be refused with the parameter's name.
#include "param_adapter.hpp"

#include <gtest/gtest.h>
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace uav_sim {
namespace {

// The .test file loads config/uav_sim.yaml into this namespace.
const char* const kYamlNs = "/yaml";

TEST(ParamAdapter, test_yaml_values_equal_config_hpp_defaults) {
  const SimConfig from_yaml = readSimConfig(ros::NodeHandle(kYamlNs));
  const auto defaults = simConfigParams(SimConfig{});
  const auto loaded = simConfigParams(from_yaml);
  ASSERT_EQ(defaults.size(), loaded.size());
  ASSERT_GT(defaults.size(), 40u);
  for (size_t i = 0; i < defaults.size(); ++i) {
    EXPECT_EQ(defaults[i].first, loaded[i].first);
    EXPECT_NEAR(defaults[i].second, loaded[i].second, 1e-12 * std::max(1.0, std::abs(defaults[i].second)))
        << defaults[i].first;
  }
  EXPECT_EQ(from_yaml.lidar.caster, SimConfig{}.lidar.caster);
  ASSERT_TRUE(ros::NodeHandle(kYamlNs).hasParam("lidar/caster"));
}

// Catches a field added to config.hpp but not to the adapter: every field of these structs is a
// double or a 4-byte value padded to 8, so each struct's size is 8 bytes per field.
TEST(ParamAdapter, test_adapter_covers_every_sim_config_field) {
  const auto fields = simConfigParams(SimConfig{});
  auto count = [&fields](const std::string& prefix) {
    return static_cast<size_t>(std::count_if(fields.begin(), fields.end(), [&prefix](const auto& f) {
      return f.first.compare(0, prefix.size(), prefix) == 0;
    }));
  };
  EXPECT_EQ(sizeof(VehicleParams), 8 * count("vehicle/"));
  EXPECT_EQ(sizeof(ControllerGains), 8 * count("controller/gains/"));
  EXPECT_EQ(sizeof(ControllerParams), 8 * count("controller/"));
  EXPECT_EQ(sizeof(LidarParams), 8 * (count("lidar/") + 1));  // + the caster enum
  EXPECT_EQ(sizeof(RewardParams), 8 * count("reward/"));
  EXPECT_EQ(sizeof(WorldParams), 8 * count("world/"));
  EXPECT_EQ(sizeof(SimConfig), 8 * (fields.size() + 1));
}

TEST(ParamAdapter, test_yaml_lists_every_core_parameter) {
  ros::NodeHandle yaml(kYamlNs);
  for (const auto& field : simConfigParams(SimConfig{})) {
    EXPECT_TRUE(yaml.hasParam(field.first)) << field.first << " missing from config/uav_sim.yaml";
  }
}

TEST(ParamAdapter, test_yaml_has_no_unknown_parameters) {
  const auto unknown = unknownParams(ros::NodeHandle(kYamlNs));
  EXPECT_TRUE(unknown.empty()) << "first unknown: " << (unknown.empty() ? "" : unknown.front());
}

TEST(ParamAdapter, test_yaml_node_params_are_the_builtin_defaults) {
  const NodeParams p = readNodeParams(ros::NodeHandle(kYamlNs));
  const NodeParams d;
  EXPECT_EQ(p.mode, d.mode);
  EXPECT_EQ(p.layouts, d.layouts);
  EXPECT_EQ(p.seed, d.seed);
  EXPECT_EQ(p.auto_reset, d.auto_reset);
  EXPECT_EQ(p.status_period_s, d.status_period_s);
  EXPECT_EQ(p.viz, d.viz);
  EXPECT_EQ(p.viz_max_rate_hz, d.viz_max_rate_hz);
  EXPECT_TRUE(p.vehicles.empty());
}

TEST(ParamAdapter, test_empty_namespace_gives_defaults) {
  const auto defaults = simConfigParams(SimConfig{});
  const auto read = simConfigParams(readSimConfig(ros::NodeHandle("/nothing_here")));
  ASSERT_EQ(defaults, read);
  EXPECT_EQ(readNodeParams(ros::NodeHandle("/nothing_here")).layouts, std::vector<int>{0});
}

TEST(ParamAdapter, test_overrides_reach_nested_fields) {
  ros::NodeHandle nh("/override");
  nh.setParam("reward/t_max_steps", 300);
  nh.setParam("vehicle/mass_kg", 2);  // an integer where a double is expected is accepted
  nh.setParam("mode", std::string("lockstep"));
  nh.setParam("layouts", std::vector<int>{3, 7, 101});
  nh.setParam("seed", 42);
  nh.setParam("controller/gains/vel_xy_p", 2.5);
  nh.setParam("lidar/caster", std::string("ode_rays"));
  nh.setParam("viz/enabled", false);
  nh.setParam("viz/max_rate_hz", 5);
  const SimConfig c = readSimConfig(nh);
  EXPECT_DOUBLE_EQ(c.controller.gains.vel_xy_p, 2.5);
  EXPECT_EQ(c.lidar.caster, LidarCaster::kOdeRays);
  EXPECT_EQ(c.reward.t_max_steps, 300u);
  EXPECT_DOUBLE_EQ(c.vehicle.mass_kg, 2.0);
  const NodeParams p = readNodeParams(nh);
  EXPECT_EQ(p.mode, SimMode::kLockstep);
  EXPECT_EQ(p.layouts, (std::vector<int>{3, 7, 101}));
  EXPECT_EQ(p.seed, 42u);
  EXPECT_FALSE(p.viz);
  EXPECT_DOUBLE_EQ(p.viz_max_rate_hz, 5.0);
}

TEST(ParamAdapter, test_single_layout_integer_is_accepted) {
  ros::NodeHandle nh("/single_layout");
  nh.setParam("layouts", 4);
  EXPECT_EQ(readNodeParams(nh).layouts, std::vector<int>{4});
}

// Expects fn to throw std::invalid_argument whose message names the parameter.
template <typename F>
void expectRefused(F fn, const std::string& param) {
  try {
    fn();
    ADD_FAILURE() << "no exception for " << param;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(param), std::string::npos) << e.what();
  }
}

TEST(ParamAdapter, test_bad_values_are_refused_naming_the_parameter) {
  ros::NodeHandle type_nh("/bad_type");
  type_nh.setParam("lidar/range_max_m", std::string("far"));
  expectRefused([&] { readSimConfig(type_nh); }, "lidar/range_max_m");

  ros::NodeHandle caster_nh("/bad_caster");
  caster_nh.setParam("lidar/caster", std::string("sonar"));
  expectRefused([&] { readSimConfig(caster_nh); }, "lidar/caster");

  ros::NodeHandle rate_nh("/bad_rate");
  rate_nh.setParam("control_rate_hz", 30.0);  // 400 / 30 is not an integer number of substeps
  expectRefused([&] { readSimConfig(rate_nh); }, "control_rate_hz");

  ros::NodeHandle tmax_nh("/bad_tmax");
  tmax_nh.setParam("reward/t_max_steps", 0);
  expectRefused([&] { readSimConfig(tmax_nh); }, "reward/t_max_steps");

  ros::NodeHandle mode_nh("/bad_mode");
  mode_nh.setParam("mode", std::string("turbo"));
  expectRefused([&] { readNodeParams(mode_nh); }, "mode");

  ros::NodeHandle layout_nh("/bad_layout");
  layout_nh.setParam("layouts", std::vector<int>{0, 50});
  expectRefused([&] { readNodeParams(layout_nh); }, "layouts");

  ros::NodeHandle fleet_nh("/bad_fleet");
  fleet_nh.setParam("vehicles", std::vector<std::string>{"uav0", "uav0"});
  expectRefused([&] { readNodeParams(fleet_nh); }, "vehicles");

  ros::NodeHandle viz_nh("/bad_viz_rate");
  viz_nh.setParam("viz/max_rate_hz", 0.0);
  expectRefused([&] { readNodeParams(viz_nh); }, "viz/max_rate_hz");

  ros::NodeHandle seed_nh("/bad_seed");
  seed_nh.setParam("seed", 0);
  expectRefused([&] { readNodeParams(seed_nh); }, "seed");
}

TEST(ParamAdapter, test_typo_is_reported_as_unknown) {
  ros::NodeHandle nh("/typo");
  nh.setParam("reward/goal_rewrd", 5.0);
  nh.setParam("reward/goal_reward", 5.0);
  EXPECT_EQ(unknownParams(nh), std::vector<std::string>{"reward/goal_rewrd"});
}

}  // namespace
}  // namespace uav_sim

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "rostest_param_adapter");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
