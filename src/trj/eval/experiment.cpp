#include "trj/eval/experiment.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "trj/config/train_config.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/progress.hpp"
#include "trj/core/subprocess.hpp"
#include "trj/core/threads.hpp"
#include "trj/data/make_dataset.hpp"
#include "trj/io/dataset.hpp"
#include "trj/train/trainer.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {
// Runs are named by their train config's file stem.
std::string stemOf(const std::string& path) { return fs::path(path).stem().string(); }
}  // namespace

void ExperimentConfig::visit(ConfigVisitor& v) {
  v.field("out", out, "experiment folder");
  v.field("dataset_config", dataset_config, "make-dataset config file");
  v.field("dataset_set", dataset_set, "overrides of the dataset config (key=value)");
  v.field("train_configs", train_configs, "train config files, one per method");
  v.field("names", names, "table row names, one per train config (default by method)");
  v.field("train_set", train_set, "overrides applied to every train config (key=value)");
  v.field("step_scale", step_scale, "factor on every train config's max_steps", positive());
  v.field("per_category", per_category, "train one model per method and category");
  v.field("categories", categories, "categories (empty: all)");
  v.field("warm_start", warm_start, "warm starts 'run=source' by train config stem");
  v.field("eval_splits", eval_splits, "splits to evaluate (test, val, train)");
  v.field("preview", preview, "render contact sheets in the evaluation");
  v.field("jobs", jobs, "trainings at once, each in its own process (1: in this one)", Range{1, 64});
  if (v.reading()) {
    if (dataset_config.empty()) throw InputError(v.origin(), "key 'dataset_config' is required");
    if (train_configs.empty()) throw InputError(v.origin(), "key 'train_configs' needs at least one train config");
    if (eval_splits.empty()) throw InputError(v.origin(), "key 'eval_splits' needs at least one split");
    for (const auto& split : eval_splits)
      if (std::count(eval_splits.begin(), eval_splits.end(), split) > 1)
        throw InputError(v.origin(), "key 'eval_splits' names '" + split + "' twice");
    if (!names.empty() && names.size() != train_configs.size())
      throw InputError(v.origin(), "key 'names' must have one name per train config");
    warmStartSources(*this, v.origin());  // validates
  }
}

std::map<std::string, std::string> warmStartSources(const ExperimentConfig& cfg, const std::string& origin) {
  std::set<std::string> stems;
  for (const auto& tc : cfg.train_configs) {
    std::string stem = stemOf(tc);
    if (!stems.insert(stem).second)
      throw InputError(origin, "key 'train_configs': two configs share the name '" + stem + "' (run folders are named by it)");
  }
  std::map<std::string, std::string> sources;
  for (const auto& entry : cfg.warm_start) {
    auto eq = entry.find('=');
    std::string run = eq == std::string::npos ? "" : entry.substr(0, eq);
    std::string source = eq == std::string::npos ? "" : entry.substr(eq + 1);
    if (run.empty() || source.empty())
      throw InputError(origin, "key 'warm_start': '" + entry + "' is not 'run=source'");
    for (const auto& name : {run, source})
      if (!stems.count(name))
        throw InputError(origin, "key 'warm_start': '" + name + "' names no train config (runs are named by their config's file stem)");
    if (run == source) throw InputError(origin, "key 'warm_start': '" + entry + "' starts a run from itself");
    if (!sources.emplace(run, source).second) throw InputError(origin, "key 'warm_start': run '" + run + "' has two sources");
  }
  // No cycles: following sources from any run must end.
  for (const auto& [run, _] : sources) {
    std::string at = run;
    for (size_t hops = 0; sources.count(at); ++hops) {
      if (hops > sources.size()) throw InputError(origin, "key 'warm_start': the warm starts form a cycle through '" + run + "'");
      at = sources.at(at);
    }
  }
  return sources;
}

