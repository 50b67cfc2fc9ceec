#include "trj/eval/evaluate.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/outputs.hpp"
#include "trj/eval/metrics.hpp"
#include "trj/render/animation.hpp"
#include "trj/render/preview.hpp"
#include "trj/retarget/animate.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/prepared_data.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {
Vertices frameOf(const torch::Tensor& X, int64_t t) {
  torch::Tensor f = X[t].to(torch::kDouble).contiguous();
  Vertices V(f.size(0), 3);
  std::copy(f.data_ptr<double>(), f.data_ptr<double>() + f.numel(), V.data());
  return V;
}
}  // namespace

EvalResult evaluate(const EvalConfig& cfg, bool progress, bool overwrite) {
  {
    std::string found;
    for (const char* f : {"metrics.md", "metrics.csv", "drift.md", "drift.csv", "preview"})
      if (outputExists((fs::path(cfg.out) / f).string())) found += (found.empty() ? "" : ", ") + std::string(f);
    if (!found.empty() && !overwrite)
      throw OutputExists(cfg.out, "holds an earlier evaluation (" + found + "); pass --overwrite to replace it, or another --out");
    std::error_code ec;
    fs::remove_all(fs::path(cfg.out) / "preview", ec);  // no category's preview left from an earlier run
  }
  Dataset dataset = openDataset(cfg.dataset);
  std::vector<int> indices;
  std::map<std::string, int> perCategory;
  for (int i : dataset.select(cfg.split)) {
    const auto& info = dataset.sequences[size_t(i)];
    if (!cfg.categories.empty() &&
        std::find(cfg.categories.begin(), cfg.categories.end(), info.category) == cfg.categories.end())
      continue;
    if (cfg.max_sequences > 0 && perCategory[info.category] >= cfg.max_sequences) continue;
    perCategory[info.category]++;
    indices.push_back(i);
  }
  if (indices.empty()) throw InputError(cfg.dataset, "no sequences in split '" + cfg.split + "' to evaluate");

  EvalResult out;
  // Preview: the first sequence of each category, ground truth then every method.
  std::map<std::string, std::vector<AnimatedMesh>> previews;
  const int previewEvery = 2;

  // Runs: every checkpoint, and with posing_only every TRJ checkpoint once more
  // without its residual, with predicted_betas every checkpoint that reads betas once
  // more with beta' from its beta-predictor.
  struct Run {
    size_t checkpoint;
    bool residual = true, predictedBetas = false;
  };
  std::vector<Run> runs;
  for (size_t m = 0; m < cfg.checkpoints.size(); ++m) {
    runs.push_back({m});
    if (!cfg.posing_only && !cfg.predicted_betas) continue;
    const ModelConfig mc = loadCheckpoint(cfg.checkpoints[m]).config.model;
    if (cfg.posing_only && mc.method == Method::trj) runs.push_back({m, false, false});
    if (cfg.predicted_betas && mc.method != Method::njf && mc.beta_predictor) runs.push_back({m, true, true});
  }
  for (const Run& run : runs) {
    LoadedCheckpoint ck = loadCheckpoint(cfg.checkpoints[run.checkpoint]);
    const ModelConfig& mc = ck.config.model;
    std::string name = cfg.names.empty() ? methodDisplayName(mc.method) : cfg.names[run.checkpoint];
    if (!run.residual) {
      name += " (J^P only)";
      ck.model->setResidualEnabled(false);
    }
    if (run.predictedBetas) name += " (predicted betas)";
    PreparedData data = prepareSequences(dataset, indices, mc, cfg.wks_cache, false, progress);
    if (data.poseDim != ck.poseDim)
      throw InputError(cfg.checkpoints[run.checkpoint], "checkpoint expects " + std::to_string(ck.poseDim) +
                                               " pose values per frame, the dataset gives " + std::to_string(data.poseDim));
    std::map<std::string, MetricsAggregator> byCategory;
    std::map<int, torch::Tensor> predictedBetas;  // by mesh, with predicted_betas
    std::map<std::string, int> sequences;
    std::vector<std::string> order;
    for (const auto& seq : data.sequences) {
      const MeshFeatures& mesh = data.meshes[size_t(seq.mesh)];
      SequenceMetrics metrics(mesh.rest, mc.window);
      bool firstOfCategory = !sequences.count(seq.category);
      if (firstOfCategory) order.push_back(seq.category);
      AnimatedMesh pred;
      pred.F = mesh.rest.F;
      pred.label = name;
      torch::Tensor betas = seq.betas;
      if (run.predictedBetas) {  // once per mesh: beta' depends on the geometry alone
        torch::Tensor& predicted = predictedBetas[seq.mesh];
        if (!predicted.defined()) {
          torch::NoGradGuard noGrad;
          predicted = ck.model->predictBetas(mesh);
        }
        betas = predicted;
      }
      animate(ck.model, mesh, seq.poses, betas, seq.dt,
              [&](int64_t t, const Vertices& X) {
                Vertices gt = frameOf(seq.vertices, t);
                metrics.addFrame(X, gt);
                if (cfg.preview && firstOfCategory && t % previewEvery == 0) pred.frames.push_back(X);
              },
              name + " " + seq.name, progress);
      byCategory[seq.category].add(metrics.result());
      sequences[seq.category]++;
      if (cfg.preview && firstOfCategory) {
        auto& panels = previews[seq.category];
        if (panels.empty()) {
          AnimatedMesh gt;
          gt.F = mesh.rest.F;
          gt.label = "ground truth";
          for (int64_t t = 0; t < seq.frames(); t += previewEvery) gt.frames.push_back(frameOf(seq.vertices, t));
          panels.push_back(std::move(gt));
        }
        panels.push_back(std::move(pred));
      }
    }
    for (const auto& c : order) {
      MethodResult r;
      r.method = name;
      r.category = c;
      r.sequences = sequences[c];
      r.values = byCategory[c].result();
      r.frames = r.values.frames;
      out.results.push_back(r);
    }
  }
  out.files = writeResultTables(cfg.out, out.results);
  out.markdown = resultsMarkdown(out.results);
  if (cfg.preview) {
    for (auto& [category, panels] : previews) {
      AnimationStyle style;
      style.width = style.height = cfg.preview_size;
      AnimationRenderer renderer(panels, style);
      PreviewOptions po;
      po.outDir = (fs::path(cfg.out) / "preview" / category).string();
      po.pngFrames = false;
      po.contactSheet = cfg.preview_frames;
      po.gif = true;
      po.fps = 30.0 / previewEvery;
      po.progress = false;
      writePreviews(renderer, po);
      out.files.push_back((fs::path(po.outDir) / "contact_sheet.png").string());
    }
  }
  return out;
}

}  // namespace trj
