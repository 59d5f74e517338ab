// Policy tests: each can fail — a flow that collapses one mode, a wrong attention gradient, a
// model that does not fit its data, a reload or resume that changes numbers.
#include "fmp/policy/policy.h"

#include <ATen/CPUGeneratorImpl.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include "data.h"
#include "db/fixtures.h"
#include "fmp/core/hash.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/sphere_checker.h"
#include "fmp/db/database.h"
#include "fmp/evaluator/guidance.h"
#include "fmp/expert/batch.h"
#include "fmp/generator/generate.h"
#include "fmp/generator/scene_store.h"
#include "fmp/policy/train.h"
#include "model.h"
#include "point_sets.h"

namespace fmp::policy {
namespace {

using db::test::errorMessage;
using db::test::hasSubstr;
using db::test::TempDir;

using fmp::test::ur5e;

// ---------------------------------------------------------------- flow matching on a toy
TEST(FlowMatching, ToyBimodalDistributionKeepsBothModes) {
  torch::manual_seed(0);
  torch::set_num_threads(1);
  // v(x, tau): a small MLP on (x, sin/cos features of tau).
  torch::nn::Sequential net(torch::nn::Linear(2 + 8, 128), torch::nn::SiLU(),
                            torch::nn::Linear(128, 128), torch::nn::SiLU(),
                            torch::nn::Linear(128, 2));
  auto features = [](const torch::Tensor& tau, int64_t n) {
    const torch::Tensor f = torch::arange(1, 5, torch::kFloat32) * 3.0;
    const torch::Tensor a = tau.view({-1, 1}) * f.view({1, -1});
    return torch::cat({torch::sin(a), torch::cos(a)}, -1).expand({n, 8});
  };
  auto velocity = [&](const torch::Tensor& x, const torch::Tensor& tau) {
    return net->forward(torch::cat({x, features(tau, x.size(0))}, -1));
  };
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(2e-3));
  auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
  auto data = [&](int64_t n) {  // modes at (-2, 0) and (2, 0), sigma 0.2
    const torch::Tensor side = torch::randint(0, 2, {n, 1}, gen).to(torch::kFloat32) * 4.0 - 2.0;
    return torch::cat({side, torch::zeros({n, 1})}, -1) + 0.2 * torch::randn({n, 2}, gen);
  };
  for (int step = 0; step < 1500; ++step) {
    const torch::Tensor x0 = data(256), eps = torch::randn({256, 2}, gen),
                        tau = torch::rand({256}, gen);
    const torch::Tensor loss = flowMatchingLoss(velocity(flowInterpolate(x0, eps, tau), tau), x0,
                                                eps, torch::ones({256, 2}));
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  torch::NoGradGuard guard;
  const torch::Tensor x = eulerSample(velocity, torch::randn({2000, 2}, gen), 50);
  const torch::Tensor xs = x.select(1, 0);
  const double left = (xs < 0).to(torch::kFloat64).mean().item<double>();
  const double near_mode = (((xs.abs() - 2.0).abs() < 0.6) & (x.select(1, 1).abs() < 0.6))
                               .to(torch::kFloat64)
                               .mean()
                               .item<double>();
  const double in_gap = (xs.abs() < 1.0).to(torch::kFloat64).mean().item<double>();
  EXPECT_GT(left, 0.35);
  EXPECT_LT(left, 0.65);
  EXPECT_GT(near_mode, 0.85);
  EXPECT_LT(in_gap, 0.05);  // a Gaussian fit (one mode at the mean) would put ~40 % here
}

TEST(FlowMatching, LossIgnoresMaskedEntries) {
  const torch::Tensor x0 = torch::zeros({1, 4}), eps = torch::ones({1, 4});
  torch::Tensor v = torch::ones({1, 4});
  v[0][3] = 100.0;  // wrong only where masked
  const torch::Tensor mask = torch::tensor({{1.0f, 1.0f, 1.0f, 0.0f}});
  EXPECT_FLOAT_EQ(flowMatchingLoss(v, x0, eps, mask).item<float>(), 0.0f);
  EXPECT_FLOAT_EQ(flowMatchingLoss(v, x0, eps, torch::ones({1, 4})).item<float>(),
                  99.0f * 99.0f / 4.0f);
  // x^tau at tau = 0.25: 0.75 x0 + 0.25 eps.
  EXPECT_FLOAT_EQ(flowInterpolate(x0, eps, torch::tensor({0.25f}))[0][0].item<float>(), 0.25f);
}

TEST(FlowNet, AttentionMatchesMatmulReferenceForwardAndBackward) {
  torch::manual_seed(3);
  const auto opts = torch::TensorOptions().requires_grad(true);
  // 5 queries over 5 keys (the encoder's self-attention) and over 7 (the transformer head's
  // chunk tokens cross-attending to the encoder's tokens).
  for (const int64_t lk : {5, 7}) {
    const torch::Tensor q = torch::randn({6, 5, 8}, opts), k = torch::randn({6, lk, 8}, opts),
                        v = torch::randn({6, lk, 8}, opts);
    const torch::Tensor w = torch::randn({6, 5, 8});
    const torch::Tensor ours = attention(q, k, v);
    (ours * w).sum().backward();
    const torch::Tensor gq = q.grad().clone(), gk = k.grad().clone(), gv = v.grad().clone();
    q.grad().zero_();
    k.grad().zero_();
    v.grad().zero_();
    const torch::Tensor ref =
        torch::matmul(torch::softmax(torch::matmul(q, k.transpose(1, 2)) / std::sqrt(8.0), -1), v);
    (ref * w).sum().backward();
    EXPECT_TRUE(torch::allclose(ours, ref, 1e-5, 1e-5)) << "lk " << lk;
    EXPECT_TRUE(torch::allclose(gq, q.grad(), 1e-4, 1e-5)) << "lk " << lk;
    EXPECT_TRUE(torch::allclose(gk, k.grad(), 1e-4, 1e-5)) << "lk " << lk;
    EXPECT_TRUE(torch::allclose(gv, v.grad(), 1e-4, 1e-5)) << "lk " << lk;
    torch::NoGradGuard guard;
    EXPECT_TRUE(torch::allclose(attention(q, k, v), ref, 1e-5, 1e-5))
        << "lk " << lk;  // the inference path
  }
}

// ---------------------------------------------------------------- point sets
TEST(PointSets, FarthestPointSamplingAndBallQueryOnALine) {
  std::vector<float> pts;
  for (int i = 0; i < 10; ++i) pts.insert(pts.end(), {static_cast<float>(i), 0.0f, 0.0f});
  const std::vector<int64_t> fps = farthestPointSample(pts.data(), 10, 3);
  ASSERT_EQ(fps.size(), 3u);
  EXPECT_EQ(fps[0], 0);
  EXPECT_EQ(fps[1], 9);
  EXPECT_TRUE(fps[2] == 4 || fps[2] == 5);
  const float centre[3] = {5.0f, 0.0f, 0.0f};
  const std::vector<int64_t> ball = ballQuery(pts.data(), 10, centre, 1, 1.5f, 4);
  EXPECT_EQ(ball, (std::vector<int64_t>{4, 5, 6, 4}));  // 3 in range, padded with the first
  const float far[3] = {50.0f, 0.0f, 0.0f};
  EXPECT_EQ(ballQuery(pts.data(), 10, far, 1, 1.0f, 2), (std::vector<int64_t>{9, 9}));  // nearest
  std::vector<Eigen::Vector3f> cloud{{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(resamplePoints(cloud, 3), (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(hasSubstr(errorMessage([] { resamplePoints({}, 3); }), "no point cloud"));
}

TEST(PointSets, RobotCloudMovesWithTheLinksAndKeepsItsGrouping) {
  ModelConfig c;
  const RobotCloud cloud(ur5e(), c);
  ASSERT_EQ(cloud.size(), c.robot_points);
  EXPECT_EQ(static_cast<int>(cloud.grouping().sa1_centres.size()), c.robot_sa1_centers);
  EXPECT_EQ(static_cast<int>(cloud.grouping().sa2_centres.size()), c.robot_tokens);
  for (int64_t i : cloud.grouping().sa1_groups) ASSERT_TRUE(i >= 0 && i < c.robot_points);
  std::vector<float> a(static_cast<size_t>(c.robot_points) * 3), b(a.size());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  cloud.pointsAt(q, a.data());
  q[0] = 1.0;  // shoulder pan: every point above the base turns by 1 rad about z, radius kept
  cloud.pointsAt(q, b.data());
  int moved = 0;
  for (int i = 0; i < c.robot_points; ++i) {
    const Eigen::Vector3f pa(a[3 * i], a[3 * i + 1], a[3 * i + 2]),
        pb(b[3 * i], b[3 * i + 1], b[3 * i + 2]);
    EXPECT_NEAR(pa.head<2>().norm(), pb.head<2>().norm(), 1e-5);
    EXPECT_NEAR(pa.z(), pb.z(), 1e-5);
    if ((pa - pb).norm() > 1e-3) ++moved;
  }
  EXPECT_GT(moved, c.robot_points / 2);
  // The tool's points are where FK puts the tool: within 0.25 m of tool0.
  KinematicsData kd(ur5e());
  forwardKinematics(ur5e(), kd, q);
  const Eigen::Vector3d tool = endEffectorPose(ur5e(), kd).translation();
  double nearest = 1e9;
  for (int i = 0; i < c.robot_points; ++i)
    nearest =
        std::min(nearest, (Eigen::Vector3d(b[3 * i], b[3 * i + 1], b[3 * i + 2]) - tool).norm());
  EXPECT_LT(nearest, 0.05);
}

// ---------------------------------------------------------------- dataset + training
ModelConfig tinyConfig() {
  ModelConfig c;
  c.d_model = 64;
  c.heads = 4;
  c.layers = 2;
  c.ff = 128;
  c.head_hidden = 256;
  c.scene_points = 256;
  c.scene_sa1_centers = 64;
  c.scene_tokens = 8;
  return c;
}

/// A small dataset: mini_table scenes with verified expert trajectories (built once).
class PolicyData : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    db_ = dir_->file("data.db");
    generator::GenerateSettings g;
    g.spec_path = std::string(FMP_TEST_DATA_DIR) + "/specs/mini_table.json";
    g.scenes = 3;
    g.problems_per_scene = 3;
    g.seed = 5;
    g.scene.points = 512;
    g.out = db_;
    generator::generateShard(g, ur5e());
    expert::BatchSettings b;
    b.db_path = db_;
    b.expert.optimizer.max_cpu_s = 60;
    b.expert.problem_timeout_s = 120;
    expert::runExpertBatch(b, ur5e());
  }
  static void TearDownTestSuite() { delete dir_; }

  TrainSettings settings(const std::string& out) const {
    TrainSettings s;
    s.db_path = db_;
    s.out_path = dir_->file(out);
    s.model = tinyConfig();
    s.batch = 32;
    s.scenes_per_batch = 2;
    s.log_every = 1000;
    s.threads = 1;
    s.val_samples = 64;
    return s;
  }

  static TempDir* dir_;
  static std::string db_;
};
TempDir* PolicyData::dir_ = nullptr;
std::string PolicyData::db_;

TEST_F(PolicyData, DatasetSplitsBySceneAndPadsChunksWithAMask) {
  TrainSettings s = settings("unused.pt");
  s.val_fraction = 0.34;
  const Dataset d = loadDataset(s, tinyConfig());
  ASSERT_FALSE(d.train.empty());
  ASSERT_FALSE(d.val.empty());
  std::set<int> train_scenes, val_scenes;
  for (const Trajectory& t : d.train) train_scenes.insert(t.scene);
  for (const Trajectory& t : d.val) val_scenes.insert(t.scene);
  for (int sc : val_scenes)
    EXPECT_EQ(train_scenes.count(sc), 0u) << "scene " << sc << " in both splits";
  // The longest trajectory's steps (the expert's K follows each seed's length, at most 128).
  Eigen::Index longest = 0;
  for (const auto* split : {&d.train, &d.val}) {
    for (const Trajectory& t : *split) longest = std::max(longest, t.q.rows() - 1);
  }
  EXPECT_EQ(d.max_steps, static_cast<int>(longest));
  EXPECT_LE(d.max_steps, 127);
  EXPECT_EQ(d.scenes.front().points.size(), static_cast<size_t>(3 * tinyConfig().scene_points));
  // The chunk at the second-to-last waypoint has one real increment, the rest is padding.
  const Trajectory& t = d.train.front();
  std::vector<float> x0(16 * 6), mask(16);
  targetChunk(t, static_cast<int>(t.q.rows()) - 2, 16, x0.data(), mask.data());
  EXPECT_EQ(mask[0], 1.0f);
  for (int h = 1; h < 16; ++h) EXPECT_EQ(mask[static_cast<size_t>(h)], 0.0f);
  EXPECT_NEAR(x0[0], t.q(t.q.rows() - 1, 0) - t.q(t.q.rows() - 2, 0), 1e-6);
  const Normalization n = computeNormalization(d.train);
  EXPECT_LE(n.max_step_rad, 0.12 + 1e-6);
  EXPECT_GT(n.dq_std.minCoeff(), 0.0);
}

TEST_F(PolicyData, OverfitsAHandfulOfTrajectoriesAndRollsOutToTheGoal) {
  TrainSettings s = settings("overfit.pt");
  s.max_trajectories = 2;
  s.val_fraction = 0.0;  // everything trains; validation reuses it
  s.steps = 600;
  s.lr = 1e-3;
  s.eval_every = 300;
  const TrainResult r = trainPolicy(s, ur5e());
  ASSERT_TRUE(r.finished);
  EXPECT_LT(r.last_train_loss, 0.35 * r.step_losses.front()) << "first " << r.step_losses.front();
  // Roll out from the start of a training trajectory: the rollout passes near its goal.
  const auto policy = FlowPolicy::load(s.out_path, ur5e());
  EXPECT_EQ(policy->rolloutSteps(), 64);
  db::Database db = db::Database::open(db_, db::OpenMode::ReadOnly);
  db::Statement st = db.prepare(
      "SELECT problem_id FROM trajectories WHERE planner = 'expert' AND status = 'success' ORDER "
      "BY id LIMIT 1");
  ASSERT_TRUE(st.step());
  const generator::Problem p = generator::loadProblem(db, st.columnInt64(0));
  const generator::Scene scene = generator::loadScene(db, p.scene_id);
  SampleSettings ss;
  ss.candidates = 8;
  const Candidates c = policy->sample({p.start, p.goal, scene.points}, ss);
  ASSERT_EQ(c.paths.size(), 8u);
  double best = 1e9;
  for (const JointPath& path : c.paths) {
    ASSERT_EQ(path.size(), 65u);
    EXPECT_EQ(path.front(), p.start);
    // Alg. 2's ReachedGoal looks at every waypoint: the trajectory ends at step 63 of T = 64,
    // and the 64th increment is padding the model never learned.
    for (const Eigen::VectorXd& q : path) best = std::min(best, (q - p.goal).norm());
  }
  const double straight = (p.start - p.goal).norm();
  RecordProperty("closest_goal_error_rad", std::to_string(best));
  std::cout << "overfit: loss " << r.step_losses.front() << " -> " << r.last_train_loss
            << ", closest approach to the goal " << best << " rad (start-goal " << straight
            << " rad)\n";
  EXPECT_LT(best, 0.2) << "start-goal distance "
                       << straight;  // stated tolerance: 0.2 rad (joint norm; 0.10 measured)
}

TEST_F(PolicyData, SaveLoadGivesIdenticalSamplesAndResumeContinuesTheSameCurve) {
  TrainSettings s = settings("resume.pt");
  s.steps = 12;
  s.eval_every = 6;
  s.checkpoint_every = 100;
  const TrainResult straight = trainPolicy(s, ur5e());
  ASSERT_EQ(straight.step_losses.size(), 12u);

  TrainSettings r = s;
  r.out_path = dir_->file("resumed.pt");
  r.stop_after = 5;
  const TrainResult first = trainPolicy(r, ur5e());
  EXPECT_FALSE(first.finished);
  EXPECT_EQ(first.steps_done, 5);
  r.stop_after = 0;
  const TrainResult second = trainPolicy(r, ur5e());
  ASSERT_TRUE(second.finished);
  std::vector<double> joined = first.step_losses;
  joined.insert(joined.end(), second.step_losses.begin(), second.step_losses.end());
  EXPECT_EQ(joined, straight.step_losses);  // exactly: batches and noise depend on (seed, step)
  ASSERT_EQ(second.curve.size(), straight.curve.size());
  for (size_t i = 0; i < straight.curve.size(); ++i)
    EXPECT_EQ(second.curve[i]["val_loss"], straight.curve[i]["val_loss"]);

  // Same file, same seed -> identical candidates; another seed -> different ones.
  db::Database db = db::Database::open(db_, db::OpenMode::ReadOnly);
  const generator::Problem p = generator::loadProblem(db, 1);
  const generator::Scene scene = generator::loadScene(db, p.scene_id);
  const PolicyQuery query{p.start, p.goal, scene.points};
  SampleSettings ss;
  ss.candidates = 3;
  const Candidates a = FlowPolicy::load(s.out_path, ur5e())->sample(query, ss);
  const Candidates b = FlowPolicy::load(r.out_path, ur5e())->sample(query, ss);
  ASSERT_EQ(a.paths.size(), b.paths.size());
  for (size_t i = 0; i < a.paths.size(); ++i) EXPECT_EQ(a.paths[i], b.paths[i]);
  ss.seed = 2;
  const Candidates other = FlowPolicy::load(s.out_path, ur5e())->sample(query, ss);
  EXPECT_NE(other.paths[0].back(), a.paths[0].back());
  EXPECT_NE(a.paths[0].back(), a.paths[1].back());  // independent noise per candidate
  // Noise scale 0: the flow starts at the prior's mean, so every candidate and every seed gives
  // the same path; a small scale stays near it.
  SampleSettings mean = ss;
  mean.noise_scale = 0.0;
  const Candidates m1 = FlowPolicy::load(s.out_path, ur5e())->sample(query, mean);
  mean.seed = 7;
  const Candidates m2 = FlowPolicy::load(s.out_path, ur5e())->sample(query, mean);
  // The same up to the last bits a batched product may round differently per row.
  auto furthest = [](const JointPath& p, const JointPath& q) {
    double d = 0;
    for (size_t t = 0; t < p.size(); ++t) d = std::max(d, (p[t] - q[t]).cwiseAbs().maxCoeff());
    return d;
  };
  ASSERT_EQ(m1.paths[0].size(), m2.paths[2].size());
  EXPECT_LT(furthest(m1.paths[0], m1.paths[1]), 1e-5);
  EXPECT_LT(furthest(m1.paths[0], m2.paths[2]), 1e-5);
  EXPECT_GT(furthest(a.paths[0], a.paths[1]), 1e-3);
  EXPECT_NE(m1.paths[0].back(), a.paths[0].back());

  // The models row: one per finished training, with the file's hash.
  db::Statement m =
      db.prepare("SELECT count(*), max(length(file_hash)) FROM models WHERE path = ?");
  m.bind(1, s.out_path);
  ASSERT_TRUE(m.step());
  EXPECT_EQ(m.columnInt64(0), 1);
  EXPECT_EQ(FlowPolicy::load(s.out_path, ur5e())->metadata().at("stats").at("steps"), 12);
}

TEST_F(PolicyData, ClearanceGuidanceMovesCandidatesOutOfAnObstacleAndZeroWeightIsPlainSampling) {
  TrainSettings s = settings("guide.pt");
  s.steps = 12;
  s.eval_every = 12;
  ASSERT_TRUE(trainPolicy(s, ur5e()).finished);
  const auto policy = FlowPolicy::load(s.out_path, ur5e());
  db::Database db = db::Database::open(db_, db::OpenMode::ReadOnly);
  const generator::Problem p = generator::loadProblem(db, 1);
  const generator::Scene scene = generator::loadScene(db, p.scene_id);
  const PolicyQuery query{p.start, p.goal, scene.points};
  SampleSettings ss;
  ss.candidates = 8;
  const Candidates plain = policy->sample(query, ss);
  // A box around the tool at the middle of candidate 0: that candidate runs through it.
  KinematicsData kin(ur5e());
  forwardKinematics(ur5e(), kin, plain.paths[0][plain.paths[0].size() / 2]);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = endEffectorPose(ur5e(), kin).translation();
  ScreenedChecker screen(ur5e());
  screen.setObstacles({{"block", Box{Eigen::Vector3d(0.12, 0.12, 0.12)}, pose}});
  auto total = [&](const Candidates& c) {
    std::vector<Eigen::VectorXd> rows;
    for (const JointPath& path : c.paths) rows.insert(rows.end(), path.begin() + 1, path.end());
    Eigen::MatrixXd q(static_cast<Eigen::Index>(rows.size()), 6);
    for (size_t i = 0; i < rows.size(); ++i)
      q.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
    return evaluator::clearanceCost(screen, q, 0.05, false, nullptr);
  };
  const double before = total(plain);
  ASSERT_GT(before, 0.0);
  int calls = 0;
  ss.guidance.steps = 3;
  ss.guidance.cost = [&](const Eigen::MatrixXd& q, Eigen::MatrixXd& grad) {
    ++calls;
    EXPECT_EQ(q.rows() % ss.candidates, 0);
    return evaluator::clearanceCost(screen, q, 0.05, false, &grad);
  };
  // λ = 0: the very same candidates, and the cost is never asked.
  ss.guidance.weight = 0;
  const Candidates zero = policy->sample(query, ss);
  for (size_t i = 0; i < plain.paths.size(); ++i) EXPECT_EQ(zero.paths[i], plain.paths[i]);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(zero.times.guidance_s, 0.0);
  for (bool waypoints : {true, false}) {
    SCOPED_TRACE(waypoints ? "waypoint space" : "increment space");
    ss.guidance.waypoint_space = waypoints;
    ss.guidance.weight = waypoints ? 0.05 : 0.002;
    calls = 0;
    const Candidates guided = policy->sample(query, ss);
    const int policy_calls =
        (policy->rolloutSteps() + policy->chunkSize() - 1) / policy->chunkSize();
    EXPECT_EQ(calls, 3 * policy_calls);
    EXPECT_GT(guided.times.guidance_s, 0.0);
    // Measured: 0.69 (waypoints, λ 0.05) and 0.29 (increments, λ 0.002) of the plain cost; a
    // step in an early increment moves every later waypoint, so that space moves them more.
    EXPECT_LT(total(guided), (waypoints ? 0.8 : 0.5) * before);
    for (const JointPath& path : guided.paths) EXPECT_EQ(path.front(), p.start);
  }
}

TEST_F(PolicyData, YawAugmentationIsDeterministicChangesTheBatchesAndProbesLandInTheCurve) {
  TrainSettings s = settings("yaw.pt");
  s.steps = 6;
  s.eval_every = 3;
  s.checkpoint_every = 100;
  const TrainResult plain = trainPolicy(s, ur5e());
  TrainSettings y = s;
  y.augment = "yaw";
  y.out_path = dir_->file("yaw-a.pt");
  std::vector<int> probed;
  y.probe_every = 3;
  y.probe = [&](const std::string& file, int step) {
    EXPECT_TRUE(std::filesystem::exists(file));
    EXPECT_EQ(FlowPolicy::load(file, ur5e())->metadata().at("stats").at("steps"), step);
    probed.push_back(step);
    return nlohmann::json{{"fmp-1", 0.25 * step}};
  };
  const TrainResult a = trainPolicy(y, ur5e());
  y.out_path = dir_->file("yaw-b.pt");
  y.probe = nullptr;
  const TrainResult b = trainPolicy(y, ur5e());
  EXPECT_EQ(a.step_losses, b.step_losses);            // same seed, same rotations
  EXPECT_NE(a.step_losses[0], plain.step_losses[0]);  // the first batch is turned
  EXPECT_EQ(probed, (std::vector<int>{3, 6}));
  ASSERT_EQ(a.curve.size(), 2u);
  EXPECT_EQ(a.curve[1]["probe"]["fmp-1"], 1.5);
  EXPECT_EQ(FlowPolicy::load(dir_->file("yaw-a.pt"), ur5e())
                ->metadata()
                .at("train_settings")
                .at("augment"),
            "yaw");
  // The base joint's normalisation covers the turned copies: wider than the data's own.
  const auto norm = [&](const std::string& f) {
    return FlowPolicy::load(f, ur5e())->metadata().at("normalization").at("q_std")[0].get<double>();
  };
  EXPECT_GT(norm(dir_->file("yaw-a.pt")), norm(s.out_path));
  TrainSettings bad = s;
  bad.augment = "roll";
  bad.out_path = dir_->file("roll.pt");
  EXPECT_TRUE(hasSubstr(errorMessage([&] { trainPolicy(bad, ur5e()); }),
                        "--augment must be none or yaw, got 'roll'"));
}

TEST(TrainSettingsFields, RoundTripAndTheResumeRule) {
  TrainSettings s;
  s.steps = 123;
  s.lr = 2e-4;
  s.ema = 0.999;
  s.augment = "yaw";
  s.seed = 9;
  s.model.chunk = 8;
  s.model.head = "gmm";
  s.db_path = "d.db";  // not a training setting
  const nlohmann::json j = s.toJson();
  EXPECT_EQ(j["optimizer"], "AdamW");
  EXPECT_FALSE(j.contains("db_path") || j.contains("threads") || j.contains("resume"));
  const TrainSettings back = TrainSettings::fromJson(j, "train.json");
  EXPECT_EQ(back.toJson(), j);
  EXPECT_EQ(back.model.head, "gmm");
  EXPECT_EQ(back.model.chunk, 8);
  EXPECT_FALSE(s.resumeMismatch(j));
  // A checkpoint written before a setting or a model field existed resumes at their defaults.
  nlohmann::json older = j;
  older.erase("scenes_per_batch");
  older["model"].erase("unet_channels");
  EXPECT_FALSE(s.resumeMismatch(older));
  TrainSettings more = s;
  more.scenes_per_batch = 8;
  EXPECT_EQ(more.resumeMismatch(older).value_or(""), "/scenes_per_batch = 4; this run asks for 8");
  more = s;
  more.model.unet_channels = 32;
  EXPECT_TRUE(more.resumeMismatch(older).value_or("").rfind("/model = ", 0) == 0);
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          TrainSettings::fromJson({{"batch", "big"}}, "train.json");
                        }),
                        "train.json: /batch: expected number, got \"big\""));
}

