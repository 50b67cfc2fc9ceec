// trj's own training step (forward, loss, backward, Adam; one window) on a given
// mesh, timed the way benchmarks/peer/train_step.py times the PyTorch peer, with the
// same inputs: the counterpart scripts/bench.sh sets beside it. It runs the trainer's
// functions themselves (TrjModel::forwardWindow, windowLoss, optimizerStep, the
// carried state detached after the step), on configs/paper/trj.json unless --config
// names another training config.
//
//   build/benchmarks/train_step_timing --mesh OBJ [--threads N] [--steps K] [--warmup W]
//        [--frames 32] [--pose-dim 69] [--seed 0] [--config configs/paper/trj.json]
//        [--trace FILE] [--inference]
//
// --inference times forward windows instead (eval mode, no graph, the state carried):
// seconds_per_step is then a window's, frames_per_second its rate.
//
// --trace writes the timed steps' operators (LibTorch's legacy profiler, a Chrome
// trace: chrome://tracing, or benchmarks/trace_summary.py for a table by operator).
//
// Data, as the peer's: poses 0.3 N(0,1) (--pose-dim values a frame), betas N(0,1),
// and a smooth random deformation of the rest mesh as X^GT (centred per component),
// J^GT its Jacobians; the same window every step, the state carried from step to step
// (the first warm-up step starts the sequence). Weights random: only the cost matters.
//
// Output: one JSON line on stdout: faces, vertices, frames, threads, parameters,
// seconds_per_step {mean, min}, seconds_per_stage {forward, backward, optimizer}
// (means; forward includes the loss; optimizer includes zero_grad and the finiteness
// checks), setup_seconds, peak_rss_mib, losses. Exit codes: 0, 1 usage, 2 bad input
// (mesh, config), 3 runtime failure.
#include <sys/resource.h>
#include <torch/csrc/autograd/profiler_legacy.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "trj/config/train_config.hpp"
#include "trj/core/error.hpp"
#include "trj/core/project_file.hpp"
#include "trj/core/threads.hpp"
#include "trj/io/obj.hpp"
#include "trj/nn/mesh_features.hpp"
#include "trj/nn/model.hpp"
#include "trj/nn/runtime.hpp"
#include "trj/train/loss.hpp"
#include "trj/train/optimizer.hpp"
#include "trj/train/prepared_data.hpp"

using namespace trj;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double peakRssMib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // Linux: KiB
}

