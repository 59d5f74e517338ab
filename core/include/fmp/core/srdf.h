// Reading MoveIt's SRDF (planning groups, named states, disabled collision pairs) for a robot.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "fmp/core/robot_model.h"

namespace fmp {

/// One `<group>`: a chain and/or its listed joints and links (every name a URDF name).
struct SrdfGroup {
  std::string name;
  std::string base_link;  ///< `<chain base_link>`; empty when the group has no chain
  std::string tip_link;   ///< `<chain tip_link>`
  std::vector<std::string> joints;
  std::vector<std::string> links;
  std::vector<std::string> subgroups;  ///< `<group name>` members
  int line{0};
};

/// One `<group_state>`: joint values (rad or m) by URDF joint name.
struct SrdfState {
  std::string name;
  std::string group;
  std::map<std::string, double> joint_values;
  int line{0};
};

/// What an SRDF says about a robot.
struct Srdf {
  std::string source;  ///< file name (or given name) used in messages
  std::string robot_name;
  std::vector<SrdfGroup> groups;
  std::vector<SrdfState> states;
  std::vector<DisabledPair> disabled_pairs;  ///< reason as written ("Adjacent", "Never", ...)
  /// Elements fmp reads and does not use, as "end_effector 'hand'", "virtual_joint 'world'".
  std::vector<std::string> ignored;

  /// The group of that name, or nullptr.
  const SrdfGroup* findGroup(const std::string& name) const;
  /// The named states of `group`, each in the planning-chain order of `robot` (joints of the
  /// state outside the chain are dropped). Throws fmp::Error naming the file, line and state
  /// when a chain joint has no value.
  std::map<std::string, Eigen::VectorXd> chainStates(const RobotModel& robot,
                                                     const std::string& group) const;
};

/// Parses SRDF text and checks it against `robot` (its URDF): an unknown link or joint, a named
/// state value outside the joint's limits, a group state of an unknown group, a missing
/// attribute or malformed XML throw fmp::Error "<source>:<line>: <element ...>: ..." naming the
/// value. `<end_effector>`, `<virtual_joint>` and other elements are listed in `ignored`.
Srdf parseSrdf(const std::string& xml, const std::string& source, const RobotModel& robot);
/// Reads and parses an SRDF file; throws fmp::Error when it cannot be read.
Srdf readSrdfFile(const std::string& path, const RobotModel& robot);

}  // namespace fmp
