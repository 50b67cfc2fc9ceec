// Crash safety of `trj train`, run as a user runs it (the trj binary, one thread):
// - SIGKILL at 10 moments drawn from a seeded generator (while starting, between
//   steps, while a checkpoint is being written, just after one is renamed into
//   place), each followed by --resume: the run ends with the parameters of an
//   uninterrupted run, bit for bit, and logs every step once with the same losses;
//   after every kill each checkpoint present loads and the metrics log holds whole
//   lines; a temporary a kill leaves is removed by the next start.
// - SIGINT: a checkpoint of the step reached, exit 130 with a message, and --resume
//   ends as the uninterrupted run does.
// - A full disk (a small tmpfs): exit 3, one line naming the checkpoint and the
//   reason, the previous checkpoint whole and no temporary left; with room again,
//   --resume ends as the uninterrupted run does.
// - A read-only run folder (a read-only tmpfs, a read-only bind mount): exit 2, one
//   line naming the folder, nothing written.
// - Each writer of a run folder on a full disk (JSON files, metrics.jsonl appends,
//   loss.png): an error naming the file, no partial file and no partial line.
// - A run that stopped early, resumed (as after a kill right after its last
//   checkpoint), trains no more; temporaries of ended processes are removed.
// The mounts need root; where mount(2) is refused those tests skip, saying so.
// TRJ_KILL_SEED=<n> draws other kill moments.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "support/datasets.hpp"
#include "support/files.hpp"
#include "support/meshes.hpp"
#include "support/mounts.hpp"
#include "support/run.hpp"
#include "support/run_folder.hpp"
#include "support/tiny_configs.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/subprocess.hpp"
#include "trj/render/plot.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/run_files.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

// 2 sequences of 24 frames in windows of 8: 6 steps an epoch. A checkpoint every 4
// steps and at every epoch's end (best.pt too when the epoch improved), so that the
// run writes one every ~2 steps, mid-sequence (carried state) and on epoch
// boundaries; 50 steps end mid-epoch. beta_noise adds draws of the generator that a
// resume must restore, besides the attention's dropout.
constexpr int64_t kSteps = 50;

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Shared {
  fs::path dir, config, straight;  ///< the uninterrupted run
  uintmax_t checkpointBytes = 0;
};

// Built once per process: the dataset, the config, and the uninterrupted run.
const Shared& shared() {
  static const Shared s = [] {
    Shared s;
    s.dir = tempDir("train-crash");
    nlohmann::json c = tinyTrainJson("trj", int(kSteps), 8);
    c["data"]["dataset"] = tinyDataset((s.dir / "data").string(), {"walk", "jump"}, 24);
    c["checkpoint_every"] = 4;
    c["beta_noise"] = 0.01;
    s.config = writeJsonFile(s.dir / "train.json", c);
    s.straight = s.dir / "straight";
    RunResult r = runTrj("-q --threads 1 train --config " + s.config.string() + " --out " + s.straight.string());
    EXPECT_EQ(r.exitCode, 0) << r.err;
    std::error_code ec;
    s.checkpointBytes = fs::file_size(s.straight / "checkpoints" / "latest.pt", ec);
    return s;
  }();
  return s;
}

// For runTrj: only warnings and the error line on stderr.
std::string trainArgs(const fs::path& run) {
  return "-q --log-level warn --threads 1 train --config " + shared().config.string() + " --out " + run.string();
}

std::vector<std::string> trainArgv(const fs::path& run, const std::string& mode) {
  std::vector<std::string> argv{TRJ_BINARY, "-q", "--threads", "1", "train", "--config", shared().config.string(),
                                "--out", run.string()};
  if (!mode.empty()) argv.push_back(mode);
  return argv;
}

struct Checkpoint {
  std::map<std::string, torch::Tensor> parameters;
  int64_t step = 0;
};
Checkpoint readCheckpoint(const fs::path& path) {
  LoadedCheckpoint c = loadCheckpoint(path.string());
  Checkpoint out;
  for (const auto& item : c.model->named_parameters()) out.parameters[item.key()] = item.value().detach().clone();
  out.step = c.meta.at("step").get<int64_t>();
  return out;
}

