// FlowPolicy: batched sampling of N candidate paths (paper Alg. 2).
#include "fmp/policy/policy.h"

#include <ATen/CPUGeneratorImpl.h>
#include <dlfcn.h>
#include <malloc.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <torch/csrc/autograd/profiler_legacy.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <numeric>
#include <thread>

#include "data.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/rng.h"
#include "model.h"

namespace fmp::policy {

const char* stageName() { return "policy"; }

struct FlowPolicy::Impl {
  const RobotModel* robot{nullptr};
  torch::Device device{torch::kCPU};
  ModelConfig config;
  Normalization norm;
  nlohmann::json metadata;
  FlowNet net{nullptr};
  std::unique_ptr<RobotCloud> cloud;
  CloudIndex robot_index;
  NormalizationTensors norm_t;  // norm on the device
};

FlowPolicy::FlowPolicy(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FlowPolicy::~FlowPolicy() = default;

std::unique_ptr<FlowPolicy> FlowPolicy::load(const std::string& model_path, const RobotModel& robot,
                                             const std::string& device) {
  keepAllocatorMemory();
  auto impl = std::make_unique<Impl>();
  try {
    impl->device = parseDevice(device);
    ModelFile file = openModelFile(model_path);
    impl->metadata = std::move(file.metadata);
    impl->metadata["file_hash"] = file.hash;
    if (impl->metadata.value("format", "") != "fmp-flow-policy-1")
      throw Error(model_path + ": unknown model format '" + impl->metadata.value("format", "") +
                  "'");
    impl->config = ModelConfig::fromJson(impl->metadata.at("config"), model_path);
    impl->norm = Normalization::fromJson(impl->metadata.at("normalization"), model_path);
    if (impl->config.dof != robot.dof())
      throw Error(model_path + ": the model was trained for " + std::to_string(impl->config.dof) +
                  " joints, the robot " + robot.source() + " has " + std::to_string(robot.dof()));
    const auto& r = impl->metadata.at("robot");
    if (r.value("joints", nlohmann::json::array()) != nlohmann::json(robot.chainJointNames()))
      spdlog::warn("{}: trained on robot '{}' with joints {}, using '{}'", model_path,
                   r.value("name", ""), r.value("joints", nlohmann::json()).dump(), robot.name());
    impl->net = FlowNet(impl->config);
    loadModelParameters(file, impl->net);
  } catch (const nlohmann::json::exception& e) {
    throw Error(model_path + ": bad model metadata: " + e.what());
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(model_path + ": LibTorch error: " + torchMessage(e));
  }
  impl->net->to(impl->device);
  impl->net->eval();
  impl->robot = &robot;
  impl->cloud = std::make_unique<RobotCloud>(robot, impl->config);
  impl->robot_index = toIndex(impl->cloud->grouping(), impl->config, false, impl->device);
  impl->norm_t = NormalizationTensors(impl->norm, impl->device);
  impl->metadata["path"] = model_path;
  return std::unique_ptr<FlowPolicy>(new FlowPolicy(std::move(impl)));
}

namespace {

/// A chunk x (N x H·dof, normalised) as increments in radians: N x H x dof doubles on the CPU.
torch::Tensor incrementsOf(const torch::Tensor& x, int64_t n, int64_t h, int dof,
                           const NormalizationTensors& norm) {
  return (x.view({n, h, dof}) * norm.dq_std + norm.dq_mean)
      .to(torch::kCPU)
      .to(torch::kFloat64)
      .contiguous();
}

/// One guidance step on a chunk x (N x H·dof, normalised increments): the first `apply`
/// increments of each candidate move along −λ ∂C/∂Δq (a reversed cumulative sum of ∂C/∂q over
/// the waypoints they reach from `q_from`) or, in waypoint space, so that each waypoint moves
/// along −λ ∂C/∂q_t; held to ±max_step, and back normalised.
torch::Tensor guideChunk(const torch::Tensor& x, const Eigen::MatrixXd& q_from, int apply,
                         const SampleGuidance& g, const NormalizationTensors& norm,
                         double max_step) {
  const int64_t n = x.size(0);
  const int dof = static_cast<int>(q_from.cols());
  const int64_t h = x.size(1) / dof;
  const torch::Tensor dq_t = incrementsOf(x, n, h, dof, norm);
  std::vector<double> dq(dq_t.data_ptr<double>(), dq_t.data_ptr<double>() + dq_t.numel());
  Eigen::MatrixXd q(n * apply, dof), grad = Eigen::MatrixXd::Zero(n * apply, dof);
  for (int64_t i = 0; i < n; ++i) {
    Eigen::VectorXd qi = q_from.row(i).transpose();
    for (int t = 0; t < apply; ++t) {
      for (int j = 0; j < dof; ++j) qi[j] += dq[static_cast<size_t>((i * h + t) * dof + j)];
      q.row(i * apply + t) = qi.transpose();
    }
  }
  g.cost(q, grad);
  for (int64_t i = 0; i < n; ++i) {
    Eigen::VectorXd tail = Eigen::VectorXd::Zero(dof);  // Σ_{t ≥ s} ∂C/∂q_t
    for (int t = apply - 1; t >= 0; --t) {
      // Waypoint space: Δq_t − Δq_{t−1} with Δq_t = −λ ∂C/∂q_t (q_from itself stays).
      Eigen::VectorXd change = grad.row(i * apply + t).transpose();
      if (g.waypoint_space) {
        if (t > 0) change -= grad.row(i * apply + t - 1).transpose();
      } else {
        tail += change;
        change = tail;
      }
      for (int j = 0; j < dof; ++j) {
        double& v = dq[static_cast<size_t>((i * h + t) * dof + j)];
        v -= g.weight * change[j];
        if (max_step > 0) v = std::clamp(v, -max_step, max_step);
      }
    }
  }
  const torch::Tensor back =
      torch::from_blob(dq.data(), {n, h, dof}, torch::kFloat64).to(torch::kFloat32).to(x.device());
  return ((back - norm.dq_mean) / norm.dq_std).view({n, h * dof});
}

/// One candidate's head state as `n` candidates' (the rows the head and its noise need).
HeadState shareHeadState(const HeadState& one, int64_t n) {
  const auto rows = [n](const torch::Tensor& t) {
    std::vector<int64_t> shape = t.sizes().vec();
    shape[0] = n;
    return t.expand(shape).contiguous();
  };
  HeadState out{rows(one.cond), {}};
  for (const torch::Tensor& t : one.memory) out.memory.push_back(rows(t));
  return out;
}

}  // namespace

Candidates FlowPolicy::sample(const PolicyQuery& query, const SampleSettings& s) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  Impl& m = *impl_;  // the network object is stateless at inference; not thread-safe (documented)
  const ModelConfig& c = m.config;
  const int dof = c.dof, h = c.chunk, n = s.candidates, nr = m.cloud->size();
  if (n <= 0) throw Error("sample: candidates must be > 0, got " + std::to_string(n));
  const Head head = m.net->head;
  if (head == Head::Flow && s.flow_steps <= 0)
    throw Error("sample: flow steps must be > 0, got " + std::to_string(s.flow_steps));
  const int denoise_steps = s.denoise_steps > 0 ? s.denoise_steps : c.diffusion_steps;
  if (head == Head::Diffusion && (s.denoise_steps < 0 || denoise_steps > c.diffusion_steps))
    throw Error("sample: denoising steps must be 1.." + std::to_string(c.diffusion_steps) +
                " (the model's DDPM steps; fewer use DDIM), got " +
                std::to_string(s.denoise_steps));
  if (s.guidance.active() && head != Head::Flow)
    throw Error("sample: cost guidance steers the flow head's Euler steps; this model has a " +
                c.head + " head");
  if (query.start.size() != dof || query.goal.size() != dof)
    throw Error("sample: start/goal must have " + std::to_string(dof) + " joints");
  const int rollout = s.rollout_steps > 0 ? s.rollout_steps : c.rollout;
  const int calls = (rollout + h - 1) / h;

  torch::InferenceMode guard;
  // FMP_TORCH_PROFILE=trace.json writes a chrome://tracing profile of this call.
  std::unique_ptr<torch::autograd::profiler::RecordProfile> profile;
  if (const char* path = std::getenv("FMP_TORCH_PROFILE"))
    profile = std::make_unique<torch::autograd::profiler::RecordProfile>(std::string(path));
  Candidates out;
  // Scene: grouping and tokens once per problem.
  std::vector<float> scene = resamplePoints(query.scene_points, c.scene_points);
  const Grouping sg = sceneGrouping(scene, c);
  const CloudIndex si = toIndex(sg, c, true, m.device);
  const torch::Tensor scene_pts =
      torch::from_blob(scene.data(), {1, c.scene_points, 3}, torch::kFloat32).clone().to(m.device);
  const torch::Tensor scene_tokens = m.net->encodeScene(
      scene_pts, {si.c1.unsqueeze(0), si.g1.unsqueeze(0), si.c2.unsqueeze(0), si.g2.unsqueeze(0)});
  const auto t1 = Clock::now();

  const torch::Tensor goal1 =
      ((vectorTensor(query.goal, m.device) - m.norm_t.q_mean) / m.norm_t.q_std).unsqueeze(0);
  Eigen::MatrixXd q_cur = query.start.transpose().replicate(n, 1);  // N x dof
  out.paths.assign(static_cast<size_t>(n), JointPath{});
  for (int i = 0; i < n; ++i) {
    out.paths[static_cast<size_t>(i)].reserve(static_cast<size_t>(rollout + 1));
    out.paths[static_cast<size_t>(i)].push_back(query.start);
  }
  // The candidates still rolled out (all of them unless settings.done ends some early).
  const bool early_exit =
      static_cast<bool>(s.done) && (head == Head::Flow || head == Head::Regression);
  std::vector<int64_t> active(static_cast<size_t>(n));
  std::iota(active.begin(), active.end(), 0);
  std::vector<float> pts(static_cast<size_t>(n) * static_cast<size_t>(nr) * 3),
      qf(static_cast<size_t>(n * dof));
  const std::function<bool()> stop = [&s] { return s.deadline.passed(); };
  for (int call = 0; call < calls && !active.empty(); ++call) {
    // Between calls too: the robot clouds and the condition of N candidates are one block each.
    if (s.deadline.passed()) {
      out.paths.clear();
      out.stopped_at_deadline = true;
      break;
    }
    const int na = static_cast<int>(active.size());
    // The first call sees every candidate at the start: one robot cloud, one input, one encoder
    // pass, shared by all N (the encoder is most of a call's cost).
    const int ne = call == 0 ? 1 : na;
    const auto tc = Clock::now();
    Eigen::MatrixXd q_act(na, dof);  // the active candidates' configurations
    for (int r = 0; r < na; ++r) q_act.row(r) = q_cur.row(active[static_cast<size_t>(r)]);
    for (int r = 0; r < ne; ++r) {
      const Eigen::VectorXd qi = q_act.row(r).transpose();
      m.cloud->pointsAt(qi, pts.data() + static_cast<size_t>(r) * static_cast<size_t>(nr) * 3);
      for (int j = 0; j < dof; ++j)
        qf[static_cast<size_t>(r * dof + j)] = static_cast<float>(qi[j]);
    }
    const torch::Tensor q =
        (torch::from_blob(qf.data(), {ne, dof}, torch::kFloat32).to(m.device) - m.norm_t.q_mean) /
        m.norm_t.q_std;
    const torch::Tensor robot_pts =
        torch::from_blob(pts.data(), {ne, nr, 3}, torch::kFloat32).to(m.device);
    const auto te = Clock::now();
    HeadState state = m.net->prepareHead(
        m.net->encode(q, goal1.expand({ne, dof}), robot_pts, m.robot_index, scene_tokens));
    if (ne < na) state = shareHeadState(state, na);
    const auto th = Clock::now();
    out.times.robot_cloud_s += std::chrono::duration<double>(te - tc).count();
    out.times.encode_s += std::chrono::duration<double>(th - te).count();
    // Independent noise per candidate and per call.
    auto gen =
        at::make_generator<at::CPUGeneratorImpl>(deriveSeed(s.seed, {static_cast<uint64_t>(call)}));
    const int apply = std::min(h, rollout - call * h);
    const std::function<bool()>& stop_if = s.deadline.set() ? stop : nullptr;
    torch::Tensor x;
    if (head == Head::Gmm) {
      x = gmmSample(m.net->predict(state), c.gmm_components, gen, s.noise_scale);
    } else if (head == Head::Regression) {
      x = m.net->predict(state);
    } else {
      // Every candidate's noise, ended ones' too, so the others' stay what they were.
      torch::Tensor noise = torch::randn({n, h * dof}, gen);
      if (na < n)
        noise = noise.index_select(0, torch::from_blob(active.data(), {na}, torch::kInt64));
      if (s.noise_scale != 1.0) noise.mul_(s.noise_scale);
      noise = noise.to(m.device);
      const auto net_at = [&](const torch::Tensor& xt, const torch::Tensor& tau) {
        return m.net->denoise(xt, tau, state);
      };
      if (head == Head::Diffusion) {
        x = diffusionSample(net_at, noise, *m.net->schedule, denoise_steps, gen, stop_if);
      } else {
        std::function<torch::Tensor(const torch::Tensor&, int)> guide;
        if (s.guidance.active()) {
          guide = [&](const torch::Tensor& xk, int k) {
            if (k < s.flow_steps - s.guidance.steps) return xk;
            const auto tg = Clock::now();
            const torch::Tensor next =
                guideChunk(xk, q_act, apply, s.guidance, m.norm_t, m.norm.max_step_rad);
            out.times.guidance_s += std::chrono::duration<double>(Clock::now() - tg).count();
            return next;
          };
        }
        x = eulerSample(net_at, noise, s.flow_steps, guide, stop_if);
      }
    }
    if (!x.defined()) {
      out.paths.clear();
      out.stopped_at_deadline = true;
      break;
    }
    out.times.head_s += std::chrono::duration<double>(Clock::now() - th).count();
    const torch::Tensor dq = incrementsOf(x, na, h, dof, m.norm_t);
    const double* d = dq.data_ptr<double>();
    std::vector<char> ended(static_cast<size_t>(na), 0);
    for (int step = 0; step < apply; ++step) {
      for (int r = 0; r < na; ++r) {
        if (ended[static_cast<size_t>(r)]) continue;
        const int64_t i = active[static_cast<size_t>(r)];
        for (int j = 0; j < dof; ++j) q_cur(i, j) += d[(r * h + step) * dof + j];
        const Eigen::VectorXd qi = q_cur.row(i).transpose();
        out.paths[static_cast<size_t>(i)].push_back(qi);
        if (early_exit && s.done(qi)) ended[static_cast<size_t>(r)] = 1;
      }
    }
    std::vector<int64_t> still;
    for (int r = 0; r < na; ++r)
      if (!ended[static_cast<size_t>(r)]) still.push_back(active[static_cast<size_t>(r)]);
    active = std::move(still);
  }
  const auto t2 = Clock::now();
  out.times.scene_encode_s = std::chrono::duration<double>(t1 - t0).count();
  out.times.rollout_s = std::chrono::duration<double>(t2 - t1).count();
  out.times.total_s = std::chrono::duration<double>(t2 - t0).count();
  return out;
}

nlohmann::json readModelMetadata(const std::string& model_path) {
  if (!std::filesystem::exists(model_path)) throw Error(model_path + ": no such model file");
  try {
    ModelFile file = openModelFile(model_path);
    file.metadata["file_hash"] = file.hash;
    return file.metadata;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(model_path + ": LibTorch error: " + torchMessage(e));
  }
}

int FlowPolicy::chunkSize() const { return impl_->config.chunk; }
const std::string& FlowPolicy::head() const { return impl_->config.head; }
int FlowPolicy::rolloutSteps() const { return impl_->config.rollout; }
double FlowPolicy::maxStepRad() const { return impl_->norm.max_step_rad; }
const nlohmann::json& FlowPolicy::metadata() const { return impl_->metadata; }

void setTorchThreads(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Measured on the 2-core machine (batch 64 training / N = 100 sampling): Torch's OpenMP pool
  // and OpenBLAS's threads together oversubscribe the cores (2 + 2 threads: 160 samples/s,
  // 818 ms), Torch-only threads help little (421 samples/s), BLAS-only threads most
  // (500 samples/s; 1 thread: 402 samples/s, 306 ms). So Torch's own pool stays at one thread
  // and the matrix products get the threads.
  torch::set_num_threads(1);
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    set(threads);
}

void keepAllocatorMemory() {
  // glibc returns large freed blocks to the OS, so every big tensor of every policy call
  // page-faults again (measured: ~40 % of sampling time). Keep them in the heap instead.
  static const bool done = [] {
    // LibTorch 1.13 picks its AVX2 kernels even on AVX-512 machines; AVX-512 ones measured
    // ~25 % faster here. ATen checks the CPU itself, and a user's setting wins.
    setenv("ATEN_CPU_CAPABILITY", "avx512", 0);
    mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
    return true;
  }();
  (void)done;
}

}  // namespace fmp::policy
