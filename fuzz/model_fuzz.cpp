// libFuzzer harness: a model file (what `fmp train` writes: a Torch archive with metadata JSON
// and parameters) through the metadata reader and the full policy load for fmp's UR5e.
#include "fmp/core/error.h"
#include "fmp/core/robot_model.h"
#include "fmp/policy/policy.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fmp::RobotModel robot =
      fmp::RobotModel::fromUrdfFile(FMP_SOURCE_DIR "/robots/ur5e/ur5e.urdf");
  const std::string& path = fmp::fuzz::inputFile(data, size, ".pt");
  try {
    (void)fmp::policy::readModelMetadata(path);
    (void)fmp::policy::FlowPolicy::load(path, robot);
  } catch (const fmp::Error&) {
  }
  return 0;
}
