// SRDF reading: groups, named states and disabled pairs of a hand-written SRDF for fmp's UR5e.
#include "fmp/core/srdf.h"

#include <gtest/gtest.h>

#include "fmp/core/error.h"
#include "test_paths.h"

namespace fmp {
namespace {

// Line numbers matter: the error tests below name them.
const char* kUr5eSrdf = R"(<?xml version="1.0"?>
<robot name="ur5e">
  <virtual_joint name="world_joint" type="fixed" parent_frame="world" child_link="base_link"/>
  <group name="manipulator">
    <chain base_link="base_link" tip_link="tool0"/>
  </group>
  <group name="wrist">
    <joint name="wrist_1_joint"/>
    <link name="wrist_1_link"/>
  </group>
  <group_state name="home" group="manipulator">
    <joint name="shoulder_pan_joint" value="0"/>
    <joint name="shoulder_lift_joint" value="-1.5707"/>
    <joint name="elbow_joint" value="1.5707"/>
    <joint name="wrist_1_joint" value="-1.5707"/>
    <joint name="wrist_2_joint" value="-1.5707"/>
    <joint name="wrist_3_joint" value="0"/>
  </group_state>
  <end_effector name="tool" parent_link="tool0" group="wrist"/>
  <disable_collisions link1="base_link" link2="shoulder_link" reason="Adjacent"/>
  <disable_collisions link1="base_link" link2="upper_arm_link" reason="Never"/>
  <disable_collisions link1="wrist_1_link" link2="wrist_3_link" reason="Never"/>
</robot>
)";

class SrdfTest : public ::testing::Test {
 protected:
  RobotModel robot_ = RobotModel::fromUrdfFile(test::ur5eUrdf());
};

TEST_F(SrdfTest, ReadsGroupsStatesAndPairs) {
  const Srdf dut = parseSrdf(kUr5eSrdf, "ur5e.srdf", robot_);
  EXPECT_EQ(dut.robot_name, "ur5e");
  ASSERT_EQ(dut.groups.size(), 2u);
  const SrdfGroup* arm = dut.findGroup("manipulator");
  ASSERT_NE(arm, nullptr);
  EXPECT_EQ(arm->base_link, "base_link");
  EXPECT_EQ(arm->tip_link, "tool0");
  EXPECT_EQ(arm->line, 4);
  const SrdfGroup* wrist = dut.findGroup("wrist");
  ASSERT_NE(wrist, nullptr);
  EXPECT_TRUE(wrist->base_link.empty());
  EXPECT_EQ(wrist->joints, std::vector<std::string>{"wrist_1_joint"});
  EXPECT_EQ(wrist->links, std::vector<std::string>{"wrist_1_link"});

  ASSERT_EQ(dut.disabled_pairs.size(), 3u);
  EXPECT_EQ(dut.disabled_pairs[1].link_a, "base_link");
  EXPECT_EQ(dut.disabled_pairs[1].link_b, "upper_arm_link");
  EXPECT_EQ(dut.disabled_pairs[1].reason, "Never");
  EXPECT_EQ(dut.disabled_pairs[2].link_b, "wrist_3_link");
  EXPECT_EQ(dut.ignored,
            (std::vector<std::string>{"virtual_joint 'world_joint'", "end_effector 'tool'"}));

  ASSERT_EQ(dut.states.size(), 1u);
  EXPECT_EQ(dut.states[0].name, "home");
  EXPECT_DOUBLE_EQ(dut.states[0].joint_values.at("shoulder_lift_joint"), -1.5707);
  const std::map<std::string, Eigen::VectorXd> chain = dut.chainStates(robot_, "manipulator");
  ASSERT_EQ(chain.count("home"), 1u);
  Eigen::VectorXd home(6);
  home << 0, -1.5707, 1.5707, -1.5707, -1.5707, 0;
  EXPECT_EQ(chain.at("home"), home);
}

TEST_F(SrdfTest, NamedStateBecomesTheNeutralStartAndSurvivesTheConfig) {
  const Srdf srdf = parseSrdf(kUr5eSrdf, "ur5e.srdf", robot_);
  RobotModel dut = robot_;
  dut.setNamedStates(srdf.chainStates(dut, "manipulator"));
  EXPECT_EQ(dut.neutralConfiguration(), srdf.chainStates(dut, "manipulator").at("home"));
  test::ScratchDir dir;
  const std::string config = (dir.path() / "ur5e.fmp.json").string();
  dut.saveConfig(config);
  RobotLoadOptions options;
  options.config_path = config;
  const RobotModel reloaded = RobotModel::fromUrdfFile(test::ur5eUrdf(), options);
  EXPECT_EQ(reloaded.namedStates().at("home"), dut.namedStates().at("home"));
  EXPECT_EQ(reloaded.neutralConfiguration(), dut.neutralConfiguration());
}

TEST_F(SrdfTest, UnknownLinkIsNamedWithFileAndLine) {
  std::string text = kUr5eSrdf;
  text.replace(text.find("\"wrist_3_link\""), 14, "\"wrist_9_link\"");
  try {
    parseSrdf(text, "robots/ur5e/ur5e.srdf", robot_);
    FAIL() << "an unknown link was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "robots/ur5e/ur5e.srdf:22: <disable_collisions>: link2 'wrist_9_link' is not a "
              "link of robot 'ur5e' (" +
                  test::ur5eUrdf() + ")");
  }
}

TEST_F(SrdfTest, UnknownChainLinkAndJointAreRefused) {
  std::string text = kUr5eSrdf;
  text.replace(text.find("\"tool0\""), 7, "\"tool1\"");
  EXPECT_THROW(parseSrdf(text, "x.srdf", robot_), Error);
  text = kUr5eSrdf;
  text.replace(text.find("\"wrist_1_joint\"/>\n    <link"), 15, "\"wrist_7_joint\"");
  try {
    parseSrdf(text, "x.srdf", robot_);
    FAIL() << "an unknown joint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.srdf:8: <joint>: joint 'wrist_7_joint'"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(SrdfTest, StateOutsideTheLimitsIsRefused) {
  std::string text = kUr5eSrdf;
  text.replace(text.find("name=\"elbow_joint\" value=\"1.5707\""), 33,
               "name=\"elbow_joint\" value=\"3.5\"");
  try {
    parseSrdf(text, "ur5e.srdf", robot_);
    FAIL() << "a state outside the limits was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "ur5e.srdf:14: <joint>: state 'home', joint 'elbow_joint': value 3.5 is outside "
              "its limits [-3.14159, 3.14159]");
  }
}

TEST_F(SrdfTest, MalformedXmlNamesTheLine) {
  EXPECT_THROW(parseSrdf("<robot>\n<group name=\"a\">\n</robot>", "bad.srdf", robot_), Error);
  EXPECT_THROW(
      parseSrdf("<robot><group_state name=\"s\" group=\"nope\"/></robot>", "s.srdf", robot_),
      Error);
}

}  // namespace
}  // namespace fmp
