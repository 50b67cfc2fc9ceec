#include "trj/data/make_dataset.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <optional>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>

#include <spdlog/spdlog.h>

#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/body/builtin_body.hpp"
#include "trj/body/bvh_to_smpl.hpp"
#include "trj/body/capture_noise.hpp"
#include "trj/body/pose_coverage.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/body/rotation.hpp"
#include "trj/body/soft_tissue.hpp"
#include "trj/core/error.hpp"
#include "trj/core/glob.hpp"
#include "trj/core/progress.hpp"
#include "trj/core/threads.hpp"
#include "trj/io/bvh.hpp"
#include "trj/io/dataset.hpp"

namespace fs = std::filesystem;

namespace trj {

void SoftTissueConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "simulate soft tissue on top of skinning");
  v.field("frequency", frequency, "spring natural frequency, Hz", positive());
  v.field("damping", damping, "damping ratio", nonNegative());
  v.field("amplitude", amplitude, "scale of the softness map", nonNegative());
}

void CaptureNoiseConfig::visit(ConfigVisitor& v) {
  v.field("rotation_deg", rotation_deg, "capture-like noise: sd of each joint's rotation per frame and axis, degrees",
          Range{0, 30});
  v.field("translation_mm", translation_mm, "capture-like noise: sd of the root translation per frame and axis, mm",
          Range{0, 1000});
}

void BvhClipsConfig::visit(ConfigVisitor& v) {
  v.field("train", train, "BVH files or globs posed on the training subjects");
  v.field("test", test, "BVH files or globs posed on the held-out subjects only");
  v.field("joint_map", joint_map, "joint-name map JSON (empty: configs/joint_maps/cmu.json)");
  v.field("cut_frames", cut_frames, "cut training clips into pieces of this many frames (0: whole)", Range{0, 100000});
  v.field("category", category, "category of every clip (empty: mocap_<file stem>)");
  v.field("skip_missing", skip_missing, "skip listed files that do not exist (with a warning)");
  if (v.reading() && cut_frames == 1) throw InputError(v.origin(), "key '" + v.fullKey("cut_frames") + "' must be 0 or at least 2");
}

void BuiltinSourceConfig::visit(ConfigVisitor& v) {
  v.field("faces", faces, "triangles of the built-in body (snapped to 500 n^2)", Range{100, 40000});
  v.field("train_subjects", train_subjects, "body shapes in the train split", Range{1, 10000});
  v.field("test_subjects", test_subjects, "held-out body shapes", Range{0, 10000});
  v.field("val_subjects", val_subjects, "held-out body shapes of the val split", Range{0, 10000});
  v.field("seed", seed, "subjects' shapes and styles", nonNegative());
  v.field("beta_stddev", beta_stddev, "betas standard deviation", nonNegative());
  v.field("categories", categories, "built-in motions to generate");
  v.field("test_categories", test_categories, "built-in motions posed on the held-out (val, test) subjects only");
  v.field("sequences_per_category", sequences_per_category, "sequences per subject and motion", Range{1, 1000});
  v.field("coverage_sequences", coverage_sequences, "coverage sequences per subject", Range{1, 10000});
  v.field("coverage_frames", coverage_frames, "frames of each coverage sequence", Range{2, 100000});
  v.field("frames", frames, "frames of activity per sequence", Range{2, 100000});
  v.field("hold_frames", hold_frames, "frames easing into rest and holding it", nonNegative());
  v.field("fps", fps, "frames per second", Range{1, 1000});
  v.field("variation", variation, "per-subject motion variation", nonNegative());
  v.section("soft_tissue", soft_tissue);
  v.section("capture_noise", capture_noise);
  v.section("bvh", bvh);
  if (v.reading()) {
    auto names = builtinMotionNames();
    std::vector<std::string> all = categories;
    all.insert(all.end(), test_categories.begin(), test_categories.end());
    for (const auto& c : all)
      if (std::find(names.begin(), names.end(), c) == names.end()) {
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        std::string hint = didYouMean(c, names);
        throw InputError(v.origin(), "key '" + v.fullKey("categories") + "': unknown motion '" + c + "' (one of " + list + ")" +
                                         (hint.empty() ? "" : ", did you mean '" + hint + "'?"));
      }
    for (const auto& c : test_categories)
      if (std::find(categories.begin(), categories.end(), c) != categories.end())
        throw InputError(v.origin(), "key '" + v.fullKey("test_categories") + "': '" + c +
                                         "' is also in '" + v.fullKey("categories") + "' (a motion is either trained on or held out)");
    if (categories.empty() && bvh.train.empty() && bvh.test.empty())
      throw InputError(v.origin(), "key '" + v.fullKey("categories") + "' is empty and there are no BVH clips");
  }
}