// Run `run` ended as the uninterrupted run did: latest.pt and best.pt hold the same
// parameters, bit for bit, and the metrics log the same lines (but for the time).
void expectSameAsStraight(const fs::path& run, const std::string& what) {
  for (const char* file : {"latest.pt", "best.pt"}) {
    const Checkpoint a = readCheckpoint(shared().straight / "checkpoints" / file);
    const Checkpoint b = readCheckpoint(run / "checkpoints" / file);
    EXPECT_EQ(a.step, b.step) << what << ", " << file;
    ASSERT_EQ(a.parameters.size(), b.parameters.size()) << what << ", " << file;
    double worst = 0;
    int differ = 0;
    for (const auto& [name, p] : a.parameters) {
      ASSERT_TRUE(b.parameters.count(name)) << what << ", " << file << ": " << name;
      const torch::Tensor& q = b.parameters.at(name);
      if (torch::equal(p, q)) continue;
      ++differ;
      worst = std::max(worst, (p - q).abs().max().item<double>());
    }
    EXPECT_EQ(differ, 0) << what << ", " << file << ": " << differ << " of " << a.parameters.size()
                         << " parameters differ, by up to " << worst;
    std::cout << "[ compared ] " << what << ", " << file << " (step " << b.step << "): " << a.parameters.size()
              << " parameters, " << (differ == 0 ? "bit-identical" : std::to_string(differ) + " differ") << "\n";
  }
  auto withoutTime = [](JsonLines l) {
    for (auto& r : l.records) r.erase("time");
    return l;
  };
  const JsonLines a = withoutTime(readJsonLines(shared().straight / "metrics.jsonl"));
  const JsonLines b = withoutTime(readJsonLines(run / "metrics.jsonl"));
  EXPECT_EQ(b.broken, 0) << what;
  EXPECT_FALSE(b.tornLast) << what;
  ASSERT_EQ(a.records.size(), b.records.size()) << what;
  for (size_t i = 0; i < a.records.size(); ++i) EXPECT_EQ(a.records[i], b.records[i]) << what << ", line " << i + 1;
}

// Every checkpoint in the run folder loads; returns latest.pt's step (-1: none).
int64_t expectCheckpointsLoad(const fs::path& run, const std::string& what) {
  int64_t latest = -1;
  std::error_code ec;
  for (fs::directory_iterator it(run / "checkpoints", ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() != ".pt") continue;
    try {
      const int64_t step = readCheckpoint(it->path()).step;
      if (it->path().filename() == "latest.pt") latest = step;
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": " << it->path() << " does not load: " << e.what();
    }
  }
  return latest;
}

// ---- killing a training ----------------------------------------------------------

enum class When { starting, stepping, writing, written };
const char* nameOf(When w) {
  switch (w) {
    case When::starting: return "while starting";
    case When::stepping: return "between steps";
    case When::writing: return "while a checkpoint is written";
    case When::written: return "just after a checkpoint was renamed into place";
  }
  return "?";
}

struct Moment {
  When when;
  int64_t afterStep = 0;  ///< once the process has logged this step (all but starting)
  int delayMs = 0;        ///< then this long (starting: after the process starts)
};

// The kinds: 3 each of stepping, writing and written and one of starting, in a
// random order; the steps spread over the run, in increasing order.
std::vector<Moment> drawMoments(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<When> kinds{When::starting, When::stepping, When::stepping, When::stepping, When::writing,
                          When::writing,  When::writing,  When::written,  When::written,  When::written};
  std::shuffle(kinds.begin(), kinds.end(), rng);
  std::uniform_int_distribution<int64_t> step(1, kSteps - 4);
  std::vector<int64_t> steps(kinds.size());
  for (auto& s : steps) s = step(rng);
  std::sort(steps.begin(), steps.end());
  std::vector<Moment> moments;
  for (size_t i = 0; i < kinds.size(); ++i) {
    Moment m{kinds[i], steps[i], 0};
    if (m.when == When::starting) m.delayMs = std::uniform_int_distribution<int>(0, 1500)(rng);
    if (m.when == When::stepping) m.delayMs = std::uniform_int_distribution<int>(0, 60)(rng);
    moments.push_back(m);
  }
  return moments;
}

// A `trj train` process on `run` and what it has done so far.
struct Child {
  int pid = -1;
  fs::path run;
  ino_t staleMetrics = 0;  ///< metrics.jsonl of the killed process, until the resume rewrites it
  std::optional<int> exitCode;

