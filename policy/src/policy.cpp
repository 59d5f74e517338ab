// TEMPORARY: the policy issue replaces this file with the LibTorch implementation.
#include "fmp/policy/policy.h"

#include "fmp/core/error.h"

namespace fmp::policy {

const char* stageName() { return "policy"; }

struct FlowPolicy::Impl {
  nlohmann::json metadata;
};

FlowPolicy::FlowPolicy(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FlowPolicy::~FlowPolicy() = default;

std::unique_ptr<FlowPolicy> FlowPolicy::load(const std::string& model_path, const RobotModel&,
                                             const std::string&) {
  throw Error(model_path + ": the policy stage is not built yet");
}
Candidates FlowPolicy::sample(const PolicyQuery&, const SampleSettings&) const { return {}; }
int FlowPolicy::chunkSize() const { return 0; }
int FlowPolicy::rolloutSteps() const { return 0; }
double FlowPolicy::maxStepRad() const { return 0.0; }
const nlohmann::json& FlowPolicy::metadata() const { return impl_->metadata; }
void setTorchThreads(int) {}

}  // namespace fmp::policy
