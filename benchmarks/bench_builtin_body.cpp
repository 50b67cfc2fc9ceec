// Building the built-in body at each resolution (grid n: 508 n^2 faces). The budget
// the tests used to assert: under 10 s per grid on 2 cores. The first build in a
// process also measures the mean body once (a finer sampling): BM_FirstBuild shows
// that cost, BM_Build the cost of every later build.
//   bench_builtin_body --benchmark_filter=Build/6
#include <benchmark/benchmark.h>

#include "trj/body/builtin_body.hpp"
#include "trj/core/threads.hpp"
#include "trj/nn/runtime.hpp"

using namespace trj;

namespace {
BuiltinBody build(int grid) {
  BuiltinBodyOptions o;
  o.targetFaces = builtinFaceCount(grid);
  return makeBuiltinBody(o);
}
}  // namespace

static void BM_FirstBuild(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(build(1).grid);
}
BENCHMARK(BM_FirstBuild)->Unit(benchmark::kMillisecond)->Iterations(1);

static void BM_Build(benchmark::State& state) {
  const int grid = int(state.range(0));
  build(1);  // the one-time part, outside the measurement
  int vertices = 0;
  for (auto _ : state) vertices = build(grid).model.numVertices();
  state.counters["faces"] = builtinFaceCount(grid);
  state.counters["vertices"] = vertices;
}
BENCHMARK(BM_Build)->DenseRange(1, 6)->Unit(benchmark::kMillisecond)->Iterations(2);

int main(int argc, char** argv) {
  setThreadCount(hardwareThreads());  // as the CLI does
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
}