  /// The last step this process logged (nullopt before it logged or rewrote the log).
  std::optional<int64_t> step() {
    const fs::path metrics = run / "metrics.jsonl";
    struct stat now{};
    if (::stat(metrics.c_str(), &now) != 0 || now.st_ino == staleMetrics) return std::nullopt;
    if (now.st_ino != seenInode_ || now.st_size != seenSize_) {  // read again only when it changed
      seenInode_ = now.st_ino;
      seenSize_ = now.st_size;
      const JsonLines l = readJsonLines(metrics);
      seenStep_ = l.records.empty() ? std::nullopt : std::optional<int64_t>(l.records.back().value("step", int64_t(0)));
    }
    return seenStep_;
  }
  bool writingCheckpoint() const {
    for (const fs::path& t : temporariesIn(run))
      if (t.parent_path().filename() == "checkpoints" && temporaryPid(t) == pid) return true;
    return false;
  }
  /// Polls `done` every `pollUs` microseconds until it holds (true) or the process
  /// ends (false, exitCode set).
  template <class F>
  bool waitFor(F done, int pollUs = 200, double seconds = 300) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if ((exitCode = pollProcess(pid))) return false;
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::microseconds(pollUs));
    }
    ADD_FAILURE() << "process " << pid << " neither got there nor ended in " << seconds << " s";
    return false;
  }
  bool waitForStep(int64_t step) {
    return waitFor([&] { return this->step().value_or(-1) >= step; }, 1000);
  }

 private:
  ino_t seenInode_ = 0;
  off_t seenSize_ = -1;
  std::optional<int64_t> seenStep_;
};

}  // namespace

// The acceptance test of the hardening issue's crash-safety item.
TEST(TrainCrash, KilledAtTenRandomMomentsAndResumedEndsAsTheUninterruptedRun) {
  const auto started = std::chrono::steady_clock::now();
  const Shared& s = shared();
  const char* seedText = std::getenv("TRJ_KILL_SEED");
  const uint64_t seed = seedText ? std::strtoull(seedText, nullptr, 10) : 20261222;
  const std::vector<Moment> moments = drawMoments(seed);
  std::cout << "[ kill seed ] " << seed << " (TRJ_KILL_SEED=<n> for others); moments:";
  for (const Moment& m : moments)
    std::cout << "\n    " << nameOf(m.when)
              << (m.when == When::starting ? ", " + std::to_string(m.delayMs) + " ms after it starts"
                                           : ", after step " + std::to_string(m.afterStep) +
                                                 (m.delayMs ? " + " + std::to_string(m.delayMs) + " ms" : ""));
  std::cout << "\n";

  const fs::path run = s.dir / "killed", log = s.dir / "killed.log";
  int kills = 0, leftTemporaries = 0;
  for (size_t i = 0; i < moments.size(); ++i) {
    const Moment& m = moments[i];
    const std::string what = "kill " + std::to_string(i + 1) + " (" + nameOf(m.when) + ")";
    Child child;
    child.run = run;
    const bool resume = fs::exists(run / "checkpoints" / "latest.pt");
    // Killed before its first checkpoint, a run has nothing to resume: start it again.
    if (resume) child.staleMetrics = inodeOf(run / "metrics.jsonl");
    else fs::remove(run / "metrics.jsonl");
    const std::vector<fs::path> staleTemporaries = temporariesIn(run);
    child.pid = startProcess(trainArgv(run, resume ? "--resume" : "--overwrite"), log.string());
    bool reached = true;
    switch (m.when) {
      case When::starting: {
        const auto at = std::chrono::steady_clock::now() + std::chrono::milliseconds(m.delayMs);
        reached = child.waitFor([&] { return std::chrono::steady_clock::now() >= at; });
        break;
      }
      case When::stepping: {
        reached = child.waitForStep(m.afterStep);
        const auto at = std::chrono::steady_clock::now() + std::chrono::milliseconds(m.delayMs);
        if (reached) reached = child.waitFor([&] { return std::chrono::steady_clock::now() >= at; });
        break;
      }
      case When::writing:
        reached = child.waitForStep(m.afterStep) && child.waitFor([&] { return child.writingCheckpoint(); });
        break;
      case When::written: {
        reached = child.waitForStep(m.afterStep);
        const ino_t latest = inodeOf(run / "checkpoints" / "latest.pt"), best = inodeOf(run / "checkpoints" / "best.pt");
        if (reached)
          reached = child.waitFor([&] {
            return inodeOf(run / "checkpoints" / "latest.pt") != latest || inodeOf(run / "checkpoints" / "best.pt") != best;
          });
        break;
      }
    }
    const bool progressed = child.step().has_value();
    const std::optional<int64_t> loggedStep = child.step();
    if (reached) {
      signalProcess(child.pid, SIGKILL);
      child.exitCode = waitProcess(child.pid);
    }
    if (!reached && child.exitCode == 0) {
      std::cout << "[ kill " << i + 1 << " ] the run finished before the moment came\n";
      break;
    }
    ASSERT_EQ(child.exitCode.value_or(-1), 128 + SIGKILL) << what << ": the process ended by itself:\n" << slurp(log);
    ++kills;

    // No corrupt checkpoint, no partial line; a kill leaves at most its own temporaries.
    const int64_t latestStep = expectCheckpointsLoad(run, what);
    const JsonLines metrics = readJsonLines(run / "metrics.jsonl");
    EXPECT_EQ(metrics.broken, 0) << what;
    std::vector<std::string> left;
    for (const fs::path& t : temporariesIn(run)) {
      left.push_back(t.filename().string());
      if (temporaryPid(t) != child.pid && progressed)
        ADD_FAILURE() << what << ": " << t << ", left by an earlier process, was not removed when this one started";
    }
    leftTemporaries += int(left.size());
    std::cout << "[ kill " << i + 1 << " ] " << nameOf(m.when) << ": pid " << child.pid << " killed"
              << (loggedStep ? " after logging step " + std::to_string(*loggedStep) : " before logging a step")
              << "; latest.pt " << (latestStep < 0 ? "absent" : "at step " + std::to_string(latestStep))
              << (metrics.tornLast ? "; metrics.jsonl ends in a torn line" : "") << "; temporaries left: "
              << (left.empty() ? "none" : "");
    for (size_t k = 0; k < left.size(); ++k) std::cout << (k ? ", " : "") << left[k];
    std::cout << (staleTemporaries.empty() ? "" : " (" + std::to_string(staleTemporaries.size()) + " before it started)")
              << "\n";
  }
  EXPECT_EQ(kills, 10);
  std::cout << "[ killed ] " << kills << " times; " << leftTemporaries << " temporaries found after the kills\n";

  // Resumed to the end: what the uninterrupted run gave, and nothing left over.
  RunResult last = runTrj(trainArgs(run) + (fs::exists(run / "checkpoints" / "latest.pt") ? " --resume" : " --overwrite"));
  ASSERT_EQ(last.exitCode, 0) << last.err;
  EXPECT_TRUE(temporariesIn(run).empty()) << temporariesIn(run).front();
  EXPECT_TRUE(fs::exists(run / "loss.png"));
  expectSameAsStraight(run, "killed 10 times and resumed");
  std::cout << "[ measured ] " << std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()
            << " s for the kills and resumes\n";
}

