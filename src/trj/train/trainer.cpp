#include "trj/train/trainer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <optional>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/progress.hpp"
#include "trj/dist/data_parallel.hpp"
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
          {"partial_epoch_windows", r.partialEpochWindows}, {"partial_epoch_vertex_loss", r.partialEpochVertexLoss},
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
    r.partialEpochWindows = j.value("partial_epoch_windows", int64_t(0));  // absent in results before they existed
    r.partialEpochVertexLoss = j.value("partial_epoch_vertex_loss", 0.0);
    r.earlyStopped = j.at("early_stopped").get<bool>();
    r.interrupted = j.at("interrupted").get<bool>();
    r.runDir = j.at("run_dir").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin, std::string("not a training result: ") + e.what());
  }
  return r;
}

std::string describeVertexLoss(const TrainResult& r) {
  char buf[160];
  std::string out;
  if (r.epochs >= 2) {
    std::snprintf(buf, sizeof buf, "mean vertex loss first epoch %.4g, last epoch %.4g", r.firstEpochVertexLoss,
                  r.lastEpochVertexLoss);
    out = buf;
  } else if (r.epochs == 1) {
    std::snprintf(buf, sizeof buf, "mean vertex loss of its one epoch %.4g", r.firstEpochVertexLoss);
    out = buf;
  }
  if (r.partialEpochWindows > 0) {
    std::snprintf(buf, sizeof buf, "%s%.4g over the %lld window%s of epoch %d (unfinished)",
                  out.empty() ? "mean vertex loss " : "; ", r.partialEpochVertexLoss,
                  static_cast<long long>(r.partialEpochWindows), r.partialEpochWindows == 1 ? "" : "s", r.epochs + 1);
    out += buf;
  }
  return out.empty() ? "no step trained" : out;
}

