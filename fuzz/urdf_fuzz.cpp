// libFuzzer harness: URDF text through fmp's robot loader (chain, limits, geometry, the
// self-collision config), then forward kinematics at the middle of the limits.
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/robot_model.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    fmp::RobotLoadOptions options;
    options.link_meshes =
        fmp::LinkMeshMode::Hull;  // a mesh's pieces are the decomposition's harness, not this one's
    const fmp::RobotModel robot = fmp::RobotModel::fromUrdfString(
        fmp::fuzz::text(data, size), "fuzz.urdf", FMP_SOURCE_DIR "/robots/ur5e", options);
    fmp::KinematicsData kin(robot);
    const Eigen::VectorXd mid = 0.5 * (robot.lowerLimits() + robot.upperLimits());
    fmp::forwardKinematics(robot, kin, mid);
    (void)fmp::endEffectorPose(robot, kin);
  } catch (const fmp::Error&) {
  }
  return 0;
}
