// Factorisation and multi-column solve of the Poisson system (docs/method.md section 8
// measured Eigen SimplicialLDLT at 40 ms factor / 67 ms for 96 columns on a
// 10,242-vertex sphere). Run: build/benchmarks/bench_poisson
#include <benchmark/benchmark.h>

#include "support/meshes.hpp"
#include "trj/core/threads.hpp"
#include "trj/geometry/poisson.hpp"
#include "trj/nn/runtime.hpp"

using namespace trj;

namespace {
const Mesh& sphere() {
  static Mesh m = test::jitter(test::icosphere(5), 0.001, 1);  // 10,242 vertices, 20,480 faces
  return m;
}
}  // namespace

static void BM_Factor(benchmark::State& state) {
  for (auto _ : state) {
    PoissonSolver solver(sphere());
    benchmark::DoNotOptimize(&solver);
  }
  state.counters["vertices"] = sphere().numVertices();
}
BENCHMARK(BM_Factor)->Unit(benchmark::kMillisecond);

static void BM_SolveFrames(benchmark::State& state) {
  PoissonSolver solver(sphere());
  const int T = int(state.range(0));
  FaceMatrices J1 = jacobians(solver.gradient(), test::deform(sphere().V));
  std::vector<double> J(size_t(T) * J1.size()), X(size_t(T) * sphere().numVertices() * 3);
  for (int t = 0; t < T; ++t) std::copy(J1.data(), J1.data() + J1.size(), J.begin() + size_t(t) * J1.size());
  for (auto _ : state) solver.solve(J.data(), T, X.data());
  state.counters["columns"] = 3 * T;
  state.SetItemsProcessed(state.iterations() * T);  // items = frames
}
BENCHMARK(BM_SolveFrames)->Arg(1)->Arg(32)->Unit(benchmark::kMillisecond);

static void BM_Adjoint32(benchmark::State& state) {
  PoissonSolver solver(sphere());
  const int T = 32;
  std::vector<double> g(size_t(T) * sphere().numVertices() * 3, 1e-3), gJ(size_t(T) * sphere().numFaces() * 9);
  for (auto _ : state) solver.solveAdjoint(g.data(), T, gJ.data());
}
BENCHMARK(BM_Adjoint32)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  trj::setThreadCount(trj::hardwareThreads());  // as the CLI does
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
}
