#include "trj/train/run_files.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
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

namespace {

// Throws InputError naming the run folder when this process cannot write there (a
// read-only mount, no permission), before any data is prepared: checked on the
// folder and its checkpoints/ when they exist, else on the nearest folder above.
void requireWritable(const RunFiles& run) {
  std::error_code ec;
  fs::path folder = fs::absolute(run.folder, ec);
  if (ec) folder = run.folder;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec))
    throw InputError(run.folder, "is a file, expected a run folder");
  fs::path existing = folder;
  while (!fs::exists(existing, ec) && existing.has_parent_path() && existing.parent_path() != existing)
    existing = existing.parent_path();
  std::vector<fs::path> checked{existing};
  if (existing == folder && fs::is_directory(folder / "checkpoints", ec)) checked.push_back(folder / "checkpoints");
  for (const fs::path& dir : checked) {
    if (::access(dir.c_str(), W_OK | X_OK) == 0) continue;
    const std::string why = std::strerror(errno);
    if (dir == existing && existing != folder)
      throw InputError(run.folder, "cannot create the run folder: " + existing.string() + " is not writable (" + why + ")");
    throw InputError(dir.string(), "cannot write in the run folder: " + why);
  }
}

}  // namespace

bool openRunFolder(const RunFiles& run, bool resume, bool overwrite) {
  std::error_code ec;
  const bool resuming = resume && fs::exists(run.latest, ec);
  if (resume && !resuming) throw InputError(run.latest, "nothing to resume (no checkpoint in the run folder)");
  if (!resume && fs::exists(run.config, ec)) {
    if (!overwrite)
      throw OutputExists(run.folder, "run folder already holds a run (use --resume to continue it, "
                                     "--overwrite to replace it, or another --out)");
    requireWritable(run);
    fs::remove_all(fs::path(run.folder) / "checkpoints", ec);
    fs::remove(run.metrics, ec);
    fs::remove(run.validation, ec);
  } else {
    requireWritable(run);
  }
  // What a process killed mid-write left (its checkpoint's, log's or plot's
  // temporary): the files themselves are whole, the temporaries only take space.
  for (const fs::path& dir : {fs::path(run.folder), fs::path(run.folder) / "checkpoints"}) {
    const std::vector<std::string> removed = removeStaleTemporaries(dir.string());
    if (!removed.empty())
      spdlog::info("removed {} temporary file{} left by an interrupted run in {}", removed.size(),
                   removed.size() == 1 ? "" : "s", dir.string());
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

namespace {

const char* const kStateParts[] = {"residual", "previous", "position"};
torch::Tensor& statePart(SequenceState& s, int i) { return i == 0 ? s.residual : i == 1 ? s.previous : s.position; }
const torch::Tensor& statePart(const SequenceState& s, int i) {
  return i == 0 ? s.residual : i == 1 ? s.previous : s.position;
}
// One lane (the release's batch of one) keeps the keys checkpoints had before lanes.
std::string stateKey(size_t lanes, size_t lane, int part) {
  return (lanes == 1 ? std::string("state.") : "lane" + std::to_string(lane) + ".") + kStateParts[part];
}

}  // namespace

void saveTrainingCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer& optimizer,
                            const nlohmann::json& meta, const TrainingState& s, double elapsed,
                            const std::vector<SequenceState>& carried) {
  TRJ_ASSERT(!s.lanes.empty() && carried.size() == s.lanes.size(), "a checkpoint needs every lane's state");
  nlohmann::json m = meta;
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  m["epoch"] = s.epoch;
  m["sequence_cursor"] = s.lanes[0].sequence;
  m["window_cursor"] = s.lanes[0].window;
  if (s.lanes.size() > 1) {
    nlohmann::json lanes = nlohmann::json::array();
    for (const BatchCursor& c : s.lanes) lanes.push_back({c.sequence, c.window});
    m["lane_cursors"] = lanes;
  }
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
  m["early_stopped"] = s.earlyStopped;
  std::map<std::string, torch::Tensor> t{{"rng", rngState()}};
  for (size_t j = 0; j < s.lanes.size(); ++j)
    if (s.lanes[j].window > 0)
      for (int part = 0; part < 3; ++part) t[stateKey(s.lanes.size(), j, part)] = statePart(carried[j], part);
  saveCheckpoint(path, model, &optimizer, m, t);
}

void resumeTrainingCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer& optimizer,
                              const nlohmann::json& resolved, TrainingState& s, std::vector<SequenceState>& carried) {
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
  s.epoch = m.at("epoch");
  const size_t lanes = m.contains("lane_cursors") ? m.at("lane_cursors").size() : 1;
  if (lanes != s.lanes.size())
    throw InputError(path, "cannot resume: the checkpoint trains " + std::to_string(lanes) +
                               " sequences a step and the config " + std::to_string(s.lanes.size()) +
                               " (key 'batch_sequences')");
  if (lanes == 1) {
    s.lanes[0].sequence = m.at("sequence_cursor");
    s.lanes[0].window = m.at("window_cursor");
  } else {
    for (size_t j = 0; j < lanes; ++j) {
      s.lanes[j].sequence = m.at("lane_cursors").at(j).at(0);
      s.lanes[j].window = m.at("lane_cursors").at(j).at(1);
    }
  }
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
  s.earlyStopped = m.value("early_stopped", false);  // absent in checkpoints before it existed
  setLr(optimizer, m.at("lr").get<double>(), resolved.at("optim").value("lr_scale", 1.0));
  setRngState(c.tensors.at("rng"));
  carried.assign(lanes, SequenceState{});
  for (size_t j = 0; j < lanes; ++j) {
    for (int part = 0; part < 3; ++part)
      if (auto it = c.tensors.find(stateKey(lanes, j, part)); it != c.tensors.end()) statePart(carried[j], part) = it->second;
    carried[j].window = s.lanes[j].window;
  }
}