TEST_F(PolicyData, ClearErrors) {
  TrainSettings s = settings("err.pt");
  s.steps = 4;
  s.stop_after = 2;
  trainPolicy(s, ur5e());
  TrainSettings changed = s;
  changed.lr = 1e-2;
  EXPECT_TRUE(hasSubstr(errorMessage([&] { trainPolicy(changed, ur5e()); }),
                        "checkpoint was made with other settings or data (/lr = 0.0005; this run "
                        "asks for 0.01); delete it or pass --no-resume"));
  const std::string junk = dir_->file("junk.pt");
  std::ofstream(junk) << "not a model";
  EXPECT_TRUE(hasSubstr(errorMessage([&] { FlowPolicy::load(junk, ur5e()); }),
                        "not a model file written by `fmp train`"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] { FlowPolicy::load(dir_->file("missing.pt"), ur5e()); }),
                        "no such model file"));
  // A corrupted archive on which Torch throws torch::jit::ErrorReport, not c10::Error (found by
  // fuzz/model_fuzz): still fmp's one-line error naming the file.
  // (The fuzzer's file, its entries re-zipped with valid CRCs so that Torch reads it: the
  // original now stops at the CRC check, zip_check_test.)
  const std::string mangled =
      std::string(FMP_SOURCE_DIR) + "/fuzz/regressions/model/jit_error_report_valid_crc.pt";
  const std::string why = errorMessage([&] { readModelMetadata(mangled); });
  EXPECT_TRUE(
      hasSubstr(why, mangled + ": not a model file written by `fmp train` (Unknown type name"));
  EXPECT_EQ(why.find('\n'), std::string::npos) << why;
  EXPECT_TRUE(hasSubstr(errorMessage([&] { FlowPolicy::load(mangled, ur5e()); }),
                        "not a model file written by `fmp train`"));
  const std::string empty = dir_->file("empty.db");
  db::Database::open(empty);
  TrainSettings e = settings("e.pt");
  e.db_path = empty;
  EXPECT_TRUE(hasSubstr(errorMessage([&] { trainPolicy(e, ur5e()); }),
                        "no successful expert trajectories"));
  ModelConfig bad;
  bad.rollout = 60;
  EXPECT_TRUE(hasSubstr(errorMessage([&] { bad.validate(); }), "must be a multiple of chunk H"));
  EXPECT_TRUE(hasSubstr(errorMessage([&] {
                          ModelConfig::fromJson({{"layer", 3}}, "cfg.json");
                        }),
                        "cfg.json: unknown model config key 'layer'"));
}

TEST(ModelFileHashes, AModelWrittenBeforeTheHashPrefixReadsInTheOneSpelling) {
  // The shipped model was trained before schema v9: its metadata holds bare digits.
  const std::string path = std::string(FMP_SOURCE_DIR) + "/models/ur5e-fmp.pt";
  const nlohmann::json meta = readModelMetadata(path);
  for (const std::string& hash : {meta.at("dataset_hash").get<std::string>(),
                                  meta.at("robot").at("urdf_hash").get<std::string>(),
                                  meta.at("file_hash").get<std::string>()}) {
    EXPECT_EQ(hash.rfind("fnv1a64:", 0), 0u) << hash;
    EXPECT_EQ(hash.size(), 24u) << hash;
  }
  EXPECT_EQ(meta.at("file_hash"), modelFileHash(path));
  EXPECT_EQ(meta.at("robot").at("urdf_hash"), contentHash(ur5e().urdfText()));
}

TEST(PolicyConfig, DefaultModelHasAboutOnePointThreeMillionParameters) {
  const int64_t n = countParameters(ModelConfig{});
  EXPECT_GT(n, 1'100'000);
  EXPECT_LT(n, 1'500'000);
}

}  // namespace
}  // namespace fmp::policy
