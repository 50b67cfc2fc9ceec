#include "trj/train/trainer.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/progress.hpp"
#include "trj/render/plot.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/prepared_data.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

std::atomic<bool> g_interrupt{false};
extern "C" void onSigint(int) { g_interrupt = true; }

// The order sequences are walked in during `epoch`: a permutation derived from
// the seed and the epoch, so resuming needs no generator state for it.
std::vector<int> epochOrder(int count, int64_t seed, int epoch) {
  std::vector<int> order(static_cast<size_t>(count));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(uint64_t(seed) * 1000003ull + uint64_t(epoch));
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

torch::Tensor rngState() { return at::detail::getDefaultCPUGenerator().get_state(); }
void setRngState(const torch::Tensor& s) {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(s);
}

double currentLr(torch::optim::Optimizer& opt) {
  return static_cast<torch::optim::AdamOptions&>(opt.param_groups()[0].options()).lr();
}
void setLr(torch::optim::Optimizer& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

// All parameters (or all their gradients) finite.
bool finiteTensors(TrjModel& model, bool gradients) {
  for (const auto& p : model->parameters()) {
    const torch::Tensor& t = gradients ? p.grad() : p;
    if (t.defined() && !torch::isfinite(t).all().item<bool>()) return false;
  }
  return true;
}

// Drop metrics lines past `step` (left by a run that stopped after logging but
// before its next checkpoint), so a resumed log has each step once.
void truncateMetrics(const std::string& path, int64_t step) {
  std::ifstream in(path);
  if (!in) return;
  std::string kept, line;
  while (std::getline(in, line)) {
    try {
      auto j = nlohmann::json::parse(line);
      if (j.value("step", int64_t(0)) <= step) kept += line + "\n";
    } catch (const nlohmann::json::exception&) {
      // a torn last line from a crash: drop it
    }
  }
  writeFileAtomic(path, kept);
}

// The parameters to optimise: all but those whose name starts with a `freeze`
// prefix, which stop requiring gradients. InputError for a prefix that matches
// nothing or a model left with nothing to train.
std::vector<torch::Tensor> trainableParameters(TrjModel& model, const std::vector<std::string>& freeze) {
  std::vector<torch::Tensor> trained;
  std::vector<bool> used(freeze.size(), false);
  for (auto& item : model->named_parameters()) {
    bool frozen = false;
    for (size_t i = 0; i < freeze.size(); ++i)
      if (item.key().rfind(freeze[i], 0) == 0) frozen = used[i] = true;
    item.value().set_requires_grad(!frozen);
    if (!frozen) trained.push_back(item.value());
  }
  for (size_t i = 0; i < freeze.size(); ++i)
    if (!used[i]) throw InputError("train config", "key 'freeze': no parameter name starts with '" + freeze[i] + "'");
  if (trained.empty()) throw InputError("train config", "key 'freeze' leaves no parameter to train");
  return trained;
}

}  // namespace

TrainResult train(const TrainConfig& cfg, const TrainOptions& opts) {
  TrainResult result;
  result.runDir = opts.runDir;
  const fs::path run(opts.runDir);
  const std::string latest = (run / "checkpoints" / "latest.pt").string();
  const std::string best = (run / "checkpoints" / "best.pt").string();
  const std::string metricsPath = (run / "metrics.jsonl").string();
  std::error_code ec;
  bool resuming = opts.resume && fs::exists(latest, ec);
  if (opts.resume && !resuming) throw InputError(latest, "nothing to resume (no checkpoint in the run folder)");
  if (!opts.resume && fs::exists(run / "config.json", ec)) {
    if (!opts.overwrite)
      throw InputError(opts.runDir, "run folder already holds a run (use --resume to continue it, "
                                    "--overwrite to replace it, or another --out)");
    fs::remove_all(run / "checkpoints", ec);
    fs::remove(metricsPath, ec);
  }

  if (!cfg.init_from.empty() && !resuming && !fs::is_regular_file(cfg.init_from, ec))
    throw InputError(cfg.init_from, "no such checkpoint (key 'init_from')");

  // Data.
  Dataset dataset = openDataset(cfg.data.dataset);
  std::vector<int> indices;
  for (int i : dataset.select(cfg.data.split)) {
    const auto& cats = cfg.data.categories;
    if (cats.empty() || std::find(cats.begin(), cats.end(), dataset.sequences[size_t(i)].category) != cats.end())
      indices.push_back(i);
  }
  if (cfg.data.max_sequences > 0 && int(indices.size()) > cfg.data.max_sequences) indices.resize(size_t(cfg.data.max_sequences));
  if (indices.empty())
    throw InputError(cfg.data.dataset, "no sequences in split '" + cfg.data.split + "' with the requested categories");
  const ModelConfig& mc = cfg.model;
  const bool jac = mc.method != "vertex_ode";
  PreparedData data = prepareSequences(dataset, indices, mc, cfg.wks_cache, jac, opts.progress);

  // Model and optimizer.
  torch::manual_seed(uint64_t(cfg.seed));
  TrjModel model(mc, data.poseDim);
  if (!cfg.init_from.empty() && !resuming) {
    std::vector<std::string> copied = warmStart(model, cfg.init_from);
    spdlog::info("warm start: {} tensors (of {} parameters and buffers) from {}", copied.size(),
                 model->named_parameters().size() + model->named_buffers().size(),
                 cfg.init_from);
  }
  model->train();
  torch::optim::Adam optimizer(trainableParameters(model, cfg.freeze),
                               torch::optim::AdamOptions(cfg.optim.lr).weight_decay(cfg.optim.weight_decay));

  // What inference needs to know about the training data: frame rate, the bodies'
  // mean extent (to normalise a target mesh) and the skeleton's rest joints.
  Eigen::RowVector3d bboxMin = Eigen::RowVector3d::Zero(), bboxMax = Eigen::RowVector3d::Zero();
  for (const auto& m : data.meshes) {
    bboxMin += m.rest.V.colwise().minCoeff();
    bboxMax += m.rest.V.colwise().maxCoeff();
  }
  bboxMin /= double(data.meshes.size());
  bboxMax /= double(data.meshes.size());
  nlohmann::json trainStats = {{"fps", 1.0 / data.sequences[0].dt},
                               {"bbox_min", {bboxMin[0], bboxMin[1], bboxMin[2]}},
                               {"bbox_max", {bboxMax[0], bboxMax[1], bboxMax[2]}},
                               {"height", bboxMax[1] - bboxMin[1]},
                               {"rest_joints", dataset.manifest.value("rest_joints", nlohmann::json::array())},
                               {"faces", data.meshes[0].numFaces()}};
  nlohmann::json resolved = configToJson(cfg);
  nlohmann::json meta = {{"format", "trj-checkpoint"}, {"version", 1}, {"config", resolved},
                         {"pose_dim", data.poseDim}, {"train_stats", trainStats}, {"skeleton", {{"names", dataset.skeleton.names},
                                                                  {"parents", dataset.skeleton.parents}}}};
  // Cursors and schedule state (all in meta, so a checkpoint resumes exactly).
  int epoch = 0, seqCursor = 0;
  int64_t step = 0, windowCursor = 0;
  double bestLoss = std::numeric_limits<double>::infinity(), plateauBest = bestLoss;
  int plateauBad = 0;
  double epochVertex = 0, epochTotal = 0;
  int64_t epochWindows = 0;
  double elapsedBefore = 0;
  SequenceState state;

  if (resuming) {
    LoadedCheckpoint c = loadCheckpoint(latest);
    // Parameters and optimizer state into the model built above.
    torch::serialize::InputArchive archive;
    archive.load_from(latest);
    torch::serialize::InputArchive ma, oa;
    archive.read("model", ma);
    model->load(ma);
    if (archive.try_read("optimizer", oa)) optimizer.load(oa);
    const auto& m = c.meta;
    if (m.at("config") != resolved) spdlog::warn("resuming with a config that differs from the checkpoint's");
    epoch = m.at("epoch");
    seqCursor = m.at("sequence_cursor");
    windowCursor = m.at("window_cursor");
    step = m.at("step");
    bestLoss = m.at("best_loss").is_null() ? bestLoss : m.at("best_loss").get<double>();
    plateauBest = m.at("plateau_best").is_null() ? plateauBest : m.at("plateau_best").get<double>();
    plateauBad = m.at("plateau_bad");
    epochVertex = m.at("epoch_vertex");
    epochTotal = m.at("epoch_total");
    epochWindows = m.at("epoch_windows");
    elapsedBefore = m.value("elapsed", 0.0);
    result.firstEpochVertexLoss = m.value("first_epoch_vertex", 0.0);
    setLr(optimizer, m.at("lr").get<double>());
    setRngState(c.tensors.at("rng"));
    if (c.tensors.count("state.residual")) state.residual = c.tensors.at("state.residual");
    if (c.tensors.count("state.previous")) state.previous = c.tensors.at("state.previous");
    if (c.tensors.count("state.position")) state.position = c.tensors.at("state.position");
    state.window = windowCursor;
    truncateMetrics(metricsPath, step);
    spdlog::info("resuming {} at step {} (epoch {})", opts.runDir, step, epoch + 1);
  } else {
    fs::create_directories(run / "checkpoints", ec);
    if (ec) throw RuntimeFailure(opts.runDir + ": cannot create run folder: " + ec.message());
    writeFileAtomic((run / "config.json").string(), resolved.dump(2) + "\n");
  }

  auto checkpoint = [&](const std::string& path) {
    nlohmann::json m = meta;
    auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    m["epoch"] = epoch;
    m["sequence_cursor"] = seqCursor;
    m["window_cursor"] = windowCursor;
    m["step"] = step;
    m["best_loss"] = num(bestLoss);
    m["plateau_best"] = num(plateauBest);
    m["plateau_bad"] = plateauBad;
    m["epoch_vertex"] = epochVertex;
    m["epoch_total"] = epochTotal;
    m["epoch_windows"] = epochWindows;
    m["lr"] = currentLr(optimizer);
    m["elapsed"] = elapsedBefore + result.seconds;
    m["first_epoch_vertex"] = result.firstEpochVertexLoss;
    std::map<std::string, torch::Tensor> t{{"rng", rngState()}};
    if (windowCursor > 0) {
      t["state.residual"] = state.residual;
      t["state.previous"] = state.previous;
      t["state.position"] = state.position;
    }
    saveCheckpoint(path, model, &optimizer, m, t);
  };

  // Windows per epoch, for the progress bar.
  int64_t windowsPerEpoch = 0;
  for (const auto& s : data.sequences) windowsPerEpoch += (s.frames() + mc.window - 1) / mc.window;
  int64_t totalSteps = int64_t(cfg.epochs) * windowsPerEpoch;
  if (cfg.max_steps > 0) totalSteps = std::min(totalSteps, cfg.max_steps);
  Progress progress("train", totalSteps, "steps", opts.progress);
  progress.tick(std::min(step, totalSteps));

  std::ofstream metrics(metricsPath, std::ios::app);
  auto previousHandler = std::signal(SIGINT, onSigint);
  g_interrupt = false;
  auto start = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  bool stop = cfg.max_steps > 0 && step >= cfg.max_steps;

  while (!stop && epoch < cfg.epochs) {
    std::vector<int> order = epochOrder(int(data.sequences.size()), cfg.seed, epoch);
    // One optimizer step per iteration; (seqCursor, windowCursor) is the next window.
    while (seqCursor < int(order.size()) && !stop) {
      const PreparedSequence& seq = data.sequences[size_t(order[size_t(seqCursor)])];
      const MeshFeatures& mesh = data.meshes[size_t(seq.mesh)];
      if (windowCursor == 0) state = model->startSequence(mesh);
      const int64_t T = seq.frames(), w0 = windowCursor * mc.window;
      const int64_t W = std::min<int64_t>(mc.window, T - w0);
      optimizer.zero_grad();
      if (cfg.optim.schedule == "cosine")  // from lr at step 0 to min_lr at the last step
        setLr(optimizer, cfg.optim.min_lr + (cfg.optim.lr - cfg.optim.min_lr) * 0.5 *
                                                (1 + std::cos(M_PI * double(step) / double(std::max<int64_t>(1, totalSteps)))));
      const std::string stopped = "; training stopped, the last good checkpoint is " + latest;
      WindowOutput out;
      try {
        out = model->forwardWindow(mesh, seq.poses.narrow(0, w0, W), seq.betas, seq.dt, state);
      } catch (const RuntimeFailure& e) {  // e.g. the solve saw non-finite Jacobians
        throw RuntimeFailure("non-finite values at step " + std::to_string(step + 1) + " (sequence " + seq.name +
                             "): " + e.what() + stopped);
      }
      torch::Tensor lv = (out.X - seq.vertices.narrow(0, w0, W)).pow(2).sum(-1).mean();
      torch::Tensor loss = lv;
      torch::Tensor lj = torch::zeros({}), lb = torch::zeros({});
      if (jac) {
        lj = (out.J - seq.jacobians.narrow(0, w0, W)).pow(2).sum(-1).mean();
        loss = loss + cfg.loss.alpha * lj;
      }
      if (mc.beta_predictor && cfg.loss.beta_weight > 0) {
        lb = (model->predictBetas(mesh) - fitLastDim(seq.betas, mc.beta_dims)).pow(2).mean();
        loss = loss + cfg.loss.beta_weight * lb;
      }
      double lossValue = loss.item<double>();
      if (!std::isfinite(lossValue))
        throw RuntimeFailure("non-finite loss at step " + std::to_string(step + 1) + " (sequence " + seq.name + ")" + stopped);
      loss.backward();
      if (!finiteTensors(model, true))
        throw RuntimeFailure("non-finite gradient at step " + std::to_string(step + 1) + " (sequence " + seq.name + ")" + stopped);
      if (cfg.optim.grad_clip > 0) torch::nn::utils::clip_grad_norm_(model->parameters(), cfg.optim.grad_clip);
      optimizer.step();
      if (!finiteTensors(model, false))  // never checkpoint a diverged model
        throw RuntimeFailure("non-finite parameters after step " + std::to_string(step + 1) + " (sequence " + seq.name +
                             ", learning rate too high?)" + stopped);
      state.detach();
      ++step;
      if (w0 + W >= T) {
        ++seqCursor;
        windowCursor = 0;
      } else {
        ++windowCursor;
      }
      double v = lv.item<double>();
      epochVertex += v;
      epochTotal += lossValue;
      ++epochWindows;
      result.seconds = seconds();
      if (step % cfg.log_every == 0) {
        nlohmann::json line = {{"step", step}, {"epoch", epoch + 1}, {"loss", lossValue}, {"vertex", v},
                               {"jacobian", lj.item<double>()}, {"beta", lb.item<double>()},
                               {"lr", currentLr(optimizer)}, {"time", elapsedBefore + result.seconds}};
        metrics << line.dump() << "\n" << std::flush;
      }
      char note[64];
      std::snprintf(note, sizeof note, "vertex %.3g", v);
      progress.tick(1, note);
      if (cfg.max_steps > 0 && step >= cfg.max_steps) stop = true;
      if (g_interrupt) stop = result.interrupted = true;
      if (stop || step % cfg.checkpoint_every == 0) checkpoint(latest);
    }
    if (seqCursor >= int(order.size())) {
      // Epoch complete.
      double meanVertex = epochVertex / std::max<int64_t>(1, epochWindows);
      double meanTotal = epochTotal / std::max<int64_t>(1, epochWindows);
      if (epoch == 0 || result.firstEpochVertexLoss == 0) result.firstEpochVertexLoss = meanVertex;
      result.lastEpochVertexLoss = meanVertex;
      spdlog::debug("epoch {}: mean loss {:.4g}, vertex {:.4g}", epoch + 1, meanTotal, meanVertex);
      // The schedule and best.pt follow the epoch's mean vertex loss, as the
      // release's ReduceLROnPlateau does: L_beta (a handful of subjects, noisy and
      // larger than the rest) must not decide when posing's learning rate drops.
      if (cfg.optim.schedule == "plateau") {
        if (meanVertex < plateauBest) {
          plateauBest = meanVertex;
          plateauBad = 0;
        } else if (++plateauBad > cfg.optim.plateau_patience) {
          setLr(optimizer, std::max(cfg.optim.min_lr, currentLr(optimizer) * cfg.optim.plateau_factor));
          plateauBad = 0;
        }
      }
      ++epoch;
      seqCursor = 0;
      epochVertex = epochTotal = 0;
      epochWindows = 0;
      result.epochs = epoch;
      bool improved = meanVertex < bestLoss && cfg.optim.schedule != "cosine";
      if (improved) bestLoss = meanVertex;
      checkpoint(latest);
      if (improved) checkpoint(best);
      if (cfg.early_stop_vertex_loss > 0 && meanVertex < cfg.early_stop_vertex_loss) {
        result.earlyStopped = true;
        stop = true;
      }
    }
  }
  // With a schedule that anneals to the end, the last model is the one trained for.
  if (!result.interrupted && cfg.optim.schedule == "cosine" && step > 0) checkpoint(best);
  progress.finish();
  std::signal(SIGINT, previousHandler);
  metrics.close();
  result.steps = step;
  result.epochs = epoch;
  if (!fs::exists(best, ec) && fs::exists(latest, ec)) fs::copy_file(latest, best, ec);
  if (opts.plot) {
    try {
      plotMetricsLog(metricsPath, (run / "loss.png").string());
    } catch (const Error& e) {
      spdlog::warn("loss curve not written: {}", e.what());
    }
  }
  return result;
}

}  // namespace trj
