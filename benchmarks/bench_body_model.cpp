// Posing an SMPL-H-sized body model (6890 vertices, 52 joints, 459 pose blend
// components, 16 shapes, 8 DMPLs, 4 skinning weights per vertex), the inner loop of
// AMASS conversion and dataset generation. Budget: well under 20 ms a frame (1000
// frames in well under 20 s). The model is random: only its sizes matter here.
//   bench_body_model
#include <benchmark/benchmark.h>

#include <random>

#include "support/body_models.hpp"
#include "trj/body/body_model.hpp"
#include "trj/core/threads.hpp"
#include "trj/nn/runtime.hpp"

using namespace trj;

namespace {

/// SMPL-H's sizes: 6890 vertices, a 52-joint tree, 16 shapes, 8 DMPLs, 4 sparse
/// skinning weights per vertex.
BodyModel smplSizedModel() {
  std::vector<int> parents = {-1};
  for (int j = 1; j < 52; ++j) parents.push_back((j - 1) / 2);
  return test::randomModel(6890, parents, 16, 8, 51, 4);
}

}  // namespace

static void BM_PoseSequence(benchmark::State& state) {
  static const BodyModel m = smplSizedModel();
  const int N = int(state.range(0));
  RowMatrixXd poses(N, 3 * m.numJoints()), trans = RowMatrixXd::Zero(N, 3);
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int i = 0; i < poses.size(); ++i) poses.data()[i] = u(g);
  BodyPoser poser(m, Eigen::VectorXd::Constant(16, 0.3));
  for (auto _ : state)
    poser.poseSequence(poses, trans, RowMatrixXd(), [](int, const BodyOutput& o) { benchmark::DoNotOptimize(o.verts.data()); });
  // Printed in SI units: "5m" is 5 ms a frame.
  state.counters["s_per_frame"] =
      benchmark::Counter(double(N), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PoseSequence)->Arg(200)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  setThreadCount(hardwareThreads());  // as the CLI does
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
}
