#include "trj/train/run_files.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/optimizer.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

torch::Tensor rngState() { return at::detail::getDefaultCPUGenerator().get_state(); }

void setRngState(const torch::Tensor& s) {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(s);
}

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

}  // namespace

RunFiles::RunFiles(const std::string& dir)
    : folder(dir),
      config((fs::path(dir) / "config.json").string()),
      metrics((fs::path(dir) / "metrics.jsonl").string()),
      latest((fs::path(dir) / "checkpoints" / "latest.pt").string()),
      best((fs::path(dir) / "checkpoints" / "best.pt").string()),
      validation((fs::path(dir) / "validation.jsonl").string()) {}

bool openRunFolder(const RunFiles& run, bool resume, bool overwrite) {
  std::error_code ec;
  const bool resuming = resume && fs::exists(run.latest, ec);
  if (resume && !resuming) throw InputError(run.latest, "nothing to resume (no checkpoint in the run folder)");
  if (!resume && fs::exists(run.config, ec)) {
    if (!overwrite)
      throw InputError(run.folder, "run folder already holds a run (use --resume to continue it, "
                                   "--overwrite to replace it, or another --out)");
    fs::remove_all(fs::path(run.folder) / "checkpoints", ec);
    fs::remove(run.metrics, ec);
    fs::remove(run.validation, ec);
  }
  return resuming;
}

nlohmann::json checkpointMeta(const nlohmann::json& resolved, const PreparedData& data, const Dataset& dataset) {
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
  return {{"format", "trj-checkpoint"},
          {"version", 1},
          {"config", resolved},
          {"pose_dim", data.poseDim},
          {"train_stats", trainStats},
          {"skeleton", {{"names", dataset.skeleton.names}, {"parents", dataset.skeleton.parents}}}};
}

void saveTrainingCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer& optimizer,
                            const nlohmann::json& meta, const TrainingState& s, double elapsed,
                            const SequenceState& carried) {
  nlohmann::json m = meta;
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  m["epoch"] = s.cursor.epoch;
  m["sequence_cursor"] = s.cursor.sequence;
  m["window_cursor"] = s.cursor.window;
  m["step"] = s.step;
  m["best_loss"] = num(s.bestLoss);
  m["plateau_best"] = num(s.plateauBest);
  m["plateau_bad"] = s.plateauBad;
  m["epoch_vertex"] = s.epochVertex;
  m["epoch_total"] = s.epochTotal;
  m["epoch_windows"] = s.epochWindows;
  m["lr"] = currentLr(optimizer);
  m["elapsed"] = elapsed;
  m["first_epoch_vertex"] = s.firstEpochVertex;
  m["best_validation"] = num(s.bestValidation);
  m["validation_bad"] = s.validationBad;
  std::map<std::string, torch::Tensor> t{{"rng", rngState()}};
  if (s.cursor.window > 0) {
    t["state.residual"] = carried.residual;
    t["state.previous"] = carried.previous;
    t["state.position"] = carried.position;
  }
  saveCheckpoint(path, model, &optimizer, m, t);
}

void resumeTrainingCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer& optimizer,
                              const nlohmann::json& resolved, TrainingState& s, SequenceState& carried) {
  LoadedCheckpoint c = loadCheckpoint(path);
  // Parameters and optimizer state into the model built for the run.
  torch::serialize::InputArchive archive;
  archive.load_from(path);
  torch::serialize::InputArchive ma, oa;
  archive.read("model", ma);
  model->load(ma);
  if (archive.try_read("optimizer", oa)) {
    try {
      optimizer.load(oa);
    } catch (const c10::Error&) {
      throw InputError(path, "cannot resume: the optimizer's parameter groups differ from the checkpoint's (key "
                             "'optim.lr_scale_prefixes' changed?)");
    }
  }
  const auto& m = c.meta;
  if (m.at("config") != resolved) spdlog::warn("resuming with a config that differs from the checkpoint's");
  s.cursor.epoch = m.at("epoch");
  s.cursor.sequence = m.at("sequence_cursor");
  s.cursor.window = m.at("window_cursor");
  s.step = m.at("step");
  if (!m.at("best_loss").is_null()) s.bestLoss = m.at("best_loss").get<double>();
  if (!m.at("plateau_best").is_null()) s.plateauBest = m.at("plateau_best").get<double>();
  s.plateauBad = m.at("plateau_bad");
  s.epochVertex = m.at("epoch_vertex");
  s.epochTotal = m.at("epoch_total");
  s.epochWindows = m.at("epoch_windows");
  s.elapsedBefore = m.value("elapsed", 0.0);
  s.firstEpochVertex = m.value("first_epoch_vertex", 0.0);
  if (m.contains("best_validation") && !m.at("best_validation").is_null())
    s.bestValidation = m.at("best_validation").get<double>();
  s.validationBad = m.value("validation_bad", 0);
  setLr(optimizer, m.at("lr").get<double>(), resolved.at("optim").value("lr_scale", 1.0));
  setRngState(c.tensors.at("rng"));
  if (c.tensors.count("state.residual")) carried.residual = c.tensors.at("state.residual");
  if (c.tensors.count("state.previous")) carried.previous = c.tensors.at("state.previous");
  if (c.tensors.count("state.position")) carried.position = c.tensors.at("state.position");
  carried.window = s.cursor.window;
}

MetricsLog::MetricsLog(const std::string& path, bool resuming, int64_t step) {
  if (resuming) truncateMetrics(path, step);
  out_.open(path, std::ios::app);
}

void MetricsLog::write(int64_t step, int epoch, double loss, const WindowLoss& parts, double lr, double seconds) {
  nlohmann::json line = {{"step", step}, {"epoch", epoch}, {"loss", loss}, {"vertex", parts.vertex.item<double>()},
                         {"jacobian", parts.jacobian.item<double>()}, {"beta", parts.beta.item<double>()},
                         {"lr", lr}, {"time", seconds}};
  write(line);
}

void MetricsLog::write(const nlohmann::json& record) { out_ << record.dump() << "\n" << std::flush; }

}  // namespace trj
