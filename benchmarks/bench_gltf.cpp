// Streaming a long animation to a .glb (io/gltf.hpp): frames to the temporary file,
// then the JSON and the BIN chunk copied behind it. The budget the tests used to
// assert: 2025 vertices x 300 frames in under 5 s; gltf.hpp quotes 6889 vertices x
// 3000 frames (249 MB) in 1.9 s.
//   bench_gltf --benchmark_filter='Export/300$'
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "support/meshes.hpp"
#include "trj/io/gltf.hpp"

using namespace trj;

// A 2025-vertex grid over state.range(0) frames; frames are computed beforehand, so
// only the writer is measured.
static void BM_Export(benchmark::State& state) {
  const Mesh mesh = test::grid(44);
  const int T = int(state.range(0));
  std::vector<Vertices> frames;
  for (int k = 0; k < T; ++k) frames.push_back(test::turnDriftSquash(mesh.V, k));
  const auto dir = std::filesystem::temp_directory_path() / "trj-bench-gltf";
  const std::string path = (dir / "large.glb").string();
  for (auto _ : state) {
    GltfAnimationWriter w(path, mesh, T, 30);
    for (const Vertices& V : frames) w.addFrame(V);
    w.finish();
  }
  const double bytes = double(std::filesystem::file_size(path));
  state.counters["bytes_per_frame"] = bytes / T;
  state.SetBytesProcessed(int64_t(bytes) * int64_t(state.iterations()));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Export)->Arg(300)->Arg(3000)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
