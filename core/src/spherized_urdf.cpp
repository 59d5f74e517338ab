// Reading a spherized URDF (one <sphere> collision per sphere per link) as a robot's sphere model.
#include <tinyxml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/sphere_model.h"
#include "robot_xml.h"

namespace fmp {
namespace {

std::string at(const std::string& path, const TiXmlElement& e) {
  return path + ":" + std::to_string(e.Row());
}

/// The numbers of an attribute such as xyz="0 0 0.1"; `count` of them or an error.
std::vector<double> numbers(const TiXmlElement& e, const char* attribute, size_t count,
                            const std::string& where) {
  const char* text = e.Attribute(attribute);
  std::vector<double> out;
  if (!text) return out;
  std::istringstream in(text);
  double v = 0.0;
  while (in >> v) out.push_back(v);
  if (!in.eof() || out.size() != count ||
      !std::all_of(out.begin(), out.end(), [](double x) { return std::isfinite(x); })) {
    throw Error(where + ": <" + e.ValueStr() + " " + attribute + ">: expected " +
                std::to_string(count) + " numbers, got '" + text + "'");
  }
  return out;
}

}  // namespace

SpherizedUrdf readSpherizedUrdf(const RobotModel& robot, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the spherized URDF");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::string text = bytes.str();
  TiXmlDocument doc;
  const TiXmlElement* root = &robotXmlRoot(doc, text, path, "a URDF");

  // Each link's pose in its body's frame: fixed joints fold links into bodies rigidly, so any
  // configuration shows it.
  KinematicsData data(robot);
  forwardKinematics(robot, data,
                    Eigen::VectorXd::Zero(robot.dof())
                        .cwiseMax(robot.lowerLimits())
                        .cwiseMin(robot.upperLimits()));
  SpherizedUrdf out;
  out.hash = contentHash(text);
  for (const TiXmlElement* link = root->FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name");
    if (!name) throw Error(at(path, *link) + ": <link> without a name");
    int spheres_here = 0;
    for (const TiXmlElement* c = link->FirstChildElement("collision"); c;
         c = c->NextSiblingElement("collision")) {
      const TiXmlElement* geometry = c->FirstChildElement("geometry");
      const TiXmlElement* sphere = geometry ? geometry->FirstChildElement("sphere") : nullptr;
      if (!sphere) {
        ++out.ignored_shapes;
        continue;
      }
      const std::string where = at(path, *sphere) + ": link '" + name + "'";
      const int index = robot.findLink(name);
      if (index < 0) {
        throw Error(where + ": robot '" + robot.name() +
                    "' has no such link (a sphere model for another robot?)");
      }
      double radius = 0.0;
      const char* r = sphere->Attribute("radius");
      if (!r || sphere->QueryDoubleAttribute("radius", &radius) != TIXML_SUCCESS ||
          !std::isfinite(radius) || !(radius > 0)) {
        throw Error(where + ": <sphere radius>: expected a positive number, got '" +
                    std::string(r ? r : "nothing") + "'");
      }
      Eigen::Vector3d centre_link = Eigen::Vector3d::Zero();
      if (const TiXmlElement* origin = c->FirstChildElement("origin")) {
        const std::vector<double> xyz = numbers(*origin, "xyz", 3, at(path, *origin));
        if (!xyz.empty()) centre_link = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
      }
      const int body = robot.links()[static_cast<size_t>(index)].body;
      const Eigen::Isometry3d body_T_link = data.base_T_link[static_cast<size_t>(body)].inverse() *
                                            data.base_T_link[static_cast<size_t>(index)];
      out.spheres.push_back({body, body_T_link * centre_link, radius});
      ++spheres_here;
    }
    out.links += spheres_here > 0;
  }
  // Bodies in model order, as a fitted model lists them.
  std::stable_sort(
      out.spheres.begin(), out.spheres.end(),
      [](const CollisionSphere& a, const CollisionSphere& b) { return a.body < b.body; });
  if (out.spheres.empty())
    throw Error(path + ": no <collision><geometry><sphere> elements: not a spherized URDF");
  return out;
}

}  // namespace fmp