void AmassSourceConfig::visit(ConfigVisitor& v) {
  v.field("body_model", body_model, "SMPL-H model .npz");
  v.field("dmpl", dmpl, "DMPL .npz (optional)");
  v.field("motions", motions, "AMASS .npz files or globs");
  v.field("fps", fps, "resample to this rate", Range{1, 1000});
  v.field("max_frames", max_frames, "cut longer sequences (0: keep)", nonNegative());
  v.field("test_subjects", test_subjects, "subjects (parent folders) held out for the test split");
  v.field("category_keywords", category_keywords, "a file's category is the first keyword in its name");
}

void MakeDatasetConfig::visit(ConfigVisitor& v) {
  v.field("source", source, "where the sequences come from", {"builtin", "amass"});
  v.field("out", out, "dataset folder");
  v.field("compress", compress, "deflate sequence files");
  v.section("builtin", builtin);
  v.section("amass", amass);
  if (v.reading() && source == "amass") {
    if (amass.body_model.empty()) throw InputError(v.origin(), "key 'amass.body_model' is required for source \"amass\"");
    if (amass.motions.empty()) throw InputError(v.origin(), "key 'amass.motions' is required for source \"amass\"");
  }
}

namespace {

// World-space frames -> the canonical frame (root orientation zeroed, no translation).
void toCanonical(std::vector<Vertices>& frames, const RowMatrixXd& poses, const RowMatrixXd& trans,
                 const Eigen::RowVector3d& rootRest, Sequence& out) {
  const int T = int(frames.size()), V = int(frames[0].rows());
  out.vertices.resize(size_t(T) * V * 3);
  for (int t = 0; t < T; ++t) {
    Eigen::Matrix3d R = axisAngleToMatrix(poses.row(t).segment<3>(0).transpose());
    Eigen::RowVector3d shift = trans.row(t) + rootRest;
    for (int v = 0; v < V; ++v) {
      Eigen::RowVector3d p = (frames[size_t(t)].row(v) - shift) * R + rootRest;  // R^T applied to a row
      for (int d = 0; d < 3; ++d) out.vertices[(size_t(t) * V + v) * 3 + d] = float(p[d]);
    }
  }
}

Sequence makeSequence(const BodyModel& model, const Eigen::VectorXd& softness, const Eigen::VectorXd& betas,
                      const Motion& motion, const SoftTissueConfig* soft, const RowMatrixXd& dmpls) {
  BodyPoser poser(model, betas);
  std::vector<Vertices> frames = poser.poseSequence(motion.poses, motion.trans, dmpls);
  if (soft && soft->enabled) {
    SoftTissueParams p;
    p.frequency = soft->frequency;
    p.dampingRatio = soft->damping;
    p.amplitude = soft->amplitude;
    frames = applySoftTissue(frames, motion.fps, softness, model.faces, p);
  }
  Sequence s;
  s.rest = {poser.shapedVertices(), model.faces};
  toCanonical(frames, motion.poses, motion.trans, poser.restJoints().row(0), s);
  s.poses = motion.poses;
  s.poses.leftCols(3).setZero();
  s.rootOrient = motion.poses.leftCols(3);
  s.trans = motion.trans;
  s.betas = betas;
  s.fps = motion.fps;
  s.category = motion.category;
  return s;
}

// Runs job(i) for i in [0, n) on workerThreads() threads; calls done(i, result) in
// index order on the calling thread (so the dataset is written in a fixed order).
template <typename Job, typename Done>
void parallelOrdered(int n, const Job& job, const Done& done) {
  using Result = decltype(job(0));
  const int threads = std::max(1, std::min(workerThreads(), n));
  std::vector<std::optional<Result>> results(static_cast<size_t>(n));
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  std::mutex m;
  std::condition_variable cv;
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int i; (i = next++) < n;) {
      std::optional<Result> r;
      std::exception_ptr e;
      try {
        r = job(i);
      } catch (...) {
        e = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      results[size_t(i)] = std::move(r);
      errors[size_t(i)] = e;
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  std::thread own(worker);
  std::exception_ptr first;
  for (int i = 0; i < n; ++i) {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return results[size_t(i)].has_value() || errors[size_t(i)]; });
    if (errors[size_t(i)]) {
      if (!first) first = errors[size_t(i)];
      next = n;  // stop handing out work
      continue;
    }
    Result r = std::move(*results[size_t(i)]);
    results[size_t(i)].reset();
    lock.unlock();
    if (!first) {
      try {
        done(i, r);
      } catch (...) {
        first = std::current_exception();
        next = n;
      }
    }
  }
  own.join();
  for (auto& t : pool) t.join();
  if (first) std::rethrow_exception(first);
}