TEST(TrainCrash, SigintWritesACheckpointAndExits130AndTheRunResumes) {
  const Shared& s = shared();
  const fs::path run = s.dir / "interrupted", log = s.dir / "interrupted.log";
  Child child;
  child.run = run;
  child.pid = startProcess(trainArgv(run, ""), log.string());
  ASSERT_TRUE(child.waitForStep(10)) << slurp(log);
  signalProcess(child.pid, SIGINT);
  std::optional<int> rc;
  for (int i = 0; i < 600 && !rc; ++i) {
    rc = pollProcess(child.pid);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!rc) {
    signalProcess(child.pid, SIGKILL);
    waitProcess(child.pid);
  }
  ASSERT_EQ(rc.value_or(-1), 130) << slurp(log);
  const std::string said = slurp(log);
  EXPECT_NE(said.find("interrupted"), std::string::npos) << said;
  EXPECT_NE(said.find("--resume"), std::string::npos) << said;
  // The checkpoint is of the step it stopped at, the last one logged.
  const JsonLines metrics = readJsonLines(run / "metrics.jsonl");
  ASSERT_FALSE(metrics.records.empty());
  const int64_t stoppedAt = metrics.records.back().at("step").get<int64_t>();
  EXPECT_EQ(readCheckpoint(run / "checkpoints" / "latest.pt").step, stoppedAt);
  EXPECT_LT(stoppedAt, kSteps);
  EXPECT_TRUE(temporariesIn(run).empty());
  std::cout << "[ interrupted ] at step " << stoppedAt << "\n";
  RunResult r = runTrj(trainArgs(run) + " --resume");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  expectSameAsStraight(run, "interrupted at step " + std::to_string(stoppedAt) + " and resumed");
}

