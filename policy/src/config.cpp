// ModelConfig and TrainSettings as JSON (Torch-free).
#include <algorithm>
#include <set>
#include <vector>

#include "fmp/core/error.h"
#include "fmp/core/settings_fields.h"
#include "fmp/policy/train.h"

namespace fmp::policy {

// clang-format off
#define FMP_MODEL_FIELDS(X) \
  X(dof) \
  X(chunk) \
  X(rollout) \
  X(d_model) \
  X(heads) \
  X(layers) \
  X(ff) \
  X(robot_points) \
  X(robot_sa1_centers) \
  X(robot_sa1_k) \
  X(robot_sa1_radius) \
  X(robot_tokens) \
  X(robot_sa2_k) \
  X(robot_sa2_radius) \
  X(scene_points) \
  X(scene_sa1_centers) \
  X(scene_sa1_k) \
  X(scene_sa1_radius) \
  X(scene_tokens) \
  X(scene_sa2_k) \
  X(scene_sa2_radius) \
  X(head_hidden) \
  X(head_layers) \
  X(time_embed) \
  X(gmm_components) \
  X(diffusion_steps) \
  X(unet_channels)
// clang-format on

/// The head's string fields (a model file older than them reads as flow / mlp).
#define FMP_MODEL_TEXT_FIELDS(X) X(head) X(head_arch)

nlohmann::json ModelConfig::toJson() const {
  nlohmann::json j;
#define FMP_TO(f) j[#f] = f;
  FMP_MODEL_FIELDS(FMP_TO)
  FMP_MODEL_TEXT_FIELDS(FMP_TO)
#undef FMP_TO
  j["why"] = {{"chunk", "H increments per policy call"},
              {"rollout",
               "T = training trajectories' steps rounded up to a multiple of H, so one "
               "rollout covers a whole expert trajectory (T/H policy calls)"}};
  return j;
}

ModelConfig ModelConfig::fromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": model config must be a JSON object");
  ModelConfig c;
  std::set<std::string> known{"why"};
#define FMP_FROM(f)                                                                \
  known.insert(#f);                                                                \
  if (j.contains(#f)) {                                                            \
    if (!j[#f].is_number())                                                        \
      throw Error(where + ": model." #f " must be a number, got " + j[#f].dump()); \
    j[#f].get_to(c.f);                                                             \
  }
  FMP_MODEL_FIELDS(FMP_FROM)
#undef FMP_FROM
#define FMP_FROM_TEXT(f)                                                           \
  known.insert(#f);                                                                \
  if (j.contains(#f)) {                                                            \
    if (!j[#f].is_string())                                                        \
      throw Error(where + ": model." #f " must be a string, got " + j[#f].dump()); \
    j[#f].get_to(c.f);                                                             \
  }
  FMP_MODEL_TEXT_FIELDS(FMP_FROM_TEXT)
#undef FMP_FROM_TEXT
  for (const auto& item : j.items())
    if (!known.count(item.key()))
      throw Error(where + ": unknown model config key '" + item.key() + "'");
  c.validate();
  return c;
}

const std::vector<std::string>& headNames() {
  static const std::vector<std::string> names{"flow", "diffusion", "gmm", "regression"};
  return names;
}

const std::vector<std::string>& headArchNames() {
  static const std::vector<std::string> names{"mlp", "unet", "transformer", "dit"};
  return names;
}

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

bool oneOf(const std::string& value, const std::vector<std::string>& names) {
  return std::find(names.begin(), names.end(), value) != names.end();
}

}  // namespace

void ModelConfig::validate() const {
  if (!oneOf(head, headNames()))
    throw Error("model config: head '" + head + "' is not one of " + joined(headNames()));
  if (!oneOf(head_arch, headArchNames()))
    throw Error("model config: head_arch '" + head_arch + "' is not one of " +
                joined(headArchNames()));
  if ((head == "gmm" || head == "regression") && head_arch != "mlp")
    throw Error("model config: the " + head + " head has an MLP only (head_arch " + head_arch +
                " is for flow and diffusion)");
  if (gmm_components < 1)
    throw Error("model config: the gmm head needs gmm_components K >= 1, got " +
                std::to_string(gmm_components));
  if (diffusion_steps < 1)
    throw Error("model config: the diffusion head needs diffusion_steps >= 1, got " +
                std::to_string(diffusion_steps));
  auto positive = [](const char* name, double v) {
    if (!(v > 0))
      throw Error(std::string("model config: ") + name + " must be > 0, got " + std::to_string(v));
  };
#define FMP_POS(f) positive(#f, static_cast<double>(f));
  FMP_MODEL_FIELDS(FMP_POS)
#undef FMP_POS
  if (d_model % heads != 0)
    throw Error("model config: d_model (" + std::to_string(d_model) +
                ") must be a multiple of heads (" + std::to_string(heads) + ")");
  if (time_embed % 2 != 0)
    throw Error("model config: time_embed must be even, got " + std::to_string(time_embed));
  if (rollout % chunk != 0)
    throw Error("model config: rollout T (" + std::to_string(rollout) +
                ") must be a multiple of chunk H (" + std::to_string(chunk) + ")");
  if (scene_sa1_centers > scene_points || scene_tokens > scene_sa1_centers)
    throw Error("model config: need scene_tokens <= scene_sa1_centers <= scene_points");
  if (head_arch == "unet" && unet_channels % 8 != 0)
    throw Error(
        "model config: unet_channels must be a multiple of 8 (GroupNorm of 8 groups), got " +
        std::to_string(unet_channels));
  if (head_arch == "unet" && chunk % 2 != 0)
    throw Error("model config: the unet head halves the chunk, so chunk H must be even, got " +
                std::to_string(chunk));
  if (robot_sa1_centers > robot_points || robot_tokens > robot_sa1_centers)
    throw Error("model config: need robot_tokens <= robot_sa1_centers <= robot_points");
}

nlohmann::json TrainSettings::toJson() const {
  nlohmann::json j = settings::toJson(*this);
  j["optimizer"] = "AdamW";
  j["schedule"] = "linear warm-up + cosine";
  j["model"] = model.toJson();
  return j;
}

TrainSettings TrainSettings::fromJson(const nlohmann::json& j, const std::string& where) {
  TrainSettings s = settings::fromJson<TrainSettings>(j, where);
  if (j.contains("model")) s.model = ModelConfig::fromJson(j["model"], where + ": model");
  return s;
}

std::optional<std::string> TrainSettings::resumeMismatch(const nlohmann::json& stored) const {
  if (auto differs = settings::firstDifference(stored, *this)) return differs;
  // The model config through its own reader, so that a config field added since counts as its
  // default too.
  const ModelConfig was = stored.is_object() && stored.contains("model")
                              ? ModelConfig::fromJson(stored["model"], "checkpoint: model")
                              : ModelConfig{};
  if (was.toJson() != model.toJson())
    return "/model = " + stored.value("model", nlohmann::json()).dump() + "; this run asks for " +
           model.toJson().dump();
  return std::nullopt;
}

}  // namespace fmp::policy
