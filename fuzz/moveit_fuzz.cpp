// libFuzzer harness: MoveIt planning-scene and motion-plan-request YAML (the first byte picks
// which), read as `fmp import moveit` reads them, for fmp's UR5e.
#include "fmp/core/error.h"
#include "fmp/core/robot_model.h"
#include "fmp/generator/scene_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fmp::RobotModel robot =
      fmp::RobotModel::fromUrdfFile(FMP_SOURCE_DIR "/robots/ur5e/ur5e.urdf");
  if (size < 1) return 0;
  const std::string& path = fmp::fuzz::inputFile(data + 1, size - 1, ".yaml");
  try {
    if (data[0] % 2 == 0) {
      fmp::generator::ImportedScene scene = fmp::generator::readMoveItScene(path);
      (void)fmp::generator::allowMoveItContacts(scene, robot);
    } else {
      (void)fmp::generator::readMoveItRequest(path, robot);
    }
  } catch (const fmp::Error&) {
  }
  return 0;
}