TEST(TrainCrash, AFullDiskStopsWithExit3AndKeepsThePreviousCheckpoint) {
  const Shared& s = shared();
  ASSERT_GT(s.checkpointBytes, 0u);
  // Room for the config, the log and one checkpoint, not for a second one beside it
  // (a checkpoint is written whole to its temporary before it replaces the old).
  ScopedMount disk = ScopedMount::tmpfs(s.dir / "disk", s.checkpointBytes * 3 / 2);
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs (needs root): " << disk.why();
  const fs::path run = disk.dir() / "run";
  RunResult r = runTrj(trainArgs(run));
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find((run / "checkpoints").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  std::cout << "[ full disk ] " << r.err;
  EXPECT_TRUE(temporariesIn(run).empty()) << temporariesIn(run).front();
  const int64_t kept = expectCheckpointsLoad(run, "full disk");
  EXPECT_GT(kept, 0) << "the first checkpoint fits";
  const JsonLines metrics = readJsonLines(run / "metrics.jsonl");
  EXPECT_EQ(metrics.broken, 0);
  EXPECT_FALSE(metrics.tornLast);
  EXPECT_FALSE(fs::exists(run / "loss.png"));
  // With room again the run resumes from the checkpoint kept and ends as if nothing happened.
  ASSERT_TRUE(disk.resizeTmpfs(s.checkpointBytes * 8)) << "tmpfs remount with a larger size";
  RunResult again = runTrj(trainArgs(run) + " --resume");
  ASSERT_EQ(again.exitCode, 0) << again.err;
  expectSameAsStraight(run, "stopped by a full disk at step " + std::to_string(kept) + " and resumed");
}

TEST(TrainCrash, AReadOnlyRunFolderStopsWithExit2NamingIt) {
  const Shared& s = shared();
  // A new run where nothing can be written.
  ScopedMount ro = ScopedMount::tmpfs(s.dir / "ro", 1 << 20, /*readOnly=*/true);
  if (!ro.mounted()) GTEST_SKIP() << "cannot mount a read-only tmpfs (needs root): " << ro.why();
  RunResult r = runTrj(trainArgs(ro.dir() / "run"));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find((ro.dir() / "run").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Read-only file system"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(ro.dir()));
  std::cout << "[ read-only, new run ] " << r.err;

  // Resuming a run seen through a read-only bind mount.
  ScopedMount view = ScopedMount::readOnlyView(s.straight, s.dir / "view");
  if (!view.mounted()) GTEST_SKIP() << "cannot bind-mount read-only (needs root): " << view.why();
  auto listing = [](const fs::path& dir) {
    std::map<std::string, std::pair<uintmax_t, fs::file_time_type>> files;
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = {e.file_size(), e.last_write_time()};
    return files;
  };
  const auto before = listing(s.straight);
  RunResult resume = runTrj(trainArgs(view.dir()) + " --resume");
  EXPECT_EQ(resume.exitCode, 2) << resume.err;
  EXPECT_EQ(resume.errLines(), 1) << resume.err;
  EXPECT_NE(resume.err.find(view.dir().string()), std::string::npos) << resume.err;
  EXPECT_NE(resume.err.find("Read-only file system"), std::string::npos) << resume.err;
  EXPECT_TRUE(listing(s.straight) == before) << "the run folder changed";
  std::cout << "[ read-only, resume ] " << resume.err;
}

// The writers of a run folder, each on a full disk: config.json (writeFileAtomic),
// a metrics.jsonl append, loss.png.
TEST(TrainCrash, EveryRunFolderWriterFailsCleanlyOnAFullDisk) {
  const fs::path dir = tempDir("train-crash-writers") / "disk";
  ScopedMount disk = ScopedMount::tmpfs(dir, 256 << 10);
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs (needs root): " << disk.why();
  auto expectFailure = [](const std::function<void()>& write, const fs::path& file) {
    try {
      write();
      ADD_FAILURE() << file << ": written on a full disk";
    } catch (const RuntimeFailure& e) {
      EXPECT_NE(std::string(e.what()).find(file.string() + ": "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
      std::cout << "[ full disk ] " << e.what() << "\n";
    }
  };
  auto temporaries = [&] {
    std::vector<std::string> t;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().find(".tmp-") != std::string::npos) t.push_back(e.path().string());
    return t;
  };

  // A JSON file replaced atomically (config.json, the result, manifests): the old
  // content stays.
  const fs::path config = dir / "config.json";
  writeFileAtomic(config.string(), std::string("{\"old\": true}\n"));
  fillLeaving(dir, 0);
  expectFailure([&] { writeFileAtomic(config.string(), std::string(64 << 10, ' ') + "{}\n"); }, config);
  EXPECT_EQ(slurp(config), "{\"old\": true}\n");
  EXPECT_TRUE(temporaries().empty());

  // loss.png, from a log written before the disk filled.
  fs::remove(dir / "filler");
  const fs::path metricsPath = dir / "metrics.jsonl";
  {
    MetricsLog metrics(metricsPath.string(), false, 0);
    for (int step = 1; step <= 20; ++step) metrics.write(step, 1, 1.0 / step, 0.5 / step, 0.1, 0.01, 1e-3, step);
  }
  fillLeaving(dir, 0);
  expectFailure([&] { plotMetricsLog(metricsPath.string(), (dir / "loss.png").string()); }, dir / "loss.png");
  EXPECT_FALSE(fs::exists(dir / "loss.png"));
  EXPECT_TRUE(temporaries().empty());

  // metrics.jsonl appends until the disk is full: the line that does not fit is
  // taken back whole, so the log ends in the last line written.
  fs::remove(dir / "filler");
  fs::remove(metricsPath);
  fillLeaving(dir, 4096);  // one page of tmpfs
  int written = 0;
  expectFailure(
      [&] {
        MetricsLog metrics(metricsPath.string(), false, 0);
        for (int step = 1; step <= 1000; ++step, ++written)
          metrics.write(step, 1, 1.0 / step, 0.5 / step, 0.1, 0.01, 1e-3, 0.25 * step);
      },
      metricsPath);
  const JsonLines lines = readJsonLines(metricsPath);
  EXPECT_GT(written, 10);
  EXPECT_EQ(int(lines.records.size()), written);
  EXPECT_EQ(lines.broken, 0);
  EXPECT_FALSE(lines.tornLast);
  std::cout << "[ full disk ] metrics.jsonl kept its " << written << " whole lines\n";
}

// A process killed after the checkpoint that ends a run early (early_stop_vertex_loss
// here; validation patience alike) is resumed to nothing more: the checkpoint says
// training is over, as reaching max_steps does.
TEST(TrainCrash, AnEarlyStoppedRunResumedTrainsNoMore) {
  const fs::path run = shared().dir / "early";
  const std::string args = trainArgs(run) + " --set early_stop_vertex_loss=10";  // met by the first epoch
  RunResult first = runTrj(args);
  ASSERT_EQ(first.exitCode, 0) << first.err;
  const int64_t stopped = readCheckpoint(run / "checkpoints" / "latest.pt").step;
  EXPECT_EQ(stopped, 6) << "one epoch of 6 steps";
  RunResult again = runTrj(args + " --resume");
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_EQ(readCheckpoint(run / "checkpoints" / "latest.pt").step, stopped);
  EXPECT_EQ(readJsonLines(run / "metrics.jsonl").records.size(), size_t(stopped));
}

// What a killed writer leaves is removed when a run folder is opened, and only that.
TEST(TrainCrash, StaleTemporariesOfEndedProcessesAreRemoved) {
  const fs::path dir = tempDir("train-crash-stale");
  const int ended = startProcess({"/bin/true"}, (dir / "true.log").string());
  waitProcess(ended);
  const fs::path stale = dir / ("latest.pt.tmp-" + std::to_string(ended) + "-3");
  const fs::path live = dir / ("latest.pt.tmp-" + std::to_string(::getpid()) + "-0");
  const fs::path user = dir / "notes.tmp-draft";
  // A retarget's staging folder and an earlier result on its way out (replaceFolder).
  const fs::path staged = dir / ("body.tmp-" + std::to_string(ended) + "-1");
  const fs::path old = dir / ("body.tmp-" + std::to_string(ended) + "-2.old");
  const fs::path liveStage = dir / ("walk.tmp-" + std::to_string(::getpid()) + "-4");
  for (const fs::path& p : {stale, live, user, staged / "animation.pc2", old / "summary.json", liveStage / "x"}) {
    fs::create_directories(p.parent_path());
    writeTextFile(p, "x");
  }
  std::vector<std::string> removed = removeStaleTemporaries(dir.string());
  std::sort(removed.begin(), removed.end());
  std::vector<std::string> expected{staged.string(), old.string(), stale.string()};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(removed, expected);
  for (const fs::path& p : {stale, staged, old}) EXPECT_FALSE(fs::exists(p)) << p;
  for (const fs::path& p : {live, user, liveStage}) EXPECT_TRUE(fs::exists(p)) << p;
}
