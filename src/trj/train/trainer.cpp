#include "trj/train/trainer.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <optional>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/progress.hpp"
#include "trj/render/plot.hpp"
#include "trj/train/batching.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/loss.hpp"
#include "trj/train/optimizer.hpp"
#include "trj/train/prepared_data.hpp"
#include "trj/train/run_files.hpp"
#include "trj/train/validation.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

std::atomic<bool> g_interrupt{false};
extern "C" void onSigint(int) { g_interrupt = true; }

}  // namespace

nlohmann::json trainResultToJson(const TrainResult& r) {
  return {{"steps", r.steps}, {"epochs", r.epochs}, {"seconds", r.seconds},
          {"first_epoch_vertex_loss", r.firstEpochVertexLoss}, {"last_epoch_vertex_loss", r.lastEpochVertexLoss},
          {"early_stopped", r.earlyStopped}, {"interrupted", r.interrupted}, {"run_dir", r.runDir}};
}

TrainResult trainResultFromJson(const nlohmann::json& j, const std::string& origin) {
  TrainResult r;
  try {
    r.steps = j.at("steps").get<int64_t>();
    r.epochs = j.at("epochs").get<int>();
    r.seconds = j.at("seconds").get<double>();
    r.firstEpochVertexLoss = j.at("first_epoch_vertex_loss").get<double>();
    r.lastEpochVertexLoss = j.at("last_epoch_vertex_loss").get<double>();
    r.earlyStopped = j.at("early_stopped").get<bool>();
    r.interrupted = j.at("interrupted").get<bool>();
    r.runDir = j.at("run_dir").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin, std::string("not a training result: ") + e.what());
  }
  return r;
}

