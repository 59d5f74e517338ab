// `fmp train` and `fmp plan`: the Flow Motion Policy from the command line.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/core/kinematics.h"
#include "fmp/db/database.h"
#include "fmp/evaluator/cloud_plan.h"
#include "fmp/evaluator/evaluate.h"
#include "fmp/evaluator/suite.h"
#include "fmp/generator/scene_store.h"
#include "fmp/policy/policy.h"
#include "fmp/policy/train.h"
#include "parse.h"
#include "stored_robot.h"

namespace fmp::cli {

namespace {

void addTrain(CLI::App& app, Action& action) {
  auto s = std::make_shared<policy::TrainSettings>();
  auto urdf = std::make_shared<std::string>();
  auto model_file = std::make_shared<std::string>();
  auto no_resume = std::make_shared<bool>(false);
  auto small = std::make_shared<bool>(false);
  auto probe_suite = std::make_shared<std::string>();
  auto probe_planners = std::make_shared<std::string>("fmp-1,fmp-100");
  CLI::App* cmd = app.add_subcommand(
      "train",
      "Train the Flow Motion Policy on a dataset's expert trajectories (flow matching; resumable)");
  cmd->add_option("--db", s->db_path,
                  "Dataset database (fmp generate + fmp expert [+ fmp db merge])")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", s->out_path, "Model file to write; the checkpoint is <out>.ckpt")
      ->required();
  cmd->add_option("--steps", s->steps, "Optimisation steps")->capture_default_str();
  cmd->add_option("--batch", s->batch, "Samples per step")->capture_default_str();
  cmd->add_option("--scenes-per-batch", s->scenes_per_batch,
                  "Scenes a batch draws from (each encoded once)")
      ->capture_default_str();
  cmd->add_option("--lr", s->lr, "Peak learning rate (AdamW; linear warm-up, cosine decay)")
      ->capture_default_str();
  cmd->add_option("--weight-decay", s->weight_decay, "AdamW weight decay")->capture_default_str();
  cmd->add_option("--warmup", s->warmup_fraction, "Warm-up share of the steps")
      ->capture_default_str();
  cmd->add_option("--grad-clip", s->grad_clip, "Gradient norm clip (0 = off)")
      ->capture_default_str();
  cmd->add_option(
         "--augment", s->augment,
         "none | yaw: turn each batch scene about the base z axis and the base joint with it "
         "(exact; "
         "refused for robots whose first joint is not a yaw about the base z axis spanning 2 pi)")
      ->check(CLI::IsMember({"none", "yaw"}))
      ->capture_default_str();
  cmd->add_option("--ema", s->ema,
                  "EMA decay of the weights, e.g. 0.999 (0 = off; the file gets EMA weights)")
      ->capture_default_str();
  cmd->add_option("--eval-every", s->eval_every,
                  "Steps between validation passes (0 = once per epoch)")
      ->capture_default_str();
  cmd->add_option("--checkpoint-every", s->checkpoint_every, "Steps between checkpoints")
      ->capture_default_str();
  cmd->add_option("--val-fraction", s->val_fraction,
                  "Share of scenes held out when the db has no val split")
      ->capture_default_str();
  cmd->add_option("--max-trajectories", s->max_trajectories,
                  "Use at most N training trajectories (0 = all)")
      ->capture_default_str();
  cmd->add_option("--seed", s->seed, "Seed (initialisation, batches, noise)")
      ->capture_default_str();
  cmd->add_option("--threads", s->threads, "Matrix-product threads (0 = all cores)")
      ->capture_default_str();
  cmd->add_option("--device", s->device, "cpu or cuda")->capture_default_str();
  cmd->add_option("--name", s->name, "Model name in the models table (default: file stem)");
  cmd->add_option("--chunk", s->model.chunk, "H: increments per policy call")
      ->capture_default_str();
  cmd->add_option("--head", s->model.head,
                  "What the head learns: flow (flow matching, FMP), diffusion (DDPM "
                  "epsilon-prediction, DMP), gmm "
                  "(a K-component Gaussian mixture over the chunk) or regression (one "
                  "deterministic chunk, L2)")
      ->capture_default_str()
      ->check(CLI::IsMember(policy::headNames()));
  cmd->add_option("--head-arch", s->model.head_arch,
                  "The flow/diffusion head's network: mlp, unet (1-D temporal U-Net, FiLM), "
                  "transformer (decoder "
                  "cross-attending to the encoder tokens) or dit (adaLN-Zero blocks); gmm and "
                  "regression use mlp")
      ->capture_default_str()
      ->check(CLI::IsMember(policy::headArchNames()));
  cmd->add_option("--gmm-components", s->model.gmm_components, "gmm head: mixture components K")
      ->capture_default_str();
  cmd->add_option("--diffusion-steps", s->model.diffusion_steps,
                  "diffusion head: DDPM steps of the schedule")
      ->capture_default_str();
  cmd->add_option("--model-config", *model_file,
                  "Model config JSON (keys of ModelConfig: d_model, layers, chunk, ...)");
  cmd->add_flag("--small", *small,
                "A small model (d=64, 2 layers, ~0.5 M parameters) for quick runs and tests");
  cmd->add_flag("--no-resume", *no_resume, "Ignore an existing checkpoint and start over");
  cmd->add_option("--stop-after", s->stop_after,
                  "Stop (checkpointed) after N steps in this run (0 = run to the end)");
  cmd->add_option("--log-every", s->log_every, "Steps between progress lines")
      ->capture_default_str();
  cmd->add_option("--probe-suite", *probe_suite,
                  "Held-out suite (fmp suite make) to measure success on during training; the "
                  "rates go into the curve")
      ->check(CLI::ExistingFile);
  cmd->add_option("--probe-every", s->probe_every,
                  "Steps between probes (0 with --probe-suite: at the end only)")
      ->capture_default_str();
  cmd->add_option("--probe-planners", *probe_planners, "fmp planners of the probe, comma-separated")
      ->capture_default_str();
  cmd->add_option("--urdf", *urdf,
                  "Robot URDF (default: the robot the dataset's problems were made for, as "
                  "stored with them)");
  cmd->callback([&action, s, urdf, model_file, no_resume, small, probe_suite, probe_planners] {
    action = [s, urdf, model_file, no_resume, small, probe_suite, probe_planners] {
      if (*small) {
        s->model.d_model = 64;
        s->model.layers = 2;
        s->model.ff = 128;
        s->model.head_hidden = 256;
        s->model.robot_tokens = 8;
        s->model.scene_tokens = 16;
        s->model.scene_points = 1024;
        s->model.scene_sa1_centers = 128;
      }
      if (!model_file->empty()) {
        nlohmann::json merged = s->model.toJson();
        merged.update(readJsonFile(*model_file, "the model config"));
        s->model = policy::ModelConfig::fromJson(merged, *model_file);
      }
      s->resume = !*no_resume;
      const RobotModel robot = robotFor(*urdf, s->db_path);
      if (!probe_suite->empty()) {
        if (s->probe_every <= 0) s->probe_every = s->steps;
        std::vector<evaluator::PlannerSpec> specs;
        for (const std::string& name : splitList(*probe_planners)) {
          specs.push_back(evaluator::parsePlannerSpec(name));
          if (!specs.back().isPolicy())
            throw Error("--probe-planners: '" + name +
                        "' is not an fmp planner (fmp-1, fmp-100, ...)");
        }
        if (specs.empty()) throw Error("--probe-planners: no planner given");
        specs = evaluator::expandSweep(specs, {});  // no sweep: each label once
        {
          // Now, not at the first probe an hour in: the suite must open and be intact.
          db::Database suite_db = db::Database::open(*probe_suite, db::OpenMode::ReadOnly);
          evaluator::verifySuite(suite_db, evaluator::findSuite(suite_db, ""));
        }
        // Captures values, not `s`: the function is stored in *s (a shared_ptr cycle would leak).
        const std::string results_path = s->out_path + ".probe.db";
        const int threads = s->threads;
        s->probe = [results_path, threads, probe_suite, specs, &robot](const std::string& file,
                                                                       int) {
          // A fresh results file per probe, in this process (threads: no fork under a training
          // process).
          evaluator::EvalSettings e;
          e.suite_path = *probe_suite;
          e.results_path = results_path;
          auto clear = [&] {
            for (const char* ext : {"", "-wal", "-shm"})
              std::filesystem::remove(e.results_path + ext);
          };
          clear();
          e.planners = specs;
          e.planner.model_path = file;
          e.workers = 1;
          e.isolation = WorkerIsolation::Threads;
          e.torch_threads = threads;
          e.store_paths = false;
          e.note = "fmp train --probe-suite";
          const evaluator::EvalReport r = evaluator::runEvaluation(e, robot);
          clear();
          nlohmann::json out = {{"suite", *probe_suite}, {"tasks", r.suite_tasks}};
          for (const evaluator::PlannerRunReport& pr : r.runs) {
            const auto it = pr.by_status.find("success");
            out[pr.label] = r.suite_tasks > 0 ? (it == pr.by_status.end() ? 0 : it->second) /
                                                    static_cast<double>(r.suite_tasks)
                                              : 0.0;
          }
          return out;
        };
      }
      const policy::TrainResult r = policy::trainPolicy(*s, robot);
      std::cout << s->out_path << (r.finished ? ": trained " : ": stopped at step ") << r.steps_done
                << " steps, " << r.parameters << " parameters, "
                << static_cast<int>(r.samples_per_s) << " samples/s ("
                << static_cast<int>(100 * r.data_share) << " % in batch assembly), train loss "
                << r.last_train_loss << ", validation loss " << r.last_val_loss;
      if (r.finished) std::cout << " (models.id " << r.model_id << " in " << s->db_path << ")";
      std::cout << "\n";
      return 0;
    };
  });
}

struct PlanOptions {
  std::string model, db, cloud, start, goal, out, urdf, device{"cpu"};
  int64_t problem{0};
  evaluator::CloudPlanSettings cloud_plan;  ///< its `sample` serves the --db mode too
  int threads{1};
};

/// --db/--problem: the N candidates for a stored problem, summarised, optionally as JSON.
int planStoredProblem(const PlanOptions& o) {
  const policy::SampleSettings& sample = o.cloud_plan.sample;
  const RobotModel robot = robotFor(o.urdf, o.db);
  db::Database db = db::Database::open(o.db, db::OpenMode::ReadOnly);
  const generator::Problem problem = generator::loadProblem(db, o.problem);
  const generator::Scene scene = generator::loadScene(db, problem.scene_id);
  const auto policy = policy::FlowPolicy::load(resolveModel(o.model), robot, o.device);
  const policy::PolicyQuery query{problem.start, problem.goal, scene.points};
  const policy::Candidates c = policy->sample(query, sample);
  // Summary: how close each candidate's closest waypoint gets to the goal pose.
  KinematicsData kd(robot);
  std::vector<double> best_dist;
  nlohmann::json paths = nlohmann::json::array();
  for (const JointPath& p : c.paths) {
    double best = 1e9;
    nlohmann::json jp = nlohmann::json::array();
    for (const Eigen::VectorXd& q : p) {
      forwardKinematicsUnchecked(robot, kd, q);
      best = std::min(
          best,
          (endEffectorPose(robot, kd).translation() - problem.goal_pose.translation()).norm());
      jp.push_back(std::vector<double>(q.data(), q.data() + q.size()));
    }
    best_dist.push_back(best);
    paths.push_back(jp);
  }
  std::vector<double> sorted = best_dist;
  std::sort(sorted.begin(), sorted.end());
  const int within = static_cast<int>(
      std::count_if(sorted.begin(), sorted.end(), [](double d) { return d <= 0.05; }));
  std::cout << "problem " << o.problem << " (" << problem.family << "): " << c.paths.size()
            << " candidates of " << (c.paths.empty() ? 0 : c.paths.front().size())
            << " waypoints in " << c.times.total_s * 1e3 << " ms (scene "
            << c.times.scene_encode_s * 1e3 << " ms, rollout " << c.times.rollout_s * 1e3
            << " ms: robot clouds " << c.times.robot_cloud_s * 1e3 << " ms, encoder "
            << c.times.encode_s * 1e3 << " ms, head " << c.times.head_s * 1e3 << " ms)\n"
            << "  end effector within 5 cm of the goal at some waypoint: " << within << "/"
            << c.paths.size() << "; closest approach median " << sorted[sorted.size() / 2]
            << " m, best " << sorted.front() << " m\n";
  if (!o.out.empty()) {
    const nlohmann::json j = {{"problem_id", o.problem},
                              {"model", o.model},
                              {"model_hash", policy->metadata().value("file_hash", "")},
                              {"candidates", sample.candidates},
                              {"flow_steps", sample.flow_steps},
                              {"noise_scale", sample.noise_scale},
                              {"seed", sample.seed},
                              {"rollout", c.paths.front().size() - 1},
                              {"times_s",
                               {{"scene_encode", c.times.scene_encode_s},
                                {"rollout", c.times.rollout_s},
                                {"total", c.times.total_s}}},
                              {"closest_goal_distance_m", best_dist},
                              {"paths", paths}};
    std::ofstream out(o.out);
    if (!out) throw Error(o.out + ": cannot write");
    out << j.dump() << "\n";
    std::cout << "  wrote " << o.out << "\n";
  }
  return 0;
}

/// --cloud: the robot's points removed, N candidates, best-of-N, the chosen path to --out.
int planOnSensorCloud(const PlanOptions& o) {
  const RobotModel robot = RobotModel::fromUrdfFile(o.urdf.empty() ? FMP_DEFAULT_URDF : o.urdf);
  const size_t dof = static_cast<size_t>(robot.dof());
  const std::vector<double> start = parseNumbers("--start", o.start, dof);
  const std::vector<double> goal = parseNumbers("--goal", o.goal, dof);
  const std::vector<Eigen::Vector3f> cloud = evaluator::readPointCloud(o.cloud);
  const auto policy = policy::FlowPolicy::load(resolveModel(o.model), robot, o.device);
  const evaluator::CloudPlanResult r = evaluator::planOnCloud(
      *policy, robot, cloud, Eigen::Map<const Eigen::VectorXd>(start.data(), robot.dof()),
      Eigen::Map<const Eigen::VectorXd>(goal.data(), robot.dof()), o.cloud_plan);
  const evaluator::CloudPlanTimes& t = r.times;
  std::cout << o.cloud << ": " << r.points_in << " points, " << r.points_removed
            << " on the robot (margin " << o.cloud_plan.margin_m << " m)"
            << (r.points_invalid ? ", " + std::to_string(r.points_invalid) + " not finite" : "")
            << ", " << r.points_kept << " kept as " << r.obstacles << " boxes (" << r.voxels
            << " voxels of " << o.cloud_plan.voxel_m << " m)\n"
            << "  candidate " << r.chosen << " of " << r.candidates << " chosen, "
            << (r.satisfied ? "satisfied (goal completion: " + r.goal_completion + ")"
                            : "NOT satisfied (no candidate reaches the goal collision-free)")
            << ", " << r.path.size() << " waypoints at " << r.step_rad << " rad\n"
            << "  times: filter " << t.filter_s * 1e3 << " ms, obstacles " << t.obstacles_s * 1e3
            << " ms, sample " << t.sample_s * 1e3 << " ms, select " << t.select_s * 1e3
            << " ms, complete " << t.complete_s * 1e3 << " ms, total " << t.total_s * 1e3
            << " ms\n";
  if (!o.out.empty()) {
    evaluator::writeCloudPlan(o.out, robot, r, o.cloud_plan,
                              policy->metadata().value("file_hash", ""));
    std::cout << "  wrote " << o.out << "\n";
  }
  return 0;
}

void addPlan(CLI::App& app, Action& action) {
  auto o = std::make_shared<PlanOptions>();
  policy::SampleSettings& sample = o->cloud_plan.sample;
  CLI::App* cmd = app.add_subcommand(
      "plan",
      "Plan with a trained Flow Motion Policy: N candidates for a stored problem (--db, "
      "--problem), or the chosen path on a sensor's point cloud (--cloud, --start, --goal)");
  cmd->add_option(
         "--model", o->model,
         "Model file from fmp train, or a shipped model's name (models/: ur5e-fmp, panda-fmp)")
      ->required();
  CLI::Option* db = cmd->add_option("--db", o->db, "Database holding the problem and its scene")
                        ->check(CLI::ExistingFile);
  CLI::Option* problem = cmd->add_option("--problem", o->problem, "problems.id (with --db)");
  CLI::Option* cloud =
      cmd->add_option("--cloud", o->cloud,
                      "Point cloud in the robot base frame (m): .npy float32/float64 [P, 3] or "
                      ".ply (ascii or binary_little_endian vertex x, y, z)")
          ->check(CLI::ExistingFile);
  CLI::Option* start = cmd->add_option("--start", o->start,
                                       "With --cloud: start joint values, comma-separated (rad)");
  CLI::Option* goal =
      cmd->add_option("--goal", o->goal, "With --cloud: goal joint values, comma-separated (rad)");
  db->needs(problem);
  problem->needs(db);
  cloud->needs(start)->needs(goal);
  start->needs(cloud);
  goal->needs(cloud);
  db->excludes(cloud);
  cmd->add_option("--margin", o->cloud_plan.margin_m,
                  "With --cloud: points within this of the robot's sphere model at the start are "
                  "the robot's own and removed (m)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--voxel", o->cloud_plan.voxel_m,
                  "With --cloud: obstacle voxel edge (m); occupied voxels become boxes")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--n", sample.candidates, "N candidates (one batched tensor)")
      ->capture_default_str();
  cmd->add_option("--steps", sample.flow_steps, "flow head: Euler flow steps from tau = 1 to 0")
      ->capture_default_str();
  cmd->add_option("--denoise-steps", sample.denoise_steps,
                  "diffusion head: denoising steps (0 = the model's DDPM steps; fewer sample DDIM)")
      ->capture_default_str();
  cmd->add_option("--rollout", sample.rollout_steps,
                  "T waypoints after the start (0 = the model's)")
      ->capture_default_str();
  cmd->add_option("--seed", sample.seed, "Noise seed")->capture_default_str();
  cmd->add_option("--noise-scale", sample.noise_scale,
                  "Standard deviation of the initial noise (temperature; 1 = the trained prior)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", o->out,
                  "--db: the candidate paths as JSON; --cloud: the chosen path as F.json (path, "
                  "counts, settings, model hash, times) or F.csv (joint names, one row per "
                  "waypoint at the dataset step)");
  cmd->add_option("--threads", o->threads,
                  "Matrix-product threads (0 = all cores; 1 measured fastest for sampling here)")
      ->capture_default_str();
  cmd->add_option("--device", o->device, "cpu or cuda")->capture_default_str();
  cmd->add_option("--urdf", o->urdf,
                  "Robot URDF (default: with --db, the robot stored with the problem; with "
                  "--cloud, fmp's UR5e)");
  cmd->callback([&action, o, db, cloud] {
    if (db->count() == 0 && cloud->count() == 0)
      throw CLI::RequiredError(
          "fmp plan needs --db with --problem, or --cloud with --start and --goal");
    action = [o] {
      policy::setTorchThreads(o->threads);
      return o->cloud.empty() ? planStoredProblem(*o) : planOnSensorCloud(*o);
    };
  });
}

}  // namespace

void addModelInfo(CLI::App& app, Action& action) {
  auto model = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* group = app.add_subcommand("model", "Inspect trained policies");
  group->require_subcommand(1);
  CLI::App* cmd = group->add_subcommand(
      "info", "What a model file says about itself: data, training, curve, probes");
  cmd->add_option("model", *model,
                  "Model file, or a shipped model's name (models/: ur5e-fmp, panda-fmp)")
      ->required();
  cmd->add_flag("--json", *json, "The whole metadata as JSON");
  cmd->callback([&action, model, json] {
    action = [model, json] {
      const std::string path = resolveModel(*model);
      const nlohmann::json m = policy::readModelMetadata(path);
      if (*json) {
        std::cout << m.dump(2) << "\n";
        return 0;
      }
      const nlohmann::json& st = m.value("stats", nlohmann::json::object());
      const nlohmann::json& d = m.value("dataset", nlohmann::json::object());
      const nlohmann::json& ts = m.value("train_settings", nlohmann::json::object());
      std::cout << path << ": '" << m.value("name", "?") << "', " << st.value("parameters", 0)
                << " parameters, " << st.value("steps", 0) << " steps (" << st.value("weights", "?")
                << " weights), file " << m.value("file_hash", "?") << "\n"
                << "  head " << m.value("config", nlohmann::json::object()).value("head", "flow")
                << ", network "
                << m.value("config", nlohmann::json::object()).value("head_arch", "mlp") << "\n"
                << "  robot " << m.value("robot", nlohmann::json::object()).value("name", "?")
                << ", code " << m.value("code_version", "?") << ", made "
                << m.value("created_at", "?") << "\n"
                << "  data: " << d.value("train_trajectories", 0) << " train / "
                << d.value("val_trajectories", 0) << " val trajectories, " << d.value("scenes", 0)
                << " scenes, dataset " << m.value("dataset_hash", "?") << " (" << d.value("db", "?")
                << ")\n"
                << "  training: batch " << ts.value("batch", 0) << ", lr " << ts.value("lr", 0.0)
                << ", ema " << ts.value("ema", 0.0) << ", augment " << ts.value("augment", "none")
                << ", " << static_cast<int>(st.value("samples_per_s", 0.0)) << " samples/s, wall "
                << static_cast<int>(st.value("wall_s", 0.0)) << " s\n";
      for (const nlohmann::json& c : st.value("curve", nlohmann::json::array())) {
        std::cout << "  step " << c.value("step", 0) << ": train " << c.value("train_loss", 0.0)
                  << ", val " << c.value("val_loss", 0.0);
        if (c.contains("probe")) std::cout << ", probe " << c["probe"].dump();
        if (c.contains("probe_raw")) std::cout << ", raw " << c["probe_raw"].dump();
        std::cout << "\n";
      }
      return 0;
    };
  });
}

void addPolicyCommands(CLI::App& app, Action& action) {
  addTrain(app, action);
  addPlan(app, action);
  addModelInfo(app, action);
}

}  // namespace fmp::cli
