#include "trj/render/preview.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include "trj/core/error.hpp"
#include "trj/core/outputs.hpp"
#include "trj/core/progress.hpp"
#include "trj/core/threads.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

// Calls fn(worker, k) for k in [begin, end) on `threads` threads; the first
// exception is rethrown after all workers stop.
template <typename Fn>
void parallelFor(int threads, int begin, int end, Fn&& fn) {
  if (end <= begin) return;
  threads = std::max(1, std::min(threads, end - begin));
  std::atomic<int> next{begin};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex errorMutex;
  auto work = [&](int worker) {
    for (;;) {
      int k = next.fetch_add(1);
      if (k >= end || failed) return;
      try {
        fn(worker, k);
      } catch (...) {
        std::lock_guard<std::mutex> lock(errorMutex);
        if (!error) error = std::current_exception();
        failed = true;
        return;
      }
    }
  };
  if (threads == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 1; w < threads; ++w) pool.emplace_back(work, w);
    work(0);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

std::string frameFile(const fs::path& dir, int t) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05d.png", t);
  return (dir / "frames" / name).string();
}

}  // namespace

PreviewResult writePreviews(const AnimationRenderer& renderer, const PreviewOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.outDir.empty()) throw InputError("render", "no output folder given");
  if (o.every < 1) throw InputError("render", "--frames must be at least 1, got " + std::to_string(o.every));
  if (!(o.fps > 0) || !std::isfinite(o.fps)) throw InputError("render", "fps must be positive");
  if (o.contactSheet < 0) throw InputError("render", "contact sheet frame count must be >= 0");
  PreviewResult result;
  const fs::path dir(o.outDir);
  bool gif = o.gif, mp4 = o.mp4;
  if (mp4 && !ffmpegAvailable()) {
    spdlog::warn("ffmpeg is not on PATH: writing {} instead of {}",
                 (dir / (o.name + ".gif")).string(), (dir / (o.name + ".mp4")).string());
    mp4 = false;
    gif = true;
    result.mp4FellBackToGif = true;
  }
  if (!o.pngFrames && !gif && !mp4 && o.contactSheet == 0)
    throw InputError("render", "nothing to write: no PNG frames, contact sheet, GIF or MP4 asked for");
  {  // Earlier previews are replaced only when asked, and never mixed with these.
    std::vector<std::string> mine;
    if (o.pngFrames) mine.push_back("frames/");
    if (o.contactSheet > 0) mine.push_back("contact_sheet.png");
    if (gif) mine.push_back(o.name + ".gif");
    if (mp4) mine.push_back(o.name + ".mp4");
    std::string found;
    for (const std::string& f : mine)
      if (outputExists((dir / f).string())) found += (found.empty() ? "" : ", ") + f;
    if (!found.empty() && !o.overwrite)
      throw OutputExists(o.outDir, "holds an earlier preview (" + found + "); pass --overwrite to replace it, or choose another folder");
    std::error_code ec;
    if (o.pngFrames) fs::remove_all(dir / "frames", ec);
  }

  const int n = renderer.numFrames();
  std::vector<int> seq;
  for (int t = 0; t < n; t += o.every) seq.push_back(t);
  const int threads = std::max(1, std::min(64, o.threads > 0 ? o.threads : workerThreads()));
  std::vector<SceneRenderer> scratch(static_cast<size_t>(threads));
  std::vector<Image> images(static_cast<size_t>(threads));

  // 1. The contact sheet's frames; they also choose the GIF's palette (or a few
  //    evenly spaced frames of the sequence do when there is no sheet).
  std::vector<int> pre = evenlySpacedFrames(n, o.contactSheet);
  const bool sheetFrames = !pre.empty();
  if (gif && pre.empty())
    for (int k : evenlySpacedFrames(int(seq.size()), 8)) pre.push_back(seq[size_t(k)]);
  std::vector<Image> preImages(pre.size());
  parallelFor(threads, 0, int(pre.size()), [&](int w, int k) {
    renderer.render(pre[size_t(k)], scratch[size_t(w)], preImages[size_t(k)]);
  });
  result.framesRendered += int(pre.size());
  if (sheetFrames) {
    std::string path = (dir / "contact_sheet.png").string();
    writePng(path, contactSheet(preImages));
    result.files.push_back(path);
  }
  Palette palette;
  if (gif) {
    std::vector<const Image*> samples;
    for (const Image& img : preImages) samples.push_back(&img);
    palette = Palette::medianCut(samples, 256);
  }
  preImages.clear();

  // 2. The sequence, in batches: workers render, write PNGs and encode GIF frames;
  //    MP4 frames go to ffmpeg in order after each batch.
  const double playbackFps = o.fps / o.every;
  std::unique_ptr<GifWriter> gifWriter;
  if (gif) gifWriter = std::make_unique<GifWriter>(renderer.width(), renderer.height(), palette, playbackFps);
  const std::string mp4Path = (dir / (o.name + ".mp4")).string();
  std::unique_ptr<Mp4Writer> mp4Writer;
  if (mp4) mp4Writer = std::make_unique<Mp4Writer>(mp4Path, renderer.width(), renderer.height(), playbackFps);
  if (o.pngFrames) {
    std::error_code ec;
    fs::create_directories(dir / "frames", ec);
    if (ec) throw RuntimeFailure((dir / "frames").string() + ": cannot create folder: " + ec.message());
  }

  Progress progress("render", int64_t(seq.size()), "frames", o.progress);
  std::vector<std::string> gifFrames(gif ? seq.size() : 0);
  const int batch = threads * 4;
  std::vector<Image> ordered;
  for (int b = 0; b < int(seq.size()); b += batch) {
    const int e = std::min(int(seq.size()), b + batch);
    if (mp4) ordered.resize(size_t(e - b));
    parallelFor(threads, b, e, [&](int w, int k) {
      const int t = seq[size_t(k)];
      Image& img = images[size_t(w)];
      renderer.render(t, scratch[size_t(w)], img);
      if (o.pngFrames) writePng(frameFile(dir, t), img);
      if (gif) gifFrames[size_t(k)] = gifWriter->encodeFrame(img);
      if (mp4) ordered[size_t(k - b)] = img;
    });
    for (int k = b; k < e; ++k) {
      if (o.pngFrames) result.files.push_back(frameFile(dir, seq[size_t(k)]));
      if (mp4) mp4Writer->addFrame(ordered[size_t(k - b)]);
    }
    result.framesRendered += e - b;
    progress.tick(e - b);
  }
  progress.finish();
  if (gif) {
    for (auto& f : gifFrames) gifWriter->addEncodedFrame(std::move(f));
    std::string path = (dir / (o.name + ".gif")).string();
    gifWriter->write(path);
    result.files.push_back(path);
  }
  if (mp4) {
    mp4Writer->finish();
    result.files.push_back(mp4Path);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace trj