TrainResult train(const TrainConfig& cfg, const TrainOptions& opts) {
  TrainResult result;
  result.runDir = opts.runDir;
  const RunFiles run(opts.runDir);
  std::error_code ec;
  const bool resuming = openRunFolder(run, opts.resume, opts.overwrite);
  if (!cfg.init_from.empty() && !resuming && !fs::is_regular_file(cfg.init_from, ec))
    throw InputError(cfg.init_from, "no such checkpoint (key 'init_from')");

  // Data.
  Dataset dataset = openDataset(cfg.data.dataset);
  std::vector<int> indices = selectTrainingSequences(dataset, cfg.data);
  const ModelConfig& mc = cfg.model;
  PreparedData data = prepareSequences(dataset, indices, mc, cfg.wks_cache, mc.method != Method::vertex_ode, opts.progress);
  // Held-out sequences for validation (train.validation), ground truth positions only.
  const bool validating = cfg.validation.every > 0;
  PreparedData valData;
  if (validating) {
    DataConfig vd = cfg.data;
    vd.split = cfg.validation.split;
    vd.max_sequences = cfg.validation.max_sequences;
    valData = prepareSequences(dataset, selectTrainingSequences(dataset, vd), mc, cfg.wks_cache, false, opts.progress);
  }

  // Model and optimizer.
  torch::manual_seed(uint64_t(cfg.seed));
  TrjModel model(mc, data.poseDim);
  if (!cfg.init_from.empty() && !resuming) {
    std::vector<std::string> copied = warmStart(model, cfg.init_from, mc.pose);
    spdlog::info("warm start: {} tensors (of {} parameters and buffers) from {}", copied.size(),
                 model->named_parameters().size() + model->named_buffers().size(), cfg.init_from);
  }
  model->train();
  std::unique_ptr<torch::optim::Adam> optimizer = makeOptimizer(trainableParameters(model, cfg.freeze, cfg.optim), cfg.optim);

  // Checkpoints: a new run folder, or the state of the one resumed.
  const nlohmann::json resolved = configToJson(cfg);
  const nlohmann::json meta = checkpointMeta(resolved, data, dataset);
  TrainingState st;
  SequenceState carried;
  if (resuming) {
    resumeTrainingCheckpoint(run.latest, model, *optimizer, resolved, st, carried);
    result.firstEpochVertexLoss = st.firstEpochVertex;
    spdlog::info("resuming {} at step {} (epoch {})", opts.runDir, st.step, st.cursor.epoch + 1);
  } else {
    fs::create_directories(fs::path(run.folder) / "checkpoints", ec);
    if (ec) throw RuntimeFailure(opts.runDir + ": cannot create run folder: " + ec.message());
    writeFileAtomic(run.config, resolved.dump(2) + "\n");
  }
  auto checkpoint = [&](const std::string& path) {
    st.firstEpochVertex = result.firstEpochVertexLoss;
    saveTrainingCheckpoint(path, model, *optimizer, meta, st, st.elapsedBefore + result.seconds, carried);
  };

  int64_t totalSteps = int64_t(cfg.epochs) * stepsPerEpoch(data, mc.window, cfg.bptt_windows);
  if (cfg.max_steps > 0) totalSteps = std::min(totalSteps, cfg.max_steps);
  Progress progress("train", totalSteps, "steps", opts.progress);
  progress.tick(std::min(st.step, totalSteps));

  MetricsLog metrics(run.metrics, resuming, st.step);
  std::optional<MetricsLog> validationLog;  // only when validating: no validation.jsonl otherwise
  if (validating) validationLog.emplace(run.validation, resuming, st.step);
  auto previousHandler = std::signal(SIGINT, onSigint);
  g_interrupt = false;
  auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const std::string stopped = "; training stopped, the last good checkpoint is " + run.latest;
  bool stop = cfg.max_steps > 0 && st.step >= cfg.max_steps;

  // The betas a training window is fed: the body's, or with beta_noise / beta_dropout
  // perturbed (draws from the seeded generator, saved in checkpoints; none when off).
  auto trainingBetas = [&](const torch::Tensor& betas) {
    if (cfg.beta_dropout > 0 && torch::rand({1}).item<double>() < cfg.beta_dropout) return torch::zeros_like(betas);
    if (cfg.beta_noise > 0) return betas + float(cfg.beta_noise) * torch::randn_like(betas);
    return betas;
  };

  while (!stop && st.cursor.epoch < cfg.epochs) {
    std::vector<int> order = epochOrder(int(data.sequences.size()), cfg.seed, st.cursor.epoch);
    // One optimizer step per bptt_windows windows of a sequence (default: per window),
    // from the mean of their losses; the carried state is cut after each step.
    std::vector<WindowLoss> group;  // the windows since the last step
    while (st.cursor.sequence < int(order.size()) && !stop) {
      const Window w = windowAt(data, order, st.cursor, mc.window);
      if (w.startsSequence()) carried = model->startSequence(*w.mesh);
      if (group.empty()) {
        optimizer->zero_grad();
        scheduleStep(*optimizer, cfg.optim, st.step, totalSteps);
      }
      WindowOutput out;
      try {
        out = model->forwardWindow(*w.mesh, w.sequence->poses.narrow(0, w.first, w.frames),
                                   trainingBetas(w.sequence->betas), w.sequence->dt, carried);
      } catch (const RuntimeFailure& e) {  // e.g. the solve saw non-finite Jacobians
        throw RuntimeFailure("non-finite values at step " + std::to_string(st.step + 1) + " (sequence " +
                             w.sequence->name + "): " + e.what() + stopped);
      }
      group.push_back(windowLoss(model, w, out, cfg));
      const double windowValue = group.back().total.item<double>();
      if (!std::isfinite(windowValue))
        throw RuntimeFailure("non-finite loss at step " + std::to_string(st.step + 1) + " (sequence " + w.sequence->name +
                             ")" + stopped);
      advance(st.cursor, w);
      st.epochVertex += group.back().vertex.item<double>();
      st.epochTotal += windowValue;
      ++st.epochWindows;
      if (int(group.size()) < cfg.bptt_windows && !w.endsSequence()) continue;

      const WindowLoss loss = meanLoss(group);
      group.clear();
      optimizerStep(model, *optimizer, cfg.optim, loss.total, st.step + 1, w.sequence->name, stopped);
      carried.detach();
      ++st.step;
      result.seconds = seconds();
      if (st.step % cfg.log_every == 0)
        metrics.write(st.step, st.cursor.epoch + 1, loss.total.item<double>(), loss, currentLr(*optimizer),
                      st.elapsedBefore + result.seconds);
      char note[64];
      std::snprintf(note, sizeof note, "vertex %.3g", loss.vertex.item<double>());
      progress.tick(1, note);
      if (validating && st.step % cfg.validation.every == 0) {
        // Model selection on held-out bodies: best.pt is the lowest validation loss.
        const double v = validationLoss(model, valData, mc.window);
        validationLog->write({{"step", st.step}, {"val_vertex", v}});
        if (v < st.bestValidation) {
          st.bestValidation = v;
          st.validationBad = 0;
          checkpoint(run.best);
        } else if (++st.validationBad >= cfg.validation.patience && cfg.validation.patience > 0) {
          spdlog::info("validation: no new best in {} validations, stopping at step {}", st.validationBad, st.step);
          stop = result.earlyStopped = true;
        }
      }
      if (cfg.max_steps > 0 && st.step >= cfg.max_steps) stop = true;
      if (g_interrupt) stop = result.interrupted = true;
      if (stop || st.step % cfg.checkpoint_every == 0) checkpoint(run.latest);
    }
    if (st.cursor.sequence >= int(order.size())) {
      // Epoch complete. The schedule and best.pt follow the epoch's mean vertex
      // loss, as the release's ReduceLROnPlateau does: L_beta (a handful of
      // subjects, noisy and larger than the rest) must not decide when posing's
      // learning rate drops.
      const double meanVertex = st.epochVertex / std::max<int64_t>(1, st.epochWindows);
      const double meanTotal = st.epochTotal / std::max<int64_t>(1, st.epochWindows);
      if (st.cursor.epoch == 0 || result.firstEpochVertexLoss == 0) result.firstEpochVertexLoss = meanVertex;
      result.lastEpochVertexLoss = meanVertex;
      spdlog::debug("epoch {}: mean loss {:.4g}, vertex {:.4g}", st.cursor.epoch + 1, meanTotal, meanVertex);
      scheduleEpoch(*optimizer, cfg.optim, meanVertex, st.plateauBest, st.plateauBad);
      ++st.cursor.epoch;
      st.cursor.sequence = 0;
      st.epochVertex = st.epochTotal = 0;
      st.epochWindows = 0;
      result.epochs = st.cursor.epoch;
      const bool improved = meanVertex < st.bestLoss && cfg.optim.schedule != "cosine" && !validating;
      if (improved) st.bestLoss = meanVertex;
      checkpoint(run.latest);
      if (improved) checkpoint(run.best);
      if (cfg.early_stop_vertex_loss > 0 && meanVertex < cfg.early_stop_vertex_loss) {
        result.earlyStopped = true;
        stop = true;
      }
    }
  }
  // With a schedule that anneals to the end, the last model is the one trained for.
  if (!result.interrupted && cfg.optim.schedule == "cosine" && st.step > 0 && !validating) checkpoint(run.best);
  progress.finish();
  std::signal(SIGINT, previousHandler);
  metrics.close();
  if (validationLog) validationLog->close();
  result.steps = st.step;
  result.epochs = st.cursor.epoch;
  if (!fs::exists(run.best, ec) && fs::exists(run.latest, ec)) fs::copy_file(run.latest, run.best, ec);
  if (opts.plot) {
    try {
      plotMetricsLog(run.metrics, (fs::path(run.folder) / "loss.png").string());
      if (validating) plotMetricsLog(run.validation, (fs::path(run.folder) / "validation.png").string());
    } catch (const Error& e) {
      spdlog::warn("loss curve not written: {}", e.what());
    }
  }
  return result;
}

}  // namespace trj