// The mean body's rest joints (J x 3 metres), stored in the manifest so that
// retargeting can convert BVH clips onto the skeleton the networks learnt.
nlohmann::json jointsJson(const RowMatrixXd& J) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index j = 0; j < J.rows(); ++j) out.push_back({J(j, 0), J(j, 1), J(j, 2)});
  return out;
}

// Makes sequences 0..n-1 with `make` on the worker threads and writes them in
// order, then the manifest.
MakeDatasetResult writeSequences(DatasetWriter& writer, int n, const std::function<Sequence(int)>& make,
                                 bool compress, bool showProgress) {
  Progress progress("make-dataset", n, "sequences", showProgress);
  MakeDatasetResult r;
  parallelOrdered(n, make, [&](int, const Sequence& s) {
    writer.add(s, compress);
    r.sequences++;
    r.frames += s.frames();
    progress.tick();
  });
  r.manifest = writer.finish();
  return r;
}

// A clip's category: the configured one, or "mocap_<file stem>" (characters other
// than letters, digits, '_' and '-' become '_').
std::string clipCategory(const BvhClipsConfig& c, const std::string& path) {
  if (!c.category.empty()) return c.category;
  std::string name = "mocap_" + fs::path(path).stem().string();
  for (auto& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
  return name;
}

// The BVH clips of one split converted onto the built-in skeleton at `fps`, train
// clips cut into pieces of cut_frames (a last piece shorter than half of that is
// dropped). Throws InputError for a clip listed in both splits.
struct ClipPiece { std::string category, name; Motion motion; };
std::vector<ClipPiece> loadClips(const BvhClipsConfig& c, const std::vector<std::string>& globs, bool train,
                                 const RowMatrixXd& restJoints, double fps) {
  std::vector<ClipPiece> pieces;
  auto expand = [&](const std::vector<std::string>& patterns) {
    if (!c.skip_missing) return expandGlobs(patterns, "BVH clip");
    std::vector<std::string> present;
    for (const auto& p : patterns) {
      try {
        for (const auto& f : expandGlobs({p}, "BVH clip")) present.push_back(f);
      } catch (const InputError&) {
        spdlog::warn("make-dataset: BVH clip '{}' not found, skipped (builtin.bvh.skip_missing)", p);
      }
    }
    return present;
  };
  std::vector<std::string> files = expand(globs);
  if (files.empty()) return pieces;
  if (train && !c.test.empty()) {
    std::vector<std::string> test = expand(c.test);
    for (const auto& f : files)
      for (const auto& t : test) {
        std::error_code ec;
        if (fs::equivalent(f, t, ec))
          throw InputError(f, "listed under both builtin.bvh.train and builtin.bvh.test; an evaluation clip must not be trained on");
      }
  }
  const JointMap map = loadJointMap(c.joint_map.empty() ? defaultJointMapPath() : c.joint_map);
  for (const auto& f : files) {
    BvhToSmplOptions bo;
    bo.targetFps = fps;
    Motion m = bvhToSmpl(readBvh(f), map, smplSkeleton(), restJoints, bo);
    const std::string category = clipCategory(c, f);
    const std::string stem = clipCategory(BvhClipsConfig{}, f).substr(6);
    const int T = m.numFrames(), n = train && c.cut_frames > 0 ? c.cut_frames : T;
    for (int start = 0, k = 0; start < T; start += n, ++k) {
      const int len = std::min(n, T - start);
      if (len < 2 || (k > 0 && 2 * len < n)) break;
      ClipPiece p;
      p.category = category;
      p.name = stem + (n < T ? "_" + std::to_string(k) : "");
      p.motion = m;
      p.motion.poses = m.poses.middleRows(start, len);
      p.motion.trans = m.trans.middleRows(start, len);
      p.motion.trans.rowwise() -= m.trans.row(start);  // each piece starts at the origin
      p.motion.trans.col(1).array() += m.trans(start, 1);  // but keeps its height
      p.motion.category = category;
      pieces.push_back(std::move(p));
    }
  }
  return pieces;
}

MakeDatasetResult makeBuiltin(const MakeDatasetConfig& cfg, bool overwrite, bool showProgress) {
  const auto& b = cfg.builtin;
  BuiltinBodyOptions bo;
  bo.targetFaces = b.faces;
  BuiltinBody body = makeBuiltinBody(bo);
  const RowMatrixXd meanJoints = restJoints(body.model, Eigen::VectorXd());
  const std::vector<ClipPiece> trainClips = loadClips(b.bvh, b.bvh.train, true, meanJoints, b.fps);
  const std::vector<ClipPiece> testClips = loadClips(b.bvh, b.bvh.test, false, meanJoints, b.fps);
  // A job is a built-in motion (clip < 0) or a clip piece of its split.
  struct Job { std::string subject, split, category; Eigen::VectorXd betas; uint64_t motionSeed; int index, count, clip; };
  std::vector<Job> jobs;
  // Subjects in order: train, test, val (so adding val subjects keeps the others).
  const int nTrain = b.train_subjects, nTest = b.test_subjects;
  for (int s = 0; s < nTrain + nTest + b.val_subjects; ++s) {
    const std::string split = s < nTrain ? "train" : s < nTrain + nTest ? "test" : "val";
    const int index = s < nTrain ? s : s < nTrain + nTest ? s - nTrain : s - nTrain - nTest;
    char name[24];
    std::snprintf(name, sizeof name, "%s%02d", split.c_str(), index);
    uint64_t subjectSeed = uint64_t(b.seed) * 7919u + uint64_t(s) * 104729u + 17u;
    Eigen::VectorXd betas = sampleBuiltinBetas(subjectSeed, kBuiltinShapeCount, b.beta_stddev);
    std::vector<std::string> motions = b.categories;
    if (split != "train") motions.insert(motions.end(), b.test_categories.begin(), b.test_categories.end());
    for (size_t c = 0; c < motions.size(); ++c) {
      const int count = motions[c] == "coverage" ? b.coverage_sequences : b.sequences_per_category;
      for (int k = 0; k < count; ++k)
        jobs.push_back({name, split, motions[c], betas, subjectSeed * 31u + uint64_t(c) * 1009u + uint64_t(k), k, count, -1});
    }
    if (split == "val") continue;  // evaluation clips are for the test split only
    const auto& clips = split == "test" ? testClips : trainClips;
    for (size_t c = 0; c < clips.size(); ++c) jobs.push_back({name, split, clips[c].category, betas, 0, 0, 1, int(c)});
  }
  nlohmann::json extra = {{"source", "builtin"},
                          {"config", configToJson(cfg)},
                          {"body", {{"faces", body.model.faces.rows()}, {"vertices", body.model.numVertices()}}},
                          {"rest_joints", jointsJson(meanJoints)}};
  DatasetWriter writer(cfg.out, smplSkeleton(), extra, overwrite);
  return writeSequences(
      writer, int(jobs.size()),
      [&](int i) {
        const Job& j = jobs[size_t(i)];
        std::string name = j.subject + "_";
        Motion m;
        if (j.clip >= 0) {
          const ClipPiece& p = (j.split == "test" ? testClips : trainClips)[size_t(j.clip)];
          m = p.motion;
          name += p.name;
        } else {
          const int frames = j.category == "coverage" ? b.coverage_frames : b.frames;
          m = makeBuiltinMotion(j.category, frames, b.fps, j.motionSeed, b.variation, b.hold_frames);
          if (std::find(b.categories.begin(), b.categories.end(), j.category) != b.categories.end())
            m = withCaptureNoise(m, {b.capture_noise.rotation_deg, b.capture_noise.translation_mm}, j.motionSeed);
          name += j.category + (j.count > 1 ? "_" + std::to_string(j.index) : "");
        }
        Sequence s = makeSequence(body.model, body.softness, j.betas, m, &b.soft_tissue, RowMatrixXd());
        s.subject = j.subject;
        s.split = j.split;
        s.name = name;
        return s;
      },
      cfg.compress, showProgress);
}

MakeDatasetResult makeAmass(const MakeDatasetConfig& cfg, bool overwrite, bool showProgress) {
  const auto& a = cfg.amass;
  BodyModel model = loadBodyModel(a.body_model);
  if (!a.dmpl.empty()) loadDmpl(model, a.dmpl);
  std::vector<std::string> files = expandGlobs(a.motions, "motion file");
  nlohmann::json extra = {{"source", "amass"}, {"config", configToJson(cfg)},
                          {"rest_joints", jointsJson(restJoints(model, Eigen::VectorXd()))}};
  DatasetWriter writer(cfg.out, model.skeleton, extra, overwrite);
  return writeSequences(
      writer, int(files.size()),
      [&](int i) {
        const std::string& path = files[size_t(i)];
        Motion m = resample(loadAmass(path), a.fps);
        if (a.max_frames > 0 && m.numFrames() > a.max_frames) {
          m.poses.conservativeResize(a.max_frames, Eigen::NoChange);
          m.trans.conservativeResize(a.max_frames, Eigen::NoChange);
          if (m.dmpls.rows() > 0) m.dmpls.conservativeResize(a.max_frames, Eigen::NoChange);
        }
        RowMatrixXd poses = mapPoses(m.poses, m.skeleton, model.skeleton, path);
        m.poses = poses;
        std::string subject = fs::path(path).parent_path().filename().string();
        std::string stem = fs::path(path).stem().string();
        std::string lower = stem;
        std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
        m.category = "other";
        for (const auto& k : a.category_keywords)
          if (lower.find(k) != std::string::npos) { m.category = k; break; }
        Eigen::VectorXd softness;  // AMASS soft tissue comes from DMPL, not from springs
        Sequence s = makeSequence(model, softness, m.betas, m, nullptr, model.dmpl_eigvec.size() ? m.dmpls : RowMatrixXd());
        s.subject = subject;
        s.split = std::find(a.test_subjects.begin(), a.test_subjects.end(), subject) != a.test_subjects.end() ? "test" : "train";
        s.name = subject + "_" + stem;
        for (auto& ch : s.name) if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
        return s;
      },
      cfg.compress, showProgress);
}

}  // namespace

MakeDatasetResult makeDataset(const MakeDatasetConfig& cfg, bool overwrite, bool showProgress) {
  auto t0 = std::chrono::steady_clock::now();
  MakeDatasetResult r = cfg.source == "builtin" ? makeBuiltin(cfg, overwrite, showProgress)
                                                : makeAmass(cfg, overwrite, showProgress);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace trj
