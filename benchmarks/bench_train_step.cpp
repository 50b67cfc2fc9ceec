// One training step (forward, loss, backward, Adam) of each method on the built-in
// body, and the inference speed of a window: the figures behind the demo's budget.
// Run: build/benchmarks/bench_train_step [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include "trj/body/builtin_body.hpp"
#include "trj/core/threads.hpp"
#include "trj/nn/model.hpp"
#include "trj/nn/runtime.hpp"

using namespace trj;

namespace {
struct Setup {
  ModelConfig config;
  MeshFeatures mesh;
  TrjModel model{nullptr};
  torch::Tensor poses, betas, target;
  Setup(Method method, int faces, bool small) {
    config.method = method;
    if (small) {
      config.posing_hidden = {256, 128, 64};
      config.residual_hidden = {256, 128};
      config.vertex_ode_hidden = {256, 128, 64};
    }
    mesh = buildMeshFeatures(builtinMesh(faces), config, /*useCache=*/false);
    torch::manual_seed(0);
    model = TrjModel(config, 69);
    poses = 0.3 * torch::randn({config.window, 69});
    betas = torch::randn({16});
    target = mesh.restCentred.unsqueeze(0).expand({config.window, -1, -1}).contiguous();
  }
};

void trainStep(benchmark::State& state, Method method, bool small) {
  Setup s(method, int(state.range(0)), small);
  torch::optim::Adam opt(s.model->parameters(), torch::optim::AdamOptions(1e-3));
  for (auto _ : state) {
    SequenceState st = s.model->startSequence(s.mesh);
    opt.zero_grad();
    WindowOutput o = s.model->forwardWindow(s.mesh, s.poses, s.betas, 1.0 / 30, st);
    torch::Tensor loss = (o.X - s.target).pow(2).sum(-1).mean();
    loss.backward();
    opt.step();
  }
  state.counters["faces"] = double(s.mesh.numFaces());
  state.counters["frames/s"] = benchmark::Counter(double(s.config.window), benchmark::Counter::kIsIterationInvariantRate);
}

void inferWindow(benchmark::State& state, Method method) {
  Setup s(method, int(state.range(0)), false);
  s.model->eval();
  torch::NoGradGuard g;
  for (auto _ : state) {
    SequenceState st = s.model->startSequence(s.mesh);
    benchmark::DoNotOptimize(s.model->forwardWindow(s.mesh, s.poses, s.betas, 1.0 / 30, st).X.data_ptr());
  }
  state.counters["faces"] = double(s.mesh.numFaces());
  state.counters["frames/s"] = benchmark::Counter(double(s.config.window), benchmark::Counter::kIsIterationInvariantRate);
}
}  // namespace

BENCHMARK_CAPTURE(trainStep, trj_release_sizes, Method::trj, false)->Arg(508)->Arg(2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(trainStep, trj_demo_sizes, Method::trj, true)->Arg(508)->Arg(2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(trainStep, njf_demo_sizes, Method::njf, true)->Arg(508)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(trainStep, vertex_ode_demo_sizes, Method::vertex_ode, true)->Arg(508)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(inferWindow, trj, Method::trj)->Arg(2000)->Arg(12700)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(inferWindow, njf, Method::njf)->Arg(12700)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  bool cache = true;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--no-cache") cache = false;
  if (cache) installCachingAllocator();
  setThreadCount(hardwareThreads());
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
}