int usage(const std::string& message) {
  std::cerr << "train_step_timing: " << message << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string meshPath, tracePath, configPath = projectFile("configs/paper/trj.json");
  bool inference = false;
  int threads = 0, steps = 5, warmup = 1, frames = 32, poseDim = 69, seed = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--mesh") meshPath = value();
      else if (a == "--config") configPath = value();
      else if (a == "--trace") tracePath = value();
      else if (a == "--inference") inference = true;
      else if (a == "--threads") threads = std::stoi(value());
      else if (a == "--steps") steps = std::stoi(value());
      else if (a == "--warmup") warmup = std::stoi(value());
      else if (a == "--frames") frames = std::stoi(value());
      else if (a == "--pose-dim") poseDim = std::stoi(value());
      else if (a == "--seed") seed = std::stoi(value());
      else return usage("unknown argument " + a);
    } catch (const std::exception& e) {
      return usage(std::string("bad value: ") + e.what());
    }
  }
  if (meshPath.empty()) return usage("--mesh OBJ is required");
  if (steps < 1 || warmup < 0 || frames < 2 || poseDim < 1 || threads < 0) return usage("out-of-range value");
  try {
    installCachingAllocator();
    setThreadCount(threads > 0 ? threads : hardwareThreads());
    const double t0 = now();
    TrainConfig cfg = loadTrainConfig(configPath);
    cfg.model.window = frames;
    torch::manual_seed(uint64_t(seed));
    const Mesh rest = readObj(meshPath);
    MeshFeatures mesh = buildMeshFeatures(rest, cfg.model, /*useCache=*/false, meshPath);
    TrjModel model(cfg.model, poseDim);
    std::unique_ptr<torch::optim::Adam> optimizer =
        makeOptimizer(trainableParameters(model, cfg.freeze, cfg.optim), cfg.optim);
    model->train();

    PreparedSequence seq;
    seq.name = "timing";
    seq.poses = 0.3 * torch::randn({frames, poseDim});
    seq.betas = torch::randn({cfg.model.beta_dims});
    {
      // A smooth random deformation: each frame sin waves of the rest positions.
      const torch::Tensor X0 = mesh.restCentred;                              // (V, 3)
      const torch::Tensor k = 2.0 * torch::randn({frames, 1, 3});             // per frame and axis
      const torch::Tensor phase = 6.28 * torch::rand({frames, 1, 3});
      torch::Tensor X = X0.unsqueeze(0) + 0.02 * torch::sin(k * X0.unsqueeze(0).roll(1, -1) + phase);
      seq.vertices = X - X.mean(1, true);
    }
    seq.jacobians = jacobiansOf(mesh, seq.vertices);
    const Window w{&seq, &mesh, 0, frames};
    const double setupSeconds = now() - t0;

    SequenceState carried = model->startSequence(mesh);
    double sum = 0, best = 1e30, fwd = 0, bwd = 0, opt = 0;
    nlohmann::json losses = nlohmann::json::array();
    std::unique_ptr<torch::autograd::profiler::RecordProfile> trace;
    for (int s = 0; s < warmup + steps; ++s) {
      if (s == warmup && !tracePath.empty()) trace = std::make_unique<torch::autograd::profiler::RecordProfile>(tracePath);
      const double a = now();
      if (inference) {
        torch::NoGradGuard noGrad;
        model->eval();
        WindowOutput out = model->forwardWindow(mesh, seq.poses, seq.betas, seq.dt, carried);
        const double d = now();
        losses.push_back(out.X.abs().max().item<double>());
        if (s >= warmup) sum += d - a, best = std::min(best, d - a), fwd += d - a;
        continue;
      }
      optimizer->zero_grad();
      WindowOutput out = model->forwardWindow(mesh, seq.poses, seq.betas, seq.dt, carried);
      WindowLoss loss = windowLoss(model, w, out, cfg);
      const double value = loss.total.item<double>();
      const double b = now();
      loss.total.backward();
      const double c = now();
      applyGradients(model, *optimizer, cfg.optim, s + 1, seq.name, "");  // optimizerStep after its backward
      carried.detach();
      const double d = now();
      losses.push_back(value);
      if (s < warmup) continue;
      sum += d - a, best = std::min(best, d - a);
      fwd += b - a, bwd += c - b, opt += d - c;
    }
    trace.reset();  // writes the trace
    nlohmann::json j = {{"program", "train_step_timing"},
                        {"mesh", meshPath},
                        {"config", configPath},
                        {"faces", mesh.numFaces()},
                        {"vertices", mesh.numVertices()},
                        {"frames", frames},
                        {"threads", threadCount()},
                        {"parameters", [&] {
                           int64_t n = 0;
                           for (const auto& p : model->parameters()) n += p.numel();
                           return n;
                         }()},
                        {"mode", inference ? "inference" : "training"},
                        {"seconds_per_step", {{"mean", sum / steps}, {"min", best}}},
                        {"frames_per_second", frames * steps / sum},
                        {"seconds_per_stage", {{"forward", fwd / steps}, {"backward", bwd / steps}, {"optimizer", opt / steps}}},
                        {"setup_seconds", setupSeconds},
                        {"peak_rss_mib", peakRssMib()},
                        {"losses", losses}};
    std::cout << j.dump() << std::endl;
    return 0;
  } catch (const InputError& e) {
    std::cerr << "train_step_timing: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "train_step_timing: " << e.what() << "\n";
    return 3;
  }
}