namespace {
// The train configs in the order they train: every warm-start source before the
// runs that start from it, otherwise in the given order (which is also the
// table's row order). `sources` has no cycle (warmStartSources checks).
std::vector<std::string> trainingOrder(const std::vector<std::string>& configs,
                                       const std::map<std::string, std::string>& sources) {
  std::vector<std::string> order;
  std::set<std::string> trained;  // stems
  while (order.size() < configs.size()) {
    for (const auto& tc : configs) {
      const std::string stem = stemOf(tc);
      if (!trained.count(stem) && (!sources.count(stem) || trained.count(sources.at(stem)))) {
        order.push_back(tc);
        trained.insert(stem);
      }
    }
  }
  return order;
}

// A config as this version of trj writes it: one written by an older trj lacks the
// keys added since, which take their defaults (so that a new switch, off by
// default, does not make every finished run stale). Throws on a config this
// version cannot read.
template <typename Config>
nlohmann::json normalised(const nlohmann::json& stored, const std::string& origin) {
  return configToJson(parseConfig<Config>(stored, origin));
}
nlohmann::json normalisedTrainSettings(const nlohmann::json& stored, const std::string& origin) {
  nlohmann::json out = stored;
  out["config"] = normalised<TrainConfig>(stored.at("config"), origin);
  out["dataset"] = normalised<MakeDatasetConfig>(stored.at("dataset"), origin);
  return out;
}

// A step is done when its marker holds the same settings (after `normalise`).
bool done(const fs::path& marker, const nlohmann::json& settings,
          nlohmann::json (*normalise)(const nlohmann::json&, const std::string&)) {
  std::error_code ec;
  if (!fs::exists(marker, ec)) return false;
  try {
    const nlohmann::json stored = nlohmann::json::parse(readFile(marker.string())).value("settings", nlohmann::json());
    return normalise(stored, marker.string()) == settings;
  } catch (const std::exception&) {
    return false;
  }
}
// FNV-1a of a file's bytes, as 16 hex digits.
std::string contentHash(const std::string& path) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : readFile(path)) h = (h ^ c) * 1099511628211ull;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

// The interrupted run in `run` was started with `config` (as this version reads it).
bool sameRunConfig(const fs::path& run, const TrainConfig& config) {
  const fs::path file = run / "config.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) return false;
  try {
    return normalised<TrainConfig>(nlohmann::json::parse(readFile(file.string())), file.string()) == configToJson(config);
  } catch (const std::exception&) {
    return false;
  }
}
void markDone(const fs::path& marker, const nlohmann::json& settings, const nlohmann::json& extra = {}) {
  nlohmann::json j = {{"settings", settings}, {"result", extra}};
  writeFileAtomic(marker.string(), j.dump(2) + "\n");
}

// Evaluation settings are compared as stored (they hold no config to re-read).
nlohmann::json normalisedAsStored(const nlohmann::json& stored, const std::string&) { return stored; }

