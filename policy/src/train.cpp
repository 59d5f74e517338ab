// Flow-matching training of the Flow Motion Policy (paper Alg. 1), resumable and deterministic.
#include "fmp/policy/train.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "augment.h"
#include "data.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/rng.h"
#include "fmp/core/shutdown.h"
#include "fmp/core/version.h"
#include "fmp/db/database.h"
#include "fmp/db/provenance.h"
#include "fmp/db/rows.h"
#include "fmp/policy/policy.h"
#include "fmp/policy/training_data.h"
#include "model.h"
#include "training_data_impl.h"

namespace fmp::policy {

namespace {

using Clock = std::chrono::steady_clock;

std::string formatEta(double seconds) {
  const int s = static_cast<int>(std::max(0.0, seconds));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%d:%02d:%02d", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

/// One batch of training (or validation) samples as tensors on the device.
struct Batch {
  torch::Tensor q, goal, robot_points, x0, mask, scene_of;  // scene_of: [B] index into `scenes`
  std::vector<int> scenes;                                  // dataset scene indices
  std::vector<double> scene_yaw;  // rotation of each scene about z (empty: none)
};

class Trainer {
 public:
  Trainer(const TrainSettings& s, const RobotModel& robot)
      : s_(s), robot_(robot), device_(parseDevice(s.device)) {}

  TrainResult run();
  /// Reads the data and prepares its normalisation and point-set indices (no network).
  void prepareData();
  /// The batch of training step `step` (it depends only on the seed and the step).
  Batch stepBatch(int step);
  const TrainingData& data() const { return *data_; }

 private:
  /// The samples of `keys` (keys[i] in batch scene scene_of[i]) as tensors on the device.
  Batch makeBatch(Split split, const std::vector<SampleKey>& keys,
                  const std::vector<int>& scene_of);
  torch::Tensor loss(FlowNet& net, const Batch& b, const torch::Tensor& tau,
                     const torch::Tensor& eps);
  torch::Tensor sceneTokens(FlowNet& net, const std::vector<int>& scenes,
                            const std::vector<double>& yaw = {});
  double validationLoss(FlowNet& net);
  double learningRate(int step) const;
  void saveCheckpoint(int step, const nlohmann::json& curve, double elapsed);
  /// What the model file says about itself (config, normalisation, data, training so far).
  nlohmann::json modelMeta(int step, const nlohmann::json& curve, double wall_s,
                           double samples_per_s, double data_share) const;

  TrainSettings s_;
  const RobotModel& robot_;
  torch::Device device_;
  ModelConfig config_;
  std::unique_ptr<TrainingData> data_;
  Normalization norm_;
  CloudIndex robot_index_;
  std::vector<CloudIndex> scene_index_;
  std::vector<torch::Tensor> scene_points_;
  NormalizationTensors norm_t_;  // norm_ on the device
  FlowNet net_{nullptr}, ema_{nullptr};
  std::unique_ptr<torch::optim::AdamW> optim_;
  int64_t run_id_{0};
  int64_t n_params_{0};
};

double Trainer::learningRate(int step) const {
  const int warm = std::max(1, static_cast<int>(std::lround(s_.warmup_fraction * s_.steps)));
  if (step < warm) return s_.lr * (step + 1) / warm;
  const double progress = static_cast<double>(step - warm) / std::max(1, s_.steps - warm);
  const double lo = s_.lr * s_.min_lr_ratio;
  return lo + (s_.lr - lo) * 0.5 * (1.0 + std::cos(M_PI * std::min(1.0, progress)));
}

Batch Trainer::makeBatch(Split split, const std::vector<SampleKey>& keys,
                         const std::vector<int>& scene_of_key) {
  const int b = static_cast<int>(keys.size()), dof = config_.dof, h = config_.chunk,
            nr = data_->impl().cloud->size();
  std::vector<float> q(static_cast<size_t>(b * dof)), goal(q.size()),
      pts(static_cast<size_t>(b) * static_cast<size_t>(nr) * 3);
  std::vector<float> x0(static_cast<size_t>(b * h * dof)), mask(static_cast<size_t>(b * h));
  std::vector<int64_t> scene_of(static_cast<size_t>(b));
  Batch out;
  for (int i = 0; i < b; ++i) {
    const size_t k = static_cast<size_t>(i);
    data_->fill(
        split, keys[k], q.data() + k * static_cast<size_t>(dof),
        goal.data() + k * static_cast<size_t>(dof), pts.data() + k * static_cast<size_t>(nr) * 3,
        x0.data() + k * static_cast<size_t>(h * dof), mask.data() + k * static_cast<size_t>(h));
    scene_of[k] = scene_of_key[k];
  }
  auto f32 = [&](std::vector<float>& v, std::vector<int64_t> shape) {
    return torch::from_blob(v.data(), shape, torch::kFloat32).clone().to(device_);
  };
  out.q = (f32(q, {b, dof}) - norm_t_.q_mean) / norm_t_.q_std;
  out.goal = (f32(goal, {b, dof}) - norm_t_.q_mean) / norm_t_.q_std;
  out.robot_points = f32(pts, {b, nr, 3});
  out.x0 = ((f32(x0, {b, h, dof}) - norm_t_.dq_mean) / norm_t_.dq_std).reshape({b, h * dof});
  out.mask = f32(mask, {b, h}).unsqueeze(-1).expand({b, h, dof}).reshape({b, h * dof});
  out.scene_of = torch::from_blob(scene_of.data(), {b}, torch::kInt64).clone().to(device_);
  return out;
}

Batch Trainer::stepBatch(int step) {
  const StepBatch sb = data_->stepBatch(step);
  Batch b = makeBatch(Split::Train, sb.keys, sb.scene_of);
  b.scenes = sb.scenes;
  b.scene_yaw = sb.scene_yaw;
  return b;
}

void Trainer::prepareData() {
  data_ = std::make_unique<TrainingData>(s_, robot_);
  s_.model = config_ = data_->settings().model;
  norm_ = data_->normalization();
  const TrainingData::Impl& d = data_->impl();
  robot_index_ = toIndex(d.cloud->grouping(), config_, false, device_);
  for (const SceneCloud& sc : d.data.scenes) {
    scene_index_.push_back(toIndex(sc.grouping, config_, true, device_));
    scene_points_.push_back(torch::from_blob(const_cast<float*>(sc.points.data()),
                                             {config_.scene_points, 3}, torch::kFloat32)
                                .clone()
                                .to(device_));
  }
  norm_t_ = NormalizationTensors(norm_, device_);
}

torch::Tensor Trainer::sceneTokens(FlowNet& net, const std::vector<int>& scenes,
                                   const std::vector<double>& yaw) {
  std::vector<torch::Tensor> pts;
  std::vector<const CloudIndex*> idx;
  for (size_t k = 0; k < scenes.size(); ++k) {
    const int sc = scenes[k];
    torch::Tensor p = scene_points_[static_cast<size_t>(sc)];
    if (!yaw.empty() && yaw[k] != 0.0) {
      // Distances are unchanged, so the scene's precomputed grouping stays valid.
      std::vector<float> turned = data_->impl().data.scenes[static_cast<size_t>(sc)].points;
      rotateAboutZ(turned.data(), config_.scene_points, yaw[k]);
      p = torch::from_blob(turned.data(), {config_.scene_points, 3}, torch::kFloat32)
              .clone()
              .to(device_);
    }
    pts.push_back(p);
    idx.push_back(&scene_index_[static_cast<size_t>(sc)]);
  }
  return net->encodeScene(torch::stack(pts), stackIndex(idx));
}

torch::Tensor Trainer::loss(FlowNet& net, const Batch& b, const torch::Tensor& tau,
                            const torch::Tensor& eps) {
  // Each scene of the batch is encoded once and shared by its samples.
  const torch::Tensor tokens = sceneTokens(net, b.scenes, b.scene_yaw).index_select(0, b.scene_of);
  return net->loss(net->encode(b.q, b.goal, b.robot_points, robot_index_, tokens), b.x0, b.mask,
                   tau, eps);
}

double Trainer::validationLoss(FlowNet& net) {
  torch::NoGradGuard guard;
  net->eval();
  double sum = 0.0;
  int64_t count = 0;
  const int bs = 64;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(deriveSeed(s_.seed, {0xFA11ULL}));
  const std::vector<SampleKey> val_keys = data_->validationKeys();
  for (size_t start = 0; start < val_keys.size(); start += bs) {
    const size_t end = std::min(val_keys.size(), start + bs);
    std::vector<SampleKey> keys(val_keys.begin() + static_cast<long>(start),
                                val_keys.begin() + static_cast<long>(end));
    std::vector<int> scenes, scene_of;
    for (const SampleKey& key : keys) {
      const int sc = data_->sceneOf(Split::Val, key.index);
      auto it = std::find(scenes.begin(), scenes.end(), sc);
      if (it == scenes.end()) {
        scenes.push_back(sc);
        scene_of.push_back(static_cast<int>(scenes.size() - 1));
      } else {
        scene_of.push_back(static_cast<int>(it - scenes.begin()));
      }
    }
    Batch b = makeBatch(Split::Val, keys, scene_of);
    b.scenes = scenes;
    const int64_t n = static_cast<int64_t>(keys.size());
    const torch::Tensor tau = torch::rand({n}, gen).to(device_);
    const torch::Tensor eps = torch::randn({n, config_.chunk * config_.dof}, gen).to(device_);
    sum += loss(net, b, tau, eps).item<double>() * static_cast<double>(n);
    count += n;
  }
  net->train();
  return sum / static_cast<double>(count);
}

void Trainer::saveCheckpoint(int step, const nlohmann::json& curve, double elapsed) {
  torch::serialize::OutputArchive archive, net_ar, ema_ar, opt_ar;
  const nlohmann::json meta = {{"settings", s_.toJson()},
                               {"step", step},
                               {"curve", curve},
                               {"elapsed_s", elapsed},
                               {"dataset_hash", data_->hash()}};
  archive.write("checkpoint", c10::IValue(meta.dump()));
  net_->save(net_ar);
  archive.write("net", net_ar);
  if (ema_) {
    ema_->save(ema_ar);
    archive.write("ema", ema_ar);
  }
  optim_->save(opt_ar);
  archive.write("optimizer", opt_ar);
  const std::string path = s_.out_path + ".ckpt";
  archive.save_to(path + ".tmp");
  std::filesystem::rename(path + ".tmp", path);
}

nlohmann::json Trainer::modelMeta(int step, const nlohmann::json& curve, double wall_s,
                                  double samples_per_s, double data_share) const {
  // Parameters (EMA when enabled) + everything needed to use and trace the model.
  nlohmann::json meta;
  meta["format"] = "fmp-flow-policy-1";
  meta["name"] = s_.name.empty() ? std::filesystem::path(s_.out_path).stem().string() : s_.name;
  meta["config"] = config_.toJson();
  meta["normalization"] = norm_.toJson();
  meta["train_settings"] = s_.toJson();
  meta["dataset_hash"] = data_->hash();
  meta["dataset"] = data_->provenance();
  meta["robot"] = {{"name", robot_.name()},
                   {"urdf", robot_.source()},
                   {"urdf_hash", contentHash(robot_.urdfText())},
                   {"dof", robot_.dof()},
                   {"joints", robot_.chainJointNames()}};
  meta["stats"] = {{"parameters", n_params_},
                   {"steps", step},
                   {"curve", curve},
                   {"wall_s", wall_s},
                   {"samples_per_s", samples_per_s},
                   {"data_share", data_share},
                   {"weights", ema_ ? "ema" : "last"}};
  meta["code_version"] = codeVersion();
  meta["created_at"] = db::utcNow();
  return meta;
}

TrainResult Trainer::run() {
  if (s_.steps <= 0 || s_.batch <= 0 || s_.scenes_per_batch <= 0)
    throw Error("fmp train: --steps, --batch and --scenes-per-batch must be > 0");
  setTorchThreads(s_.threads);
  keepAllocatorMemory();
  prepareData();

  torch::manual_seed(s_.seed);  // parameter initialisation
  net_ = FlowNet(config_);
  net_->to(device_);
  n_params_ = parameterCount(*net_);
  spdlog::info(
      "policy: {} parameters ({} head, {} network; H={}, T={}, d={}, layers={}, tokens 2+{}+{})",
      n_params_, config_.head, config_.head_arch, config_.chunk, config_.rollout, config_.d_model,
      config_.layers, config_.robot_tokens, config_.scene_tokens);
  if (s_.ema > 0) {
    ema_ = FlowNet(config_);
    ema_->to(device_);
    copyParameters(*net_, *ema_);
  }
  optim_ = std::make_unique<torch::optim::AdamW>(
      net_->parameters(), torch::optim::AdamWOptions(s_.lr).weight_decay(s_.weight_decay));

  const int64_t n_train_samples = data_->size(Split::Train);
  const int epoch_steps = static_cast<int>(std::max<int64_t>(1, n_train_samples / s_.batch));
  const int eval_every = s_.eval_every > 0 ? s_.eval_every : epoch_steps;
  spdlog::info("{} training samples ({} steps per epoch, validation every {} steps on {} samples)",
               n_train_samples, epoch_steps, eval_every, data_->validationKeys().size());

  // Resume.
  int step = 0;
  double elapsed_before = 0.0;
  nlohmann::json curve = nlohmann::json::array();
  const std::string ckpt = s_.out_path + ".ckpt";
  if (s_.resume && std::filesystem::exists(ckpt)) {
    torch::serialize::InputArchive archive, net_ar, opt_ar;
    archive.load_from(ckpt);
    c10::IValue meta_v;
    archive.read("checkpoint", meta_v);
    const nlohmann::json meta = nlohmann::json::parse(meta_v.toStringRef());
    if (const auto differs = s_.resumeMismatch(meta["settings"]))
      throw Error(ckpt + ": checkpoint was made with other settings or data (" + *differs +
                  "); delete it or pass --no-resume");
    if (canonicalHash(meta.value("dataset_hash", std::string())) != data_->hash())
      throw Error(ckpt +
                  ": checkpoint was made on other training rows (dataset hash differs); delete it "
                  "or pass --no-resume");
    archive.read("net", net_ar);
    net_->load(net_ar);
    if (ema_) {
      torch::serialize::InputArchive ema_ar;
      archive.read("ema", ema_ar);
      ema_->load(ema_ar);
    }
    archive.read("optimizer", opt_ar);
    optim_->load(opt_ar);
    step = meta["step"].get<int>();
    curve = meta["curve"];
    elapsed_before = meta["elapsed_s"].get<double>();
    spdlog::info("resuming from {} at step {}/{}", ckpt, step, s_.steps);
  }

  db::Database db = db::Database::open(s_.db_path);
  db::RunInfo info;
  info.kind = "train";
  info.seed = static_cast<int64_t>(s_.seed);
  info.settings_json = s_.toJson().dump();
  info.note = "fmp train --out " + s_.out_path +
              (step > 0 ? " (resumed at step " + std::to_string(step) + ")" : "");
  run_id_ = db::beginRun(db, info);

  TrainResult result;
  result.parameters = n_params_;
  net_->train();
  const auto t0 = Clock::now();
  double window_loss = 0.0;
  int window_steps = 0, steps_this_run = 0;
  double data_s = 0.0,
         probe_s = 0.0;  // batch assembly (sampling, FK of the robot cloud, tensors); probes
  try {
    while (step < s_.steps) {
      // The step's batch and noise depend only on (seed, step): a resumed run sees the same.
      const auto data_t0 = Clock::now();
      Batch b = stepBatch(step);
      data_s += std::chrono::duration<double>(Clock::now() - data_t0).count();
      auto gen = at::make_generator<at::CPUGeneratorImpl>(
          deriveSeed(s_.seed, {static_cast<uint64_t>(step), 1}));
      const torch::Tensor tau = torch::rand({s_.batch}, gen).to(device_);
      const torch::Tensor eps =
          torch::randn({s_.batch, config_.chunk * config_.dof}, gen).to(device_);

      const double lr = learningRate(step);
      for (auto& group : optim_->param_groups())
        static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
      optim_->zero_grad();
      const torch::Tensor l = loss(net_, b, tau, eps);
      l.backward();
      if (s_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(net_->parameters(), s_.grad_clip);
      optim_->step();
      if (ema_) {
        torch::NoGradGuard guard;
        const auto src = net_->parameters();
        auto dst = ema_->parameters();
        for (size_t i = 0; i < src.size(); ++i) dst[i].mul_(s_.ema).add_(src[i], 1.0 - s_.ema);
      }
      const double lv = l.item<double>();
      if (!std::isfinite(lv))
        throw Error("fmp train: loss became " + std::to_string(lv) + " at step " +
                    std::to_string(step) + " (lower --lr?)");
      result.step_losses.push_back(lv);
      window_loss += lv;
      ++window_steps;
      ++step;
      ++steps_this_run;
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      if (step % s_.log_every == 0 || step == s_.steps) {
        const double rate = steps_this_run * s_.batch / std::max(elapsed - probe_s, 1e-9);
        spdlog::info("step {}/{}  loss {:.4f}  lr {:.2e}  {:.0f} samples/s (data {:.0f} %)  ETA {}",
                     step, s_.steps, window_loss / window_steps, lr, rate,
                     100.0 * data_s / std::max(elapsed - probe_s, 1e-9),
                     formatEta((s_.steps - step) * s_.batch / std::max(rate, 1e-9)));
      }
      const bool probe_now =
          s_.probe && s_.probe_every > 0 && (step % s_.probe_every == 0 || step == s_.steps);
      if (step % eval_every == 0 || step == s_.steps || probe_now) {
        const double val = validationLoss(ema_ ? ema_ : net_);
        curve.push_back({{"step", step},
                         {"train_loss", window_loss / window_steps},
                         {"val_loss", val},
                         {"lr", lr},
                         {"elapsed_s", elapsed_before + elapsed}});
        spdlog::info("step {}/{}  validation loss {:.4f}", step, s_.steps, val);
        if (probe_now) {
          const std::string file = s_.out_path + ".probe.pt";
          const auto p0 = Clock::now();
          saveModelFile(file, ema_ ? ema_ : net_,
                        modelMeta(step, curve, elapsed_before + elapsed, 0.0, 0.0));
          curve.back()["probe"] = s_.probe(file, step);
          if (ema_) {
            // The raw weights too, so one run shows what the EMA buys.
            saveModelFile(file, net_, modelMeta(step, curve, elapsed_before + elapsed, 0.0, 0.0));
            curve.back()["probe_raw"] = s_.probe(file, step);
          }
          std::filesystem::remove(file);
          probe_s += std::chrono::duration<double>(Clock::now() - p0).count();
          spdlog::info("step {}/{}  probe {} ({:.0f} s)", step, s_.steps,
                       curve.back()["probe"].dump(),
                       std::chrono::duration<double>(Clock::now() - p0).count());
        }
        window_loss = 0.0;
        window_steps = 0;
      }
      // A shutdown signal stops training like --stop-after: a checkpoint at this step, the run
      // interrupted, and the same command continues from here.
      const bool stopping =
          (shutdownSignal() != 0 || (s_.stop_after > 0 && steps_this_run >= s_.stop_after)) &&
          step < s_.steps;
      if (step % s_.checkpoint_every == 0 || step == s_.steps || stopping)
        saveCheckpoint(step, curve, elapsed_before + elapsed);
      if (stopping) break;
    }
  } catch (...) {
    db::endRun(db, run_id_, "failed");
    throw;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  result.samples_per_s = steps_this_run * s_.batch / std::max(elapsed - probe_s, 1e-9);
  result.data_share = data_s / std::max(elapsed - probe_s, 1e-9);
  result.steps_done = step;
  result.curve = curve;
  result.run_id = run_id_;
  if (!curve.empty()) {
    result.last_train_loss = curve.back()["train_loss"].get<double>();
    result.last_val_loss = curve.back()["val_loss"].get<double>();
  }
  if (step < s_.steps) {
    db::endRun(db, run_id_, "interrupted");
    spdlog::info("stopped at step {}/{}; run the same command again to continue from {}", step,
                 s_.steps, ckpt);
    throwIfShutdown("at training step " + std::to_string(step) + " of " + std::to_string(s_.steps) +
                    " (checkpoint " + ckpt + ")");
    return result;
  }

  const nlohmann::json meta =
      modelMeta(step, curve, elapsed_before + elapsed, result.samples_per_s, result.data_share);
  saveModelFile(s_.out_path, ema_ ? ema_ : net_, meta);
  const std::string hash = modelFileHash(s_.out_path);
  {
    db::Transaction tx(db);
    result.model_id = db::insertModel(
        db, {run_id_, meta["name"].get<std::string>(), s_.out_path, hash, config_.toJson().dump(),
             norm_.toJson().dump(), meta["stats"].dump(), data_->hash()});
    tx.commit();
  }
  db::endRun(db, run_id_, "done");
  result.finished = true;
  spdlog::info("wrote {} (model id {} in {}; {:.0f} samples/s)", s_.out_path, result.model_id,
               s_.db_path, result.samples_per_s);
  return result;
}

}  // namespace

TrainResult trainPolicy(const TrainSettings& settings, const RobotModel& robot) {
  try {
    return Trainer(settings, robot).run();
  } catch (const Error&) {
    throw;
  } catch (const nlohmann::json::exception&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("fmp train: LibTorch error: " + torchMessage(e));
  }
}

std::map<std::string, FloatArray> trainerBatch(const TrainSettings& settings,
                                               const RobotModel& robot, int step) {
  Trainer trainer(settings, robot);
  trainer.prepareData();
  const Batch b = trainer.stepBatch(step);
  auto array = [](const torch::Tensor& t) {
    const torch::Tensor c = t.to(torch::kCPU).to(torch::kFloat32).contiguous();
    FloatArray a;
    a.shape = c.sizes().vec();
    a.values.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    return a;
  };
  std::map<std::string, FloatArray> out{{"q", array(b.q)},
                                        {"goal", array(b.goal)},
                                        {"target", array(b.x0)},
                                        {"mask", array(b.mask)},
                                        {"robot_points", array(b.robot_points)}};
  // Each sample's scene cloud, turned as the trainer turns it for its scene tokens.
  const TrainingData::Impl& d = trainer.data().impl();
  FloatArray& scene = out["scene_points"];
  const int ns = d.s.model.scene_points;
  scene.shape = {b.q.size(0), ns, 3};
  const torch::Tensor scene_of = b.scene_of.to(torch::kCPU);
  for (int64_t i = 0; i < b.q.size(0); ++i) {
    const int k = static_cast<int>(scene_of[i].item<int64_t>());
    std::vector<float> p =
        d.data.scenes[static_cast<size_t>(b.scenes[static_cast<size_t>(k)])].points;
    if (b.scene_yaw[static_cast<size_t>(k)] != 0.0)
      rotateAboutZ(p.data(), ns, b.scene_yaw[static_cast<size_t>(k)]);
    scene.values.insert(scene.values.end(), p.begin(), p.end());
  }
  return out;
}

void writeUntrainedModel(const ModelConfig& config_in, const RobotModel& robot,
                         const std::string& path, uint64_t seed, double step_std) {
  ModelConfig config = config_in;
  config.dof = robot.dof();
  config.validate();
  torch::manual_seed(seed);
  FlowNet net(config);
  Normalization n;
  n.q_mean = Eigen::VectorXd::Zero(config.dof);
  n.q_std = Eigen::VectorXd::Ones(config.dof);
  n.dq_mean = Eigen::VectorXd::Zero(config.dof);
  n.dq_std = Eigen::VectorXd::Constant(config.dof, step_std);
  n.max_step_rad = kDefaultMaxStepRad;
  nlohmann::json meta;
  meta["format"] = "fmp-flow-policy-1";
  meta["name"] = "untrained";
  meta["config"] = config.toJson();
  meta["normalization"] = n.toJson();
  meta["dataset_hash"] = "none";
  meta["robot"] = {{"name", robot.name()},
                   {"urdf", robot.source()},
                   {"dof", robot.dof()},
                   {"joints", robot.chainJointNames()}};
  meta["stats"] = {{"parameters", parameterCount(*net)}, {"steps", 0}};
  meta["code_version"] = codeVersion();
  saveModelFile(path, net, meta);
}

int64_t countParameters(const ModelConfig& config) {
  FlowNet net(config);
  return parameterCount(*net);
}

}  // namespace fmp::policy
