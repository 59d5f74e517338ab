// ModelConfig and TrainSettings as JSON (Torch-free).
#include <set>

#include "fmp/core/error.h"
#include "fmp/policy/train.h"

namespace fmp::policy {

#define FMP_MODEL_FIELDS(X)                                                                       \
  X(dof) X(chunk) X(rollout) X(d_model) X(heads) X(layers) X(ff) X(robot_points)                 \
  X(robot_sa1_centers) X(robot_sa1_k) X(robot_sa1_radius) X(robot_tokens) X(robot_sa2_k)          \
  X(robot_sa2_radius) X(scene_points) X(scene_sa1_centers) X(scene_sa1_k) X(scene_sa1_radius)     \
  X(scene_tokens) X(scene_sa2_k) X(scene_sa2_radius) X(head_hidden) X(head_layers) X(time_embed)

nlohmann::json ModelConfig::toJson() const {
  nlohmann::json j;
#define FMP_TO(f) j[#f] = f;
  FMP_MODEL_FIELDS(FMP_TO)
#undef FMP_TO
  j["why"] = {{"chunk", "H increments per policy call"},
              {"rollout", "T = training trajectories' steps rounded up to a multiple of H, so one "
                          "rollout covers a whole expert trajectory (T/H policy calls)"}};
  return j;
}

ModelConfig ModelConfig::fromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": model config must be a JSON object");
  ModelConfig c;
  std::set<std::string> known{"why"};
#define FMP_FROM(f)                                                                               \
  known.insert(#f);                                                                               \
  if (j.contains(#f)) {                                                                           \
    if (!j[#f].is_number()) throw Error(where + ": model." #f " must be a number, got " + j[#f].dump()); \
    j[#f].get_to(c.f);                                                                            \
  }
  FMP_MODEL_FIELDS(FMP_FROM)
#undef FMP_FROM
  for (const auto& item : j.items())
    if (!known.count(item.key())) throw Error(where + ": unknown model config key '" + item.key() + "'");
  c.validate();
  return c;
}

void ModelConfig::validate() const {
  auto positive = [](const char* name, double v) {
    if (!(v > 0)) throw Error(std::string("model config: ") + name + " must be > 0, got " + std::to_string(v));
  };
#define FMP_POS(f) positive(#f, static_cast<double>(f));
  FMP_MODEL_FIELDS(FMP_POS)
#undef FMP_POS
  if (d_model % heads != 0) throw Error("model config: d_model (" + std::to_string(d_model) + ") must be a multiple of heads (" + std::to_string(heads) + ")");
  if (time_embed % 2 != 0) throw Error("model config: time_embed must be even, got " + std::to_string(time_embed));
  if (rollout % chunk != 0) throw Error("model config: rollout T (" + std::to_string(rollout) + ") must be a multiple of chunk H (" + std::to_string(chunk) + ")");
  if (scene_sa1_centers > scene_points || scene_tokens > scene_sa1_centers) throw Error("model config: need scene_tokens <= scene_sa1_centers <= scene_points");
  if (robot_sa1_centers > robot_points || robot_tokens > robot_sa1_centers) throw Error("model config: need robot_tokens <= robot_sa1_centers <= robot_points");
}

nlohmann::json TrainSettings::toJson() const {
  return {{"steps", steps}, {"batch", batch}, {"scenes_per_batch", scenes_per_batch}, {"lr", lr},
          {"weight_decay", weight_decay}, {"warmup_fraction", warmup_fraction}, {"min_lr_ratio", min_lr_ratio},
          {"grad_clip", grad_clip}, {"ema", ema}, {"eval_every", eval_every}, {"val_samples", val_samples},
          {"val_fraction", val_fraction}, {"max_trajectories", max_trajectories}, {"seed", seed},
          {"augment", augment}, {"optimizer", "AdamW"}, {"schedule", "linear warm-up + cosine"}, {"auto_rollout", auto_rollout},
          {"model", model.toJson()}};
}

}  // namespace fmp::policy