nlohmann::json metricValuesToJson(const MetricValues& v) {
  return {{"frames", v.frames}, {"window_size", v.windowSize}, {"l2v_cm", v.l2v_cm}, {"l2j", v.l2j},
          {"l2n_deg", v.l2n_deg}, {"normal_samples", v.normalSamples}, {"degenerate_normals", v.degenerateNormals},
          {"jitter_pred_cm", v.jitterPred_cm}, {"jitter_gt_cm", v.jitterGt_cm}, {"jitter_samples", v.jitterSamples},
          {"jitter_ratio", v.jitterRatio ? nlohmann::json(*v.jitterRatio) : nlohmann::json()},
          {"drift_cm", v.drift_cm}, {"drift_frames", v.driftFrames}};
}
nlohmann::json methodResultsToJson(const std::vector<MethodResult>& rows) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : rows)
    j.push_back({{"method", r.method}, {"category", r.category}, {"sequences", r.sequences}, {"frames", r.frames},
                 {"values", metricValuesToJson(r.values)}});
  return j;
}
// The rows an evaluation's done marker holds; false (evaluate again) when it holds
// none or is not in this version's layout.
bool readMethodResults(const fs::path& marker, std::vector<MethodResult>& rows) {
  try {
    const nlohmann::json j = nlohmann::json::parse(readFile(marker.string())).at("result");
    rows.clear();
    for (const auto& r : j) {
      MethodResult m;
      m.method = r.at("method").get<std::string>();
      m.category = r.at("category").get<std::string>();
      m.sequences = r.at("sequences").get<int>();
      m.frames = r.at("frames").get<long>();
      const auto& v = r.at("values");
      m.values.frames = v.at("frames").get<long>();
      m.values.windowSize = v.at("window_size").get<int>();
      m.values.l2v_cm = v.at("l2v_cm").get<double>();
      m.values.l2j = v.at("l2j").get<double>();
      m.values.l2n_deg = v.at("l2n_deg").get<double>();
      m.values.normalSamples = v.at("normal_samples").get<long>();
      m.values.degenerateNormals = v.at("degenerate_normals").get<long>();
      m.values.jitterPred_cm = v.at("jitter_pred_cm").get<double>();
      m.values.jitterGt_cm = v.at("jitter_gt_cm").get<double>();
      m.values.jitterSamples = v.at("jitter_samples").get<long>();
      if (!v.at("jitter_ratio").is_null()) m.values.jitterRatio = v.at("jitter_ratio").get<double>();
      m.values.drift_cm = v.at("drift_cm").get<std::vector<double>>();
      m.values.driftFrames = v.at("drift_frames").get<std::vector<long>>();
      rows.push_back(std::move(m));
    }
    return !rows.empty();
  } catch (const std::exception&) {
    return false;
  }
}

// One training of the experiment, ready to run.
struct PreparedRun {
  std::string group, stem, name, trainConfig;  ///< category ("" for all), config stem, run name, config file
  TrainConfig config;                          ///< resolved, with the experiment's overrides
  nlohmann::json settings;                     ///< what its done marker records
  fs::path run, marker;
  bool done = false;                           ///< finished with these settings: skip
  TrainOptions options;
};

std::atomic<bool> g_experimentInterrupt{false};
extern "C" void onExperimentSigint(int) { g_experimentInterrupt = true; }

// Up to `jobs` trainings at once, each `trj --threads T -q train ...` with its
// output in <folder>/<run>.log. A failure or SIGINT stops the others (they write
// their checkpoint and exit, so the experiment resumes where each stopped) and is
// thrown once they have ended, with the child's exit code and error line.
class ParallelTrainer {
 public:
  ParallelTrainer(int jobs, std::string executable, fs::path folder)
      : jobs_(jobs), executable_(std::move(executable)), folder_(std::move(folder)),
        threads_(std::max(1, workerThreads() / jobs)) {
    std::error_code ec;
    fs::create_directories(folder_, ec);
    if (ec) throw RuntimeFailure(folder_.string() + ": cannot create: " + ec.message());
    g_experimentInterrupt = false;
    previousHandler_ = std::signal(SIGINT, onExperimentSigint);
    spdlog::info("training up to {} runs at once, {} thread{} each; their logs: {}/", jobs_, threads_,
                 threads_ == 1 ? "" : "s", folder_.string());
  }
  ~ParallelTrainer() {  // unwinding from an error: stop the children at a checkpoint, leave no orphans
    for (auto& c : running_) signalProcess(c.pid, SIGINT);
    for (auto& c : running_) {
      try {
        waitProcess(c.pid);
      } catch (const Error&) {  // already reaped: nothing to wait for
      }
    }
    std::signal(SIGINT, previousHandler_);
  }
  bool hasSlot() const { return int(running_.size()) < jobs_ && !stopping(); }
  bool running() const { return !running_.empty(); }
  /// A training failed or SIGINT came: nothing more starts.
  bool stopping() const { return failure_.has_value() || g_experimentInterrupt; }