MetricsLog::MetricsLog(const std::string& path, bool resuming, int64_t step) : path_(path) {
  if (resuming) truncateMetrics(path, step);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0666);
  if (fd_ < 0) throw RuntimeFailure(path + ": cannot open for appending: " + std::strerror(errno));
}

MetricsLog::~MetricsLog() { close(); }

void MetricsLog::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void MetricsLog::write(int64_t step, int epoch, double loss, const WindowLoss& parts, double lr, double seconds) {
  nlohmann::json line = {{"step", step}, {"epoch", epoch}, {"loss", loss}, {"vertex", parts.vertex.item<double>()},
                         {"jacobian", parts.jacobian.item<double>()}, {"beta", parts.beta.item<double>()},
                         {"lr", lr}, {"time", seconds}};
  write(line);
}

void MetricsLog::write(int64_t step, int epoch, double loss, double vertex, double jacobian, double beta, double lr,
                       double seconds) {
  write({{"step", step}, {"epoch", epoch}, {"loss", loss}, {"vertex", vertex}, {"jacobian", jacobian},
         {"beta", beta}, {"lr", lr}, {"time", seconds}});
}

void MetricsLog::write(const nlohmann::json& record) {
  TRJ_ASSERT(fd_ >= 0, "metrics log written after close");
  const std::string line = record.dump() + "\n";
  struct stat before{};
  const bool sized = ::fstat(fd_, &before) == 0;
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t w = ::write(fd_, line.data() + done, line.size() - done);
    if (w >= 0) {
      done += size_t(w);
      continue;
    }
    if (errno == EINTR) continue;
    const int err = errno;
    // Take back the part of the line that was written: the log keeps whole lines.
    if (done > 0 && (!sized || ::ftruncate(fd_, before.st_size) != 0))
      spdlog::warn("{}: its last line is incomplete (--resume drops it)", path_);
    throw RuntimeFailure(path_ + ": cannot append: " + std::strerror(err));
  }
}

}  // namespace trj
