// Speed of the preview renderer. The acceptance figure: a 300-frame sequence of a
// ~14k-face mesh at 512 x 512 within 30 s on 2 cores.
//   bench_render --benchmark_filter=Sequence
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <thread>

#include "trj/io/gif.hpp"
#include "trj/io/palette.hpp"
#include "trj/io/png.hpp"
#include "trj/render/animation.hpp"
#include "trj/render/preview.hpp"

using namespace trj;

namespace {

// A torus of 120 x 60 quads (14,400 triangles), about body-sized (1.6 m tall), standing
// up, that bends and waves over the frames.
AnimatedMesh wavingTorus(int frames) {
  const int n = 120, m = 60;
  const double R = 0.55, r = 0.22;
  AnimatedMesh a;
  a.F.resize(2 * n * m, 3);
  int f = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      int v00 = i * m + j, v01 = i * m + (j + 1) % m, v10 = ((i + 1) % n) * m + j,
          v11 = ((i + 1) % n) * m + (j + 1) % m;
      a.F.row(f++) << v00, v10, v11;
      a.F.row(f++) << v00, v11, v01;
    }
  for (int t = 0; t < frames; ++t) {
    Vertices V(n * m, 3);
    const double phase = 0.1 * t;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) {
        double u = 2 * M_PI * i / n, v = 2 * M_PI * j / m;
        double rr = r * (1 + 0.15 * std::sin(3 * u + phase));
        double x = (R + rr * std::cos(v)) * std::cos(u), y = (R + rr * std::cos(v)) * std::sin(u),
               z = rr * std::sin(v);
        double bend = 0.3 * std::sin(phase) * y;
        V.row(i * m + j) << x + bend * y, y + R + r, z + 0.1 * std::cos(phase + x);
      }
    a.frames.push_back(V);
  }
  return a;
}

AnimationStyle style512() {
  AnimationStyle s;
  s.width = s.height = 512;
  return s;
}

void BM_RenderFrame(benchmark::State& state) {
  AnimationRenderer r({wavingTorus(8)}, style512());
  SceneRenderer scratch;
  Image img;
  int t = 0;
  for (auto _ : state) {
    r.render(t++ % 8, scratch, img);
    benchmark::DoNotOptimize(img.rgb.data());
  }
  state.counters["faces"] = 14400;
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond);

void BM_EncodePng(benchmark::State& state) {
  Image img = AnimationRenderer({wavingTorus(1)}, style512()).render(0);
  for (auto _ : state) benchmark::DoNotOptimize(encodePng(img));
}
BENCHMARK(BM_EncodePng)->Unit(benchmark::kMillisecond);

void BM_EncodeGifFrame(benchmark::State& state) {
  Image img = AnimationRenderer({wavingTorus(1)}, style512()).render(0);
  GifWriter gif(512, 512, Palette::medianCut({&img}), 30);
  for (auto _ : state) benchmark::DoNotOptimize(gif.encodeFrame(img));
}
BENCHMARK(BM_EncodeGifFrame)->Unit(benchmark::kMillisecond);

// 300 frames rendered and PNG-encoded in memory on 2 threads.
void BM_Sequence300_PngInMemory_2Threads(benchmark::State& state) {
  AnimationRenderer r({wavingTorus(300)}, style512());
  for (auto _ : state) {
    std::atomic<int> next{0};
    std::atomic<size_t> bytes{0};
    auto work = [&] {
      SceneRenderer scratch;
      Image img;
      for (int t; (t = next.fetch_add(1)) < 300;) {
        r.render(t, scratch, img);
        bytes += encodePng(img).size();
      }
    };
    std::thread a(work), b(work);
    a.join();
    b.join();
    state.counters["MB"] = double(bytes) / 1e6;
  }
}
BENCHMARK(BM_Sequence300_PngInMemory_2Threads)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// What `trj render --contact-sheet 8 --gif` does: 300 PNG files, a contact sheet, a GIF.
void BM_Sequence300_WritePreviews_2Threads(benchmark::State& state) {
  AnimationRenderer r({wavingTorus(300)}, style512());
  auto dir = std::filesystem::temp_directory_path() / "trj-bench-render";
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    PreviewOptions o;
    o.outDir = dir.string();
    o.contactSheet = 8;
    o.gif = true;
    o.threads = 2;
    o.progress = false;
    PreviewResult res = writePreviews(r, o);
    state.counters["frames"] = res.framesRendered;
    state.counters["gif_MB"] = double(std::filesystem::file_size(dir / "preview.gif")) / 1e6;
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Sequence300_WritePreviews_2Threads)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