  void start(PreparedRun p) {
    const std::string base = (folder_ / p.name).string();
    Child c{0, base + ".config.json", base + ".result.json", base + ".log", std::move(p)};
    writeFileAtomic(c.configFile, configToJson(c.run.config).dump(2) + "\n");
    std::error_code ec;
    fs::remove(c.resultFile, ec);
    std::vector<std::string> argv = {executable_, "--threads", std::to_string(threads_), "-q", "train",
                                     "--config", c.configFile, "--out", c.run.options.runDir,
                                     "--result", c.resultFile, c.run.options.resume ? "--resume" : "--overwrite"};
    c.pid = startProcess(argv, c.logFile);
    running_.push_back(std::move(c));
  }

  /// The next training to end, with its result; nullopt when none is running.
  /// Throws when a training failed or SIGINT came, after every child has ended.
  std::optional<std::pair<PreparedRun, TrainResult>> next() {
    while (!running_.empty()) {
      if (stopping() && !forwarded_) {  // stop the others (they may not have had the SIGINT: kill -INT <pid>)
        forwarded_ = true;
        for (auto& c : running_) signalProcess(c.pid, SIGINT);
      }
      auto ended = running_.end();
      std::optional<int> code;
      for (auto it = running_.begin(); it != running_.end() && ended == running_.end(); ++it)
        if ((code = pollProcess(it->pid))) ended = it;
      if (ended == running_.end()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      Child c = std::move(*ended);
      running_.erase(ended);
      if (*code == 0) {
        TrainResult r = trainResultFromJson(nlohmann::json::parse(readFile(c.resultFile)), c.resultFile);
        if (!r.interrupted) return std::make_pair(std::move(c.run), r);
        g_experimentInterrupt = true;
      } else if (*code == int(ExitCode::interrupted)) {  // 130: trj's code, and a shell's for a SIGINT death
        g_experimentInterrupt = true;
      } else if (!failure_) {
        failure(c, *code);
      }
    }
    if (failure_) throw *failure_;
    if (g_experimentInterrupt) throw Error(ExitCode::interrupted, "interrupted while training; run the experiment again to resume");
    return std::nullopt;
  }

 private:
  struct Child {
    int pid;
    std::string configFile, resultFile, logFile;
    PreparedRun run;
  };
  void failure(const Child& c, int code) {
    std::string line = lastLineStartingWith(c.logFile, "trj: error: ");
    line = line.empty() ? "exit code " + std::to_string(code) + " with no error line" : line.substr(12);
    const std::string where = "train " + c.run.name + ", log " + c.logFile;
    if (code == int(ExitCode::bad_input)) failure_ = Error(ExitCode::bad_input, c.run.trainConfig + " (" + where + "): " + line);
    else failure_ = Error(ExitCode::runtime, where + ": " + line);
  }

  int jobs_;
  std::string executable_;
  fs::path folder_;
  int threads_;
  std::vector<Child> running_;
  std::optional<Error> failure_;
  bool forwarded_ = false;
  void (*previousHandler_)(int) = nullptr;
};
}  // namespace

