// Reading MoveIt's SRDF: planning groups, named states and disabled pairs, checked against the
// URDF.
#include "fmp/core/srdf.h"

#include <tinyxml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "fmp/core/error.h"
#include "robot_xml.h"

namespace fmp {
namespace {

/// "<source>:<line>: <element>" — the start of every message about one element.
std::string at(const std::string& source, const TiXmlElement& e) {
  return source + ":" + std::to_string(e.Row()) + ": <" + e.ValueStr() + ">";
}

std::string requiredAttribute(const TiXmlElement& e, const char* name, const std::string& source) {
  const char* value = e.Attribute(name);
  if (!value || !*value) throw Error(at(source, e) + ": missing attribute '" + name + "'");
  return value;
}

const Joint* findJoint(const RobotModel& robot, const std::string& name) {
  for (const Joint& j : robot.joints())
    if (j.name == name) return &j;
  return nullptr;
}

std::string linkAttribute(const TiXmlElement& e, const char* name, const std::string& source,
                          const RobotModel& robot) {
  const std::string link = requiredAttribute(e, name, source);
  if (robot.findLink(link) < 0) {
    throw Error(at(source, e) + ": " + name + " '" + link + "' is not a link of robot '" +
                robot.name() + "' (" + robot.source() + ")");
  }
  return link;
}

std::string jointAttribute(const TiXmlElement& e, const std::string& source,
                           const RobotModel& robot) {
  const std::string joint = requiredAttribute(e, "name", source);
  if (!findJoint(robot, joint)) {
    throw Error(at(source, e) + ": joint '" + joint + "' is not a joint of robot '" + robot.name() +
                "' (" + robot.source() + ")");
  }
  return joint;
}

SrdfGroup readGroup(const TiXmlElement& e, const std::string& source, const RobotModel& robot) {
  SrdfGroup group;
  group.name = requiredAttribute(e, "name", source);
  group.line = e.Row();
  for (const TiXmlElement* m = e.FirstChildElement(); m; m = m->NextSiblingElement()) {
    const std::string kind = m->ValueStr();
    if (kind == "chain") {
      group.base_link = linkAttribute(*m, "base_link", source, robot);
      group.tip_link = linkAttribute(*m, "tip_link", source, robot);
    } else if (kind == "joint") {
      group.joints.push_back(jointAttribute(*m, source, robot));
    } else if (kind == "link") {
      group.links.push_back(linkAttribute(*m, "name", source, robot));
    } else if (kind == "group") {
      group.subgroups.push_back(requiredAttribute(*m, "name", source));
    } else {
      throw Error(at(source, *m) + ": unknown member of group '" + group.name + "'");
    }
  }
  return group;
}

SrdfState readState(const TiXmlElement& e, const std::string& source, const RobotModel& robot) {
  SrdfState state;
  state.name = requiredAttribute(e, "name", source);
  state.group = requiredAttribute(e, "group", source);
  state.line = e.Row();
  for (const TiXmlElement* j = e.FirstChildElement("joint"); j;
       j = j->NextSiblingElement("joint")) {
    const std::string name = jointAttribute(*j, source, robot);
    const std::string text = requiredAttribute(*j, "value", source);
    std::istringstream in(text);
    double value = 0.0;
    // MoveIt writes one number per single-DOF joint.
    if (!(in >> value) || !(in >> std::ws).eof() || !std::isfinite(value)) {
      throw Error(at(source, *j) + ": state '" + state.name + "', joint '" + name + "': value '" +
                  text + "' is not a number");
    }
    const Joint& joint = *findJoint(robot, name);
    if (value < joint.lower - kJointLimitTolerance || value > joint.upper + kJointLimitTolerance) {
      std::ostringstream msg;
      msg << at(source, *j) << ": state '" << state.name << "', joint '" << name << "': value "
          << text << " is outside its limits [" << joint.lower << ", " << joint.upper << "]";
      throw Error(msg.str());
    }
    state.joint_values[name] = value;
  }
  return state;
}

}  // namespace

const SrdfGroup* Srdf::findGroup(const std::string& name) const {
  for (const SrdfGroup& g : groups)
    if (g.name == name) return &g;
  return nullptr;
}

std::map<std::string, Eigen::VectorXd> Srdf::chainStates(const RobotModel& robot,
                                                         const std::string& group) const {
  std::map<std::string, Eigen::VectorXd> out;
  const std::vector<std::string> names = robot.chainJointNames();
  for (const SrdfState& s : states) {
    if (s.group != group) continue;
    Eigen::VectorXd q(robot.dof());
    for (int i = 0; i < robot.dof(); ++i) {
      const auto it = s.joint_values.find(names[static_cast<size_t>(i)]);
      if (it == s.joint_values.end()) {
        throw Error(source + ":" + std::to_string(s.line) + ": <group_state>: state '" + s.name +
                    "' gives no value for chain joint '" + names[static_cast<size_t>(i)] + "'");
      }
      q[i] = it->second;
    }
    out[s.name] = q;
  }
  return out;
}

Srdf parseSrdf(const std::string& xml, const std::string& source, const RobotModel& robot) {
  TiXmlDocument doc;
  const TiXmlElement* root = &robotXmlRoot(doc, xml, source, "an SRDF");
  Srdf srdf;
  srdf.source = source;
  if (const char* name = root->Attribute("name")) srdf.robot_name = name;
  for (const TiXmlElement* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string kind = e->ValueStr();
    if (kind == "group") {
      srdf.groups.push_back(readGroup(*e, source, robot));
    } else if (kind == "group_state") {
      srdf.states.push_back(readState(*e, source, robot));
    } else if (kind == "disable_collisions") {
      DisabledPair pair;
      pair.link_a = linkAttribute(*e, "link1", source, robot);
      pair.link_b = linkAttribute(*e, "link2", source, robot);
      const char* reason = e->Attribute("reason");
      pair.reason = reason ? reason : "";
      srdf.disabled_pairs.push_back(pair);
    } else {
      const char* name = e->Attribute("name");
      srdf.ignored.push_back(kind + " '" + (name ? name : "") + "'");
    }
  }
  for (const SrdfState& s : srdf.states) {
    if (!srdf.findGroup(s.group)) {
      throw Error(source + ":" + std::to_string(s.line) + ": <group_state>: state '" + s.name +
                  "' names unknown group '" + s.group + "'");
    }
  }
  return srdf;
}

Srdf readSrdfFile(const std::string& path, const RobotModel& robot) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the SRDF file");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return parseSrdf(bytes.str(), path, robot);
}

}  // namespace fmp