namespace {

// The generator's seed for window `k` of lane `lane` in step `step` of a batched run:
// the draws (attention dropout, beta noise) then do not depend on which rank trains
// the lane, nor on how many lanes a rank has.
uint64_t laneSeed(int64_t seed, int64_t step, int lane, int k) {
  uint64_t x = uint64_t(seed) * 0x9E3779B97F4A7C15ull ^ uint64_t(step) * 0xBF58476D1CE4E5B9ull ^
               uint64_t(lane) * 0x94D049BB133111EBull ^ uint64_t(k) * 0xD6E8FEB86659FD93ull;
  x ^= x >> 31;
  x *= 0xBF58476D1CE4E5B9ull;
  return x ^ (x >> 29);
}

uint64_t hashText(const std::string& text) {  // FNV-1a
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

// The parts of one optimizer step, summed over its windows (on this rank, then over
// the ranks): the losses for the log and the epoch's means, and the flags every rank
// must agree on before it applies the step.
struct StepSums {
  double total = 0, vertex = 0, jacobian = 0, beta = 0;
  double nonFinite = 0;  ///< windows whose loss (or forward pass) was not finite
  double interrupt = 0;  ///< ranks that saw SIGINT
  std::vector<double> pack() const { return {total, vertex, jacobian, beta, nonFinite, interrupt}; }
  static StepSums unpack(const std::vector<double>& v) { return {v[0], v[1], v[2], v[3], v[4], v[5]}; }
};

}  // namespace

TrainResult train(const TrainConfig& cfg, const TrainOptions& opts) {
  TrainResult result;
  result.runDir = opts.runDir;
  const RunFiles run(opts.runDir);
  std::error_code ec;
  const DistEnv& dist = opts.dist;
  const int lanes = cfg.batch_sequences, rank = dist.rank, ranks = dist.worldSize;
  const bool leader = rank == 0;  // writes the run folder, logs, plots
  if (lanes < ranks)
    throw InputError("key 'batch_sequences'", std::to_string(lanes) + " sequences a step cannot be shared by " +
                                                  std::to_string(ranks) + " ranks (WORLD_SIZE): set it to at least " +
                                                  std::to_string(ranks));
  const nlohmann::json resolved = configToJson(cfg);
  std::unique_ptr<DataParallel> dp;
  if (dist.distributed()) {
    dp = std::make_unique<DataParallel>(
        dist, std::chrono::milliseconds(int64_t(cfg.distributed.timeout_seconds * 1000)));
    dp->checkSame("training config", hashText(resolved.dump()));
    spdlog::info("rank {} of {}: lanes {} mod {} of {}", rank, ranks, rank, ranks, lanes);
  }
  bool resuming = opts.resume;
  std::string folderError;  // rank 0's, told to the others so that they stop too
  ExitCode folderCode = ExitCode::ok;
  if (leader) {
    try {
      resuming = openRunFolder(run, opts.resume, opts.overwrite);
    } catch (const Error& e) {  // bad input, or a run there that may not be replaced
      if (!dp) throw;
      folderError = e.what();
      folderCode = e.code();
    }
  } else if (opts.resume && !fs::exists(run.latest, ec)) {
    throw InputError(run.latest, "nothing to resume on rank " + std::to_string(rank) +
                                     " (every rank reads the run folder: a shared file system, or a copy)");
  }
  // Only rank 0 opens the folder: the sum is its exit code, which every rank exits with.
  if (const double code = dp ? dp->sum(double(int(folderCode))) : 0.0; code > 0) {
    if (leader) throw Error(folderCode, folderError);
    throw Error(ExitCode(int(code)), "rank 0: stopped: it could not use the run folder " + opts.runDir +
                                         " (its own error says why)");
  }
  if (!cfg.init_from.empty() && !resuming && !fs::is_regular_file(cfg.init_from, ec))
    throw InputError(cfg.init_from, "no such checkpoint (key 'init_from')");
  const bool showProgress = opts.progress && leader;

  // Data.
  Dataset dataset = openDataset(cfg.data.dataset);
  std::vector<int> indices = selectTrainingSequences(dataset, cfg.data);
  const ModelConfig& mc = cfg.model;
  PreparedData data = prepareSequences(dataset, indices, mc, cfg.wks_cache, mc.method != Method::vertex_ode, showProgress);
  // Held-out sequences for validation (train.validation), ground truth positions only.
  const bool validating = cfg.validation.every > 0;
  PreparedData valData;
  if (validating) {
    DataConfig vd = cfg.data;
    vd.split = cfg.validation.split;
    vd.max_sequences = cfg.validation.max_sequences;
    valData = prepareSequences(dataset, selectTrainingSequences(dataset, vd), mc, cfg.wks_cache, false, showProgress);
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
  std::vector<torch::Tensor> parameters;  // what the ranks sum gradients of, in one order
  for (const auto& group : optimizer->param_groups())
    for (const auto& p : group.params()) parameters.push_back(p);

  // Checkpoints: a new run folder, or the state of the one resumed.
  const nlohmann::json meta = checkpointMeta(resolved, data, dataset);
  TrainingState st;
  st.lanes.resize(size_t(lanes));
  for (int j = 0; j < lanes; ++j) st.lanes[size_t(j)].sequence = j;
  std::vector<SequenceState> carried(static_cast<size_t>(lanes), SequenceState{});
  if (resuming) {
    resumeTrainingCheckpoint(run.latest, model, *optimizer, resolved, st, carried);
    result.firstEpochVertexLoss = st.firstEpochVertex;
    if (leader) spdlog::info("resuming {} at step {} (epoch {})", opts.runDir, st.step, st.epoch + 1);
  } else if (leader) {
    fs::create_directories(fs::path(run.folder) / "checkpoints", ec);
    if (ec) throw RuntimeFailure(opts.runDir + ": cannot create run folder: " + ec.message());
    writeFileAtomic(run.config, resolved.dump(2) + "\n");
  }
  // Every rank starts from rank 0's parameters (a warm start read on each rank, or
  // a resume, gives the same; this makes sure).
  if (dp) dp->broadcast(parameters);
  auto owns = [&](int lane) { return lane % ranks == rank; };
  auto checkpoint = [&](const std::string& path) {
    // Rank 0 writes the lanes' carried states: each lane's owner sends its own.
    if (dp) {
      for (int j = 0; j < lanes; ++j) {
        const int owner = j % ranks;
        if (owner == 0 || st.lanes[size_t(j)].window == 0) continue;  // rank 0's own, or nothing carried
        SequenceState& c = carried[size_t(j)];
        for (torch::Tensor* part : {&c.residual, &c.previous, &c.position}) {
          // Shape first (rank 0 may not have trained this lane), then the values.
          torch::Tensor shape = torch::full({4}, -1, torch::kLong);
          if (rank == owner && part->defined())
            for (int64_t d = 0; d < part->dim(); ++d) shape[d] = part->size(d);
          dp->broadcast({shape}, owner);
          std::vector<int64_t> dims;
          for (int64_t d = 0; d < 4 && shape[d].item<int64_t>() >= 0; ++d) dims.push_back(shape[d].item<int64_t>());
          if (dims.empty()) continue;
          if (rank != owner) *part = torch::empty(dims, torch::kFloat);
          dp->broadcast({*part}, owner);
        }
      }
    }
    st.firstEpochVertex = result.firstEpochVertexLoss;
    if (leader) saveTrainingCheckpoint(path, model, *optimizer, meta, st, st.elapsedBefore + result.seconds, carried);
  };

  // Steps: per epoch the most any lane takes (a lane whose sequences run out idles
  // until the epoch ends).
  int64_t totalSteps = int64_t(cfg.epochs) * stepsPerEpoch(data, mc.window, cfg.bptt_windows);
  if (lanes > 1) {
    // Exact for the first 10,000 epochs (every rank computes the same), then their mean.
    constexpr int kExactEpochs = 10000;
    totalSteps = 0;
    int e = 0;
    for (; e < std::min(cfg.epochs, kExactEpochs) && (cfg.max_steps == 0 || totalSteps < cfg.max_steps); ++e)
      totalSteps += stepsInEpoch(data, epochOrder(int(data.sequences.size()), cfg.seed, e), mc.window,
                                 cfg.bptt_windows, lanes);
    if (e == kExactEpochs && cfg.epochs > kExactEpochs) totalSteps = totalSteps / e * cfg.epochs;
  }
  if (cfg.max_steps > 0) totalSteps = std::min(totalSteps, cfg.max_steps);
  Progress progress("train", totalSteps, "steps", showProgress);
  progress.tick(std::min(st.step, totalSteps));

  std::optional<MetricsLog> metrics, validationLog;  // rank 0's; validation.jsonl only when validating
  if (leader) metrics.emplace(run.metrics, resuming, st.step);
  if (leader && validating) validationLog.emplace(run.validation, resuming, st.step);
  auto previousHandler = std::signal(SIGINT, onSigint);
  g_interrupt = false;
  auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const std::string stopped = "; training stopped, the last good checkpoint is " + run.latest;
  bool stop = (cfg.max_steps > 0 && st.step >= cfg.max_steps) || st.earlyStopped;  // a finished run resumed
  result.earlyStopped = st.earlyStopped;
  AllReduceStats network;  // over the run, for the log
  int64_t networkSteps = 0;

  // The betas a training window is fed: the body's, or with beta_noise / beta_dropout
  // perturbed (draws from the seeded generator, saved in checkpoints; none when off).
  auto trainingBetas = [&](const torch::Tensor& betas) {
    if (cfg.beta_dropout > 0 && torch::rand({1}).item<double>() < cfg.beta_dropout) return torch::zeros_like(betas);
    if (cfg.beta_noise > 0) return betas + float(cfg.beta_noise) * torch::randn_like(betas);
    return betas;
  };

  while (!stop && st.epoch < cfg.epochs) {
    std::vector<int> order = epochOrder(int(data.sequences.size()), cfg.seed, st.epoch);
    // One optimizer step per bptt_windows windows of each lane's sequence (default:
    // per window), from the mean of all their losses; the carried state is cut after
    // each step.
    for (;;) {
      int stepWindows = 0;  // every lane's, on every rank
      std::vector<int> laneWindows(static_cast<size_t>(lanes), 0);
      for (int j = 0; j < lanes; ++j)
        stepWindows += laneWindows[size_t(j)] =
            windowsInStep(data, order, st.lanes[size_t(j)], mc.window, cfg.bptt_windows);
      if (stepWindows == 0 || stop) break;
      optimizer->zero_grad();
      scheduleStep(*optimizer, cfg.optim, st.step, totalSteps);
      StepSums sums;
      std::string failure;    // this rank's first non-finite window
      std::string sequences;  // this rank's sequences of the step, for error messages
      for (int j = 0; j < lanes; ++j) {
        // Every rank moves every lane's cursor; only the lane's owner trains it.
        torch::Tensor laneTotal;
        for (int k = 0; k < laneWindows[size_t(j)]; ++k) {
          BatchCursor& cursor = st.lanes[size_t(j)];
          const Window w = windowAt(data, order, cursor, mc.window);
          advance(cursor, w, lanes);
          if (!owns(j) || !failure.empty()) continue;
          if (k == 0) sequences += (sequences.empty() ? "" : ", ") + w.sequence->name;
          if (w.startsSequence()) carried[size_t(j)] = model->startSequence(*w.mesh);
          if (lanes > 1) torch::manual_seed(laneSeed(cfg.seed, st.step, j, k));
          try {
            WindowOutput out = model->forwardWindow(*w.mesh, w.sequence->poses.narrow(0, w.first, w.frames),
                                                    trainingBetas(w.sequence->betas), w.sequence->dt,
                                                    carried[size_t(j)]);
            const WindowLoss loss = windowLoss(model, w, out, cfg);
            const double value = loss.total.item<double>();
            if (!std::isfinite(value)) {
              failure = "non-finite loss at step " + std::to_string(st.step + 1) + " (sequence " + w.sequence->name + ")";
              continue;
            }
            laneTotal = laneTotal.defined() ? laneTotal + loss.total : loss.total;
            sums.total += value;
            sums.vertex += loss.vertex.item<double>();
            sums.jacobian += loss.jacobian.item<double>();
            sums.beta += loss.beta.item<double>();
          } catch (const RuntimeFailure& e) {  // e.g. the solve saw non-finite Jacobians
            failure = "non-finite values at step " + std::to_string(st.step + 1) + " (sequence " + w.sequence->name +
                      "): " + e.what();
          }
        }
        // The lane's share of the step's mean: its graph is freed before the next lane's.
        if (failure.empty() && laneTotal.defined()) laneTotal.div(double(stepWindows)).backward();
        if (owns(j)) carried[size_t(j)].detach();
      }
      if (!failure.empty()) sums.nonFinite = 1;
      if (g_interrupt) sums.interrupt = 1;
      if (dp) {
        sums = StepSums::unpack(dp->sum(sums.pack()));
        if (sums.nonFinite > 0) {
          if (failure.empty()) failure = "non-finite loss at step " + std::to_string(st.step + 1) + " on another rank";
          throw RuntimeFailure(failure + stopped);
        }
        const AllReduceStats s = dp->sumGradients(parameters, int64_t(cfg.distributed.bucket_mib * (1 << 20)));
        network.bytes += s.bytes, network.calls += s.calls, network.seconds += s.seconds;
        ++networkSteps;
      } else if (!failure.empty()) {
        throw RuntimeFailure(failure + stopped);
      }
      applyGradients(model, *optimizer, cfg.optim, st.step + 1, sequences, stopped);
      st.epochVertex += sums.vertex;
      st.epochTotal += sums.total;
      st.epochWindows += stepWindows;
      ++st.step;
      result.seconds = seconds();
      const double n = double(stepWindows);
      if (leader && st.step % cfg.log_every == 0)
        metrics->write(st.step, st.epoch + 1, sums.total / n, sums.vertex / n, sums.jacobian / n, sums.beta / n,
                       currentLr(*optimizer), st.elapsedBefore + result.seconds);
      char note[64];
      std::snprintf(note, sizeof note, "vertex %.3g", sums.vertex / n);
      progress.tick(1, note);
      if (validating && st.step % cfg.validation.every == 0) {
        // Model selection on held-out bodies: best.pt is the lowest validation loss
        // (each rank validates its share of the sequences).
        ValidationSums vs = validationSums(model, valData, mc.window, rank, ranks);
        if (dp) {
          const std::vector<double> both = dp->sum({vs.sum, double(vs.windows)});
          vs = {both[0], int64_t(both[1])};
        }
        const double v = vs.windows ? vs.sum / double(vs.windows) : 0.0;
        if (leader) validationLog->write({{"step", st.step}, {"val_vertex", v}});
        if (v < st.bestValidation) {
          st.bestValidation = v;
          st.validationBad = 0;
          checkpoint(run.best);
        } else if (++st.validationBad >= cfg.validation.patience && cfg.validation.patience > 0) {
          if (leader) spdlog::info("validation: no new best in {} validations, stopping at step {}", st.validationBad, st.step);
          stop = result.earlyStopped = st.earlyStopped = true;
        }
      }
      if (cfg.max_steps > 0 && st.step >= cfg.max_steps) stop = true;
      if (sums.interrupt > 0) stop = result.interrupted = true;
      if (stop || st.step % cfg.checkpoint_every == 0) checkpoint(run.latest);
    }
    if (std::all_of(st.lanes.begin(), st.lanes.end(),
                    [&](const BatchCursor& c) { return c.sequence >= int(order.size()); })) {
      // Epoch complete. The schedule and best.pt follow the epoch's mean vertex
      // loss, as the release's ReduceLROnPlateau does: L_beta (a handful of
      // subjects, noisy and larger than the rest) must not decide when posing's
      // learning rate drops.
      const double meanVertex = st.epochVertex / std::max<int64_t>(1, st.epochWindows);
      const double meanTotal = st.epochTotal / std::max<int64_t>(1, st.epochWindows);
      if (st.epoch == 0 || result.firstEpochVertexLoss == 0) result.firstEpochVertexLoss = meanVertex;
      result.lastEpochVertexLoss = meanVertex;
      spdlog::debug("epoch {}: mean loss {:.4g}, vertex {:.4g}", st.epoch + 1, meanTotal, meanVertex);
      scheduleEpoch(*optimizer, cfg.optim, meanVertex, st.plateauBest, st.plateauBad);
      ++st.epoch;
      for (int j = 0; j < lanes; ++j) st.lanes[size_t(j)] = BatchCursor{j, 0};
      st.epochVertex = st.epochTotal = 0;
      st.epochWindows = 0;
      result.epochs = st.epoch;
      const bool improved = meanVertex < st.bestLoss && cfg.optim.schedule != "cosine" && !validating;
      if (improved) st.bestLoss = meanVertex;
      // Decided before the checkpoints, which record it: resuming trains no more.
      if (cfg.early_stop_vertex_loss > 0 && meanVertex < cfg.early_stop_vertex_loss)
        stop = result.earlyStopped = st.earlyStopped = true;
      // best.pt first: a process killed between the two resumes from the previous
      // latest.pt and writes this best.pt again; the other order would lose it.
      if (improved) checkpoint(run.best);
      checkpoint(run.latest);
    }
  }
  // With a schedule that anneals to the end, the last model is the one trained for.
  if (!result.interrupted && cfg.optim.schedule == "cosine" && st.step > 0 && !validating) checkpoint(run.best);
  progress.finish();
  std::signal(SIGINT, previousHandler);
  if (dp && networkSteps > 0)
    spdlog::info("rank {}: all-reduce of the gradients {:.2f} MB in {:.1f} calls, {:.1f} ms a step (mean of {} steps)",
                 rank, double(network.bytes) / networkSteps / 1e6, double(network.calls) / networkSteps,
                 1e3 * network.seconds / networkSteps, networkSteps);
  if (dp) dp->barrier();  // rank 0's last checkpoint is written before any rank reports success
  if (metrics) metrics->close();
  if (validationLog) validationLog->close();
  result.steps = st.step;
  result.epochs = st.epoch;
  result.partialEpochWindows = st.epochWindows;
  result.partialEpochVertexLoss = st.epochWindows > 0 ? st.epochVertex / double(st.epochWindows) : 0.0;
  if (!leader) return result;
  if (!fs::exists(run.best, ec) && fs::exists(run.latest, ec)) writeFileAtomic(run.best, readFile(run.latest));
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