ExperimentResult runExperiment(const ExperimentConfig& cfg, const std::string& origin, bool progress,
                               const std::string& trjExecutable, bool overwrite) {
  auto t0 = std::chrono::steady_clock::now();
  ExperimentResult result;
  const fs::path out(cfg.out);
  std::error_code ec;
  fs::create_directories(out, ec);

  // 1. Dataset.
  nlohmann::json dj = readJsonFile(cfg.dataset_config);
  for (const auto& s : cfg.dataset_set) applyOverride(dj, s);
  dj["out"] = (out / "data").string();
  MakeDatasetConfig dcfg = parseConfig<MakeDatasetConfig>(dj, cfg.dataset_config);
  nlohmann::json dsettings = configToJson(dcfg);
  const fs::path dmarker = out / "data.done.json";
  if (done(dmarker, dsettings, normalised<MakeDatasetConfig>) && fs::exists(out / "data" / "manifest.json", ec)) {
    result.skipped.push_back("dataset");
    spdlog::info("dataset: done ({}), skipped", (out / "data").string());
  } else {
    if (!overwrite && (fs::exists(dmarker, ec) || fs::exists(out / "data" / "manifest.json", ec)))
      throw OutputExists((out / "data").string(), "holds the experiment's dataset made with other settings (pass "
                                                  "--overwrite to make it again and retrain what used it, or another --out)");
    spdlog::info("dataset: making {}", (out / "data").string());
    MakeDatasetResult r = makeDataset(dcfg, /*overwrite=*/true, progress);
    markDone(dmarker, dsettings, {{"sequences", r.sequences}, {"frames", r.frames}, {"seconds", r.seconds}});
  }
  Dataset dataset = openDataset((out / "data").string());
  std::vector<std::string> categories = cfg.categories.empty() ? dataset.categories() : cfg.categories;

  // 2. Training: every method (x every category), each run after its warm-start
  // source; with jobs > 1 up to `jobs` runs at once, each in a trj process.
  std::vector<std::string> groups = cfg.per_category ? categories : std::vector<std::string>{""};
  const std::map<std::string, std::string> sources = warmStartSources(cfg, origin);
  const std::vector<std::string> trainOrder = trainingOrder(cfg.train_configs, sources);
  // The finished runs' folders, group -> config stem; a run's checkpoint and done
  // marker are inside (checkpoints/best.pt, done.json).
  std::map<std::string, std::map<std::string, fs::path>> finishedRun;
  auto checkpointOf = [&](const std::string& group, const std::string& stem) {
    return (finishedRun[group].at(stem) / "checkpoints" / "best.pt").string();
  };
  auto markerOf = [&](const std::string& group, const std::string& stem) {
    return nlohmann::json::parse(readFile((finishedRun[group].at(stem) / "done.json").string()));
  };

  // A run's resolved config and the settings its done marker records; needs its
  // warm-start source finished.
  auto prepare = [&](const std::string& group, const std::string& tc) {
    PreparedRun p;
    p.group = group;
    p.stem = stemOf(tc);
    p.trainConfig = tc;
    std::vector<std::string> overrides = cfg.train_set;
    overrides.push_back("data.dataset=" + nlohmann::json((out / "data").string()).dump());
    if (!group.empty()) overrides.push_back("data.categories=" + nlohmann::json(std::vector<std::string>{group}).dump());
    else if (!cfg.categories.empty()) overrides.push_back("data.categories=" + nlohmann::json(cfg.categories).dump());
    if (sources.count(p.stem)) overrides.push_back("init_from=" + nlohmann::json(checkpointOf(group, sources.at(p.stem))).dump());
    p.config = loadTrainConfig(tc, overrides);
    if (cfg.step_scale != 1) {
      if (p.config.max_steps == 0) throw InputError(origin, "key 'step_scale' needs max_steps in every train config: " + tc + " has none");
      p.config.max_steps = std::max<int64_t>(1, std::llround(double(p.config.max_steps) * cfg.step_scale));
    }
    p.name = p.stem + (group.empty() ? "" : "-" + group);
    p.run = out / p.name;
    p.settings = {{"config", configToJson(p.config)}, {"dataset", dsettings}};
    // A warm-started run is stale when its source was trained again, or, for a
    // checkpoint the config names (e.g. models/general/njf.pt), when the file changed.
    if (sources.count(p.stem)) p.settings["init_from"] = markerOf(group, sources.at(p.stem));
    else if (!p.config.init_from.empty() && fs::exists(p.config.init_from, ec)) p.settings["init_from_file"] = contentHash(p.config.init_from);
    p.marker = p.run / "done.json";
    p.done = done(p.marker, p.settings, normalisedTrainSettings);
    if (!p.done) {
      p.options.runDir = p.run.string();
      p.options.progress = progress;
      const bool stale = fs::exists(p.marker, ec);  // finished, but with other settings
      p.options.resume = !stale && fs::exists(p.run / "checkpoints" / "latest.pt", ec) && sameRunConfig(p.run, p.config);
      p.options.overwrite = !p.options.resume;
      if (!p.options.resume && !overwrite && fs::exists(p.run / "config.json", ec))
        throw OutputExists(p.run.string(), std::string("holds 'train ") + p.name + "' " +
                                               (stale ? "finished" : "started") +
                                               " with other settings (its config, dataset or warm start changed; pass "
                                               "--overwrite to train it again, or another --out)");
    }
    return p;
  };
  auto finished = [&](const PreparedRun& p, const TrainResult* r) {
    if (!r) {
      result.skipped.push_back("train " + p.name);
      spdlog::info("train {}: done, skipped", p.name);
    } else {
      markDone(p.marker, p.settings, {{"steps", r->steps}, {"epochs", r->epochs}, {"seconds", r->seconds},
                                      {"first_epoch_vertex_loss", r->firstEpochVertexLoss},
                                      {"last_epoch_vertex_loss", r->lastEpochVertexLoss},
                                      {"partial_epoch_windows", r->partialEpochWindows},
                                      {"partial_epoch_vertex_loss", r->partialEpochVertexLoss}});
      spdlog::info("train {}: {} steps in {:.0f} s, {}", p.name, r->steps, r->seconds, describeVertexLoss(*r));
    }
    finishedRun[p.group][p.stem] = p.run;
  };
  auto started = [](const PreparedRun& p) {
    spdlog::info("train {}: {}", p.name, p.options.resume ? "resuming" : "starting");
  };

  // Refused before anything trains: a run this experiment would train again over a
  // finished or started one of other settings (prepare throws OutputExists), also
  // when that is only because its warm-start source trains again first.
  if (!overwrite) {
    for (const auto& group : groups) {
      std::set<std::string> retraining;  // config stems of this group that will train
      for (const auto& tc : trainOrder) {
        const std::string stem = stemOf(tc);
        const auto source = sources.find(stem);
        if (source != sources.end() && retraining.count(source->second)) {
          // Its source's new done marker makes it stale, unless it never finished
          // (then it resumes or starts, as prepare would decide, with the same config).
          const fs::path run = out / (stem + (group.empty() ? "" : "-" + group));
          if (fs::exists(run / "done.json", ec))
            throw OutputExists(run.string(), "holds 'train " + run.filename().string() + "' finished from a warm start " +
                                                 "(" + source->second + ") that this experiment trains again; pass " +
                                                 "--overwrite to train both again, or another --out");
          retraining.insert(stem);
          continue;
        }
        const PreparedRun p = prepare(group, tc);
        if (!p.done) retraining.insert(stem);
        finishedRun[group][stem] = p.run;  // for its dependents' markers, when done
      }
    }
    finishedRun.clear();
  }

  if (cfg.jobs <= 1 || trjExecutable.empty()) {
    if (cfg.jobs > 1) spdlog::warn("jobs {}: no trj executable to run trainings with, training one at a time", cfg.jobs);
    for (const auto& group : groups)
      for (const auto& tc : trainOrder) {
        const PreparedRun p = prepare(group, tc);
        if (p.done) {
          finished(p, nullptr);
          continue;
        }
        started(p);
        TrainResult r;
        try {
          r = train(p.config, p.options);
        } catch (const InputError& e) {  // say which of the experiment's configs it was
          throw InputError(tc + " (train " + p.name + ")", e.what());
        }
        if (r.interrupted) throw Error(ExitCode::interrupted, "interrupted during 'train " + p.name + "'; run the experiment again to resume");
        finished(p, &r);
      }
  } else {
    ParallelTrainer pool(cfg.jobs, trjExecutable, out / "jobs");
    std::vector<std::pair<std::string, std::string>> waiting;  // (group, train config), in order
    for (const auto& group : groups)
      for (const auto& tc : trainOrder) waiting.emplace_back(group, tc);
    Progress bar("train", int64_t(waiting.size()), "runs", progress);
    while (!waiting.empty() || pool.running()) {
      const size_t before = waiting.size();
      // Start (or skip) every run whose source has finished, while a slot is free.
      for (auto it = waiting.begin(); it != waiting.end() && pool.hasSlot();) {
        const auto& [group, tc] = *it;
        const auto source = sources.find(stemOf(tc));
        if (source != sources.end() && !finishedRun[group].count(source->second)) {
          ++it;
          continue;
        }
        PreparedRun p = prepare(group, tc);
        it = waiting.erase(it);
        if (p.done) {
          finished(p, nullptr);
          bar.tick();
        } else {
          started(p);
          pool.start(std::move(p));
        }
      }
      // Runs wait only for sources that are running, or for a free slot.
      TRJ_ASSERT(pool.running() || pool.stopping() || waiting.size() < before, "experiment: no training can start");
      if (std::optional<std::pair<PreparedRun, TrainResult>> r = pool.next()) {
        finished(r->first, &r->second);
        bar.tick();
      }
    }
    bar.finish();
  }
  std::map<std::string, std::vector<std::string>> checkpointsByGroup;
  for (const auto& group : groups)
    for (const auto& tc : cfg.train_configs) {  // the rows in the configs' order
      const std::string checkpoint = checkpointOf(group, stemOf(tc));
      checkpointsByGroup[group].push_back(checkpoint);
      result.checkpoints.push_back(checkpoint);
    }

  // 3. Evaluation: each group's checkpoints on its own categories, one combined
  // table per split.
  for (size_t i = 0; i < cfg.eval_splits.size(); ++i) {
    const std::string& split = cfg.eval_splits[i];
    const fs::path results = out / (split == "test" ? "results" : "results-" + split);
    std::vector<MethodResult> all;
    EvalResult splitResult;
    for (const auto& group : groups) {
      EvalConfig e;
      e.dataset = (out / "data").string();
      e.split = split;
      e.checkpoints = checkpointsByGroup[group];
      e.categories = group.empty() ? cfg.categories : std::vector<std::string>{group};
      e.out = (results / (group.empty() ? "all" : group)).string();
      e.names = cfg.names;
      e.preview = cfg.preview;
      // Done when the same evaluation of the same trainings (their done markers,
      // which change whenever a run is trained again) has finished: its results are
      // read back from the marker, so re-summarising a study costs no evaluation.
      nlohmann::json esettings = {{"config", configToJson(e)}, {"dataset", dsettings}, {"trainings", nlohmann::json::array()}};
      for (const auto& tc : cfg.train_configs)
        esettings["trainings"].push_back(markerOf(group, stemOf(tc)));
      const fs::path emarker = fs::path(e.out) / "eval.done.json";
      std::vector<MethodResult> rows;
      if (done(emarker, esettings, normalisedAsStored) && fs::exists(fs::path(e.out) / "metrics.md", ec) &&
          readMethodResults(emarker, rows)) {
        result.skipped.push_back("eval " + split + " " + e.out);
        spdlog::info("eval {} ({}): done, skipped", split, group.empty() ? "all" : group);
      } else {
        EvalResult r = evaluate(e, progress, /*overwrite=*/true);  // the experiment's own, stale results
        rows = r.results;
        splitResult.files.insert(splitResult.files.end(), r.files.begin(), r.files.end());
        markDone(emarker, esettings, methodResultsToJson(rows));
      }
      all.insert(all.end(), rows.begin(), rows.end());
    }
    auto files = writeResultTables(results.string(), all);
    splitResult.files.insert(splitResult.files.end(), files.begin(), files.end());
    splitResult.markdown = resultsMarkdown(all);
    splitResult.results = all;
    result.bySplit[split] = all;
    if (i == 0) result.eval = splitResult;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace trj
