// uav_nav_ros::unknownParams against a real parameter server: which names it reports, relative
// to what, and what it leaves alone. (uav_sim's rostest_param_adapter checks the shipped YAML
// through the simulator's known set.)
#include "uav_nav_ros/unknown_params.hpp"

#include <gtest/gtest.h>
#include <ros/ros.h>

#include <algorithm>
#include <string>
#include <vector>

namespace {

std::vector<std::string> sorted(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  return names;
}

TEST(UnknownParams, test_reports_names_outside_the_known_set_relative_to_the_namespace) {
  ros::NodeHandle nh("/node_a");
  nh.setParam("rate_hz", 20.0);
  nh.setParam("rate_hx", 20.0);
  nh.setParam("gains/kp", 1.0);
  nh.setParam("gains/kq", 1.0);
  EXPECT_EQ(sorted(uav_nav_ros::unknownParams(nh, {"rate_hz", "gains/kp"})),
            (std::vector<std::string>{"gains/kq", "rate_hx"}));
  EXPECT_TRUE(uav_nav_ros::unknownParams(nh, {"rate_hz", "rate_hx", "gains/kp", "gains/kq"}).empty());
}

TEST(UnknownParams, test_ignores_other_namespaces_and_siblings_sharing_a_prefix) {
  ros::NodeHandle nh("/node_b");
  nh.setParam("known", 1);
  ros::NodeHandle("/node_bb").setParam("typo", 1);  // shares "/node_b" but is another namespace
  ros::NodeHandle("/").setParam("top_level", 1);
  EXPECT_TRUE(uav_nav_ros::unknownParams(nh, {"known"}).empty());
}

TEST(UnknownParams, test_a_namespace_without_parameters_has_none_unknown) {
  EXPECT_TRUE(uav_nav_ros::unknownParams(ros::NodeHandle("/node_c"), {"anything"}).empty());
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "rostest_unknown_params");
  ros::NodeHandle nh;  // keeps the node up between the tests' handles
  return RUN_ALL_TESTS();
}
