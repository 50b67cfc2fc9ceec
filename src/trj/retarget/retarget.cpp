#include "trj/retarget/retarget.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "trj/body/pose_coverage.hpp"
#include "trj/body/pose_features.hpp"
#include "trj/body/rotation.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/outputs.hpp"
#include "trj/core/error.hpp"
#include "trj/core/glob.hpp"
#include "trj/core/memory.hpp"
#include "trj/core/progress.hpp"
#include "trj/core/project_file.hpp"
#include "trj/io/gltf.hpp"
#include "trj/io/mesh_import.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"
#include "trj/nn/runtime.hpp"
#include "trj/render/animation.hpp"
#include "trj/render/preview.hpp"
#include "trj/retarget/animate.hpp"
#include "trj/retarget/motion_source.hpp"
#include "trj/retarget/shipped_models.hpp"
#include "trj/retarget/target_mesh.hpp"
#include "trj/train/checkpoint.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::RowVector3d vec3(const nlohmann::json& j, const std::string& key, const std::string& where) {
  try {
    const auto& a = j.at(key);
    return Eigen::RowVector3d(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
  } catch (const nlohmann::json::exception&) {
    throw InputError(where, "checkpoint lacks train_stats." + key + " (trained by an older trj?)");
  }
}

// Vertices of the main component nearest to `root`: their mean is held at its
// rest place in every frame, like the pelvis in the training frame.
std::vector<int> rootAnchor(const TargetMesh& t, const Eigen::RowVector3d& root) {
  std::vector<std::pair<double, int>> d;
  for (int v = 0; v < t.prepared.numVertices(); ++v)
    if (t.component[size_t(v)] == t.mainComponent) d.push_back({(t.prepared.V.row(v) - root).squaredNorm(), v});
  size_t k = std::max<size_t>(8, d.size() / 50);
  k = std::min(k, d.size());
  std::partial_sort(d.begin(), d.begin() + long(k), d.end());
  std::vector<int> out;
  for (size_t i = 0; i < k; ++i) out.push_back(d[i].second);
  return out;
}

}  // namespace

std::string shippedGeneralModel() { return projectFile("models/general/trj.pt"); }

CheckpointChoice chooseCheckpoint(const std::vector<std::string>& candidates, const std::string& motion) {
  if (candidates.empty()) throw InputError("retarget", "no checkpoint to choose from");
  const std::string name = motion.rfind("builtin:", 0) == 0 ? motion.substr(8) : motion;
  const bool builtin = isBuiltinMotion(name);
  std::vector<LoadedCheckpoint> loaded;
  for (const auto& c : candidates) loaded.push_back(loadCheckpoint(c));
  size_t best = 0, bestFit = kOtherFit + 1;
  for (size_t i = 0; i < candidates.size(); ++i) {
    const size_t fit = motionFit(loaded[i].config.data.categories, motion);
    if (fit < bestFit) best = i, bestFit = fit;
  }
  CheckpointChoice choice{candidates[best], "", false, std::move(loaded[best])};
  if (bestFit < kGeneralFit) {
    choice.reason = "trained on the motion's category '" + name + "'";
  } else if (bestFit == kGeneralFit) {
    choice.reason = std::string("a general model (trained on every category), for ") +
                    (builtin ? "'" + name + "', which no candidate was trained on alone" : "a motion that is not a built-in category");
  } else {
    std::string list;
    for (const auto& x : choice.checkpoint.config.data.categories) list += (list.empty() ? "" : ", ") + x;
    choice.reason = "trained on " + list + " only: a motion outside those may come out as one of them; "
                    "give a general model (" + shippedGeneralModel() + ") among the checkpoints";
    choice.warning = true;
  }
  return choice;
}

double retargetMemoryEstimate(int64_t faces, const ModelConfig& mc) {
  int widest = 0;
  for (const auto* hidden : {&mc.posing_hidden, &mc.residual_hidden})
    for (int h : *hidden) widest = std::max(widest, h);
  return 320e6 + double(faces) * (14e3 + 41.0 * widest);
}

std::vector<nlohmann::json> retarget(const RetargetConfig& cfgIn, bool progress, bool overwrite) {
  RetargetConfig cfg = cfgIn;
  std::vector<std::string> candidates;
  if (!cfg.checkpoint.empty()) candidates.push_back(cfg.checkpoint);
  candidates.insert(candidates.end(), cfg.checkpoints.begin(), cfg.checkpoints.end());
  if (!cfg.model.empty() && !candidates.empty())
    throw InputError("retarget", "give a checkpoint (--checkpoint) or a shipped model (--model), not both");
  if (candidates.empty()) candidates = shippedCandidates(cfg.model, cfg.motion, shippedGeneralModel());
  CheckpointChoice choice = chooseCheckpoint(candidates, cfg.motion);
  cfg.checkpoint = choice.path;
  if (choice.warning) spdlog::warn("retarget: {}: {}", choice.path, choice.reason);
  else if (candidates.size() > 1 || cfgIn.checkpoint.empty()) spdlog::info("retarget: using {} ({})", choice.path, choice.reason);
  if (cfg.meshes.empty()) throw InputError("retarget", "no target mesh given (--mesh or key 'meshes')");
  std::vector<std::string> meshPaths = expandGlobs(cfg.meshes, "mesh file");
  // Each mesh gets <out>/<file name>: two meshes with one name would overwrite each other.
  for (size_t i = 0; i < meshPaths.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (fs::path(meshPaths[i]).stem() == fs::path(meshPaths[k]).stem())
        throw InputError(meshPaths[i], "has the same file name as " + meshPaths[k] +
                                           " (outputs go to <out>/<name>/); rename one or retarget them separately");
  // What a retarget killed mid-mesh left: its staging folders.
  for (const std::string& stale : removeStaleTemporaries(cfg.out))
    spdlog::info("removed {}, left by an interrupted retarget", stale);
  // Nothing is replaced unless asked: every mesh's folder is checked before any work.
  for (const std::string& m : meshPaths)
    refuseToReplace((fs::path(cfg.out) / fs::path(m).stem()).string(), overwrite,
                    "holds an earlier result of this mesh");
  auto t0 = std::chrono::steady_clock::now();
  LoadedCheckpoint ck = std::move(choice.checkpoint);
  TrjModel model = ck.model;
  model->eval();
  const ModelConfig& mc = ck.config.model;
  const nlohmann::json& stats = ck.meta.value("train_stats", nlohmann::json::object());
  Eigen::RowVector3d bboxMin = vec3(stats, "bbox_min", cfg.checkpoint), bboxMax = vec3(stats, "bbox_max", cfg.checkpoint);
  MotionSourceOptions mo;
  mo.skeleton.names = ck.meta.at("skeleton").at("names").get<std::vector<std::string>>();
  mo.skeleton.parents = ck.meta.at("skeleton").at("parents").get<std::vector<int>>();
  const auto& rj = stats.value("rest_joints", nlohmann::json::array());
  mo.restJoints.resize(Eigen::Index(rj.size()), 3);
  for (size_t j = 0; j < rj.size(); ++j)
    for (int d = 0; d < 3; ++d) mo.restJoints(Eigen::Index(j), d) = rj[j][size_t(d)].get<double>();
  mo.fps = stats.value("fps", 30.0);
  mo.jointMap = cfg.joint_map;
  mo.frames = cfg.frames;
  mo.seed = uint64_t(cfg.seed);
  Motion motion = loadSourceMotion(cfg.motion, mo);
  const int T = motion.numFrames();
  RowMatrixXd zeroed = motion.poses;
  zeroed.leftCols(3).setZero();
  RowMatrixXd pf = poseFeatures(zeroed, mc.pose, mo.skeleton.parents);
  if (pf.cols() != ck.poseDim)
    throw InputError(cfg.motion, "motion gives " + std::to_string(pf.cols()) + " pose values per frame, the checkpoint expects " +
                                     std::to_string(ck.poseDim));
  torch::Tensor poses = torch::from_blob(pf.data(), {pf.rows(), pf.cols()}, torch::kDouble).to(torch::kFloat);
  const Eigen::RowVector3d root = mo.restJoints.rows() > 0 ? Eigen::RowVector3d(mo.restJoints.row(0))
                                                           : Eigen::RowVector3d(0.5 * (bboxMin + bboxMax));
  double setupSeconds = seconds(t0);

  // One mesh, start to finish: its outputs and its summary. Safe to run for several
  // meshes at once: the model, motion and config are only read.
  auto retargetOne = [&](const std::string& path, bool meshProgress) -> nlohmann::json {
    auto tm = std::chrono::steady_clock::now();
    MeshImportOptions io;
    io.name = cfg.mesh.name;
    io.units = cfg.mesh.units;
    io.upAxis = cfg.mesh.up_axis;
    const ImportedMesh input = readMesh(path, io);
    for (const auto& n : input.notes) spdlog::info("{}: {}", path, n);
    if (!input.toYUp.isIdentity()) spdlog::info("{}: up axis {} ({}): turned Y up for the networks", path, input.upAxis, input.upAxisSource);
    MeshPreparation how;
    how.toYUp = input.toYUp;
    how.weldTolerance = cfg.mesh.weld_tolerance;
    TargetMesh target = prepareTargetMesh(input.mesh, path, bboxMin, bboxMax, how);
    for (const auto& w : target.warnings) spdlog::warn("{}: {}", path, w);
    // animation.glb is Y up (glTF's convention) and, unless asked otherwise, in metres.
    const double glbScale = cfg.outputs.gltf_units == "metres" ? input.metresPerUnit : 1.0;
    const Eigen::Matrix3d toGlb = glbScale * input.toYUp;
    auto yUp = [&](const Vertices& X) -> Vertices { return X * input.toYUp.transpose(); };
    {  // Refused before its operators are built. The process (and its 320 MB) is already
       // running; the meshes retargeted at once share what is left.
      const int64_t F = target.prepared.numFaces();
      const double perMesh = retargetMemoryEstimate(F, mc) - 320e6;
      requireMemory(perMesh * std::max(1, std::min<int>(cfg.jobs, int(meshPaths.size()))), path,
                    "to retarget its " + std::to_string(F) + " faces" + (cfg.jobs > 1 ? " (with --jobs)" : ""));
    }
    MeshFeatures features = buildMeshFeatures(target.prepared, mc, cfg.wks_cache, path);
    double prepSeconds = seconds(tm);
    torch::Tensor betas;
    std::string betaSource;
    if (!cfg.betas.empty()) {
      betas = torch::tensor(std::vector<float>(cfg.betas.begin(), cfg.betas.end()));
      betaSource = "config";
    } else if (mc.beta_predictor) {
      torch::NoGradGuard g;
      betas = model->predictBetas(features);
      betaSource = "predicted";
    } else {
      betas = torch::zeros({mc.beta_dims});
      betaSource = "zero (no beta-predictor in the checkpoint)";
    }
    std::vector<int> anchor = rootAnchor(target, root);
    Eigen::RowVector3d anchorRest = Eigen::RowVector3d::Zero();
    for (int v : anchor) anchorRest += target.prepared.V.row(v);
    anchorRest /= double(anchor.size());

    std::string stem = fs::path(path).stem().string();
    // The mesh's outputs are written into a staging folder beside <out>/<name>/
    // and moved there when all are done: the folder never holds a mix of this run's
    // files and an earlier one's, and a failure leaves what was there untouched.
    const fs::path dir = fs::path(cfg.out) / stem;
    const fs::path stage = temporaryPathFor(dir.string());
    std::error_code ec;
    fs::create_directories(stage, ec);
    if (ec) throw RuntimeFailure(dir.string() + ": cannot create the output folder: " + ec.message());
    struct Cleanup {
      fs::path stage;
      bool armed = true;
      ~Cleanup() {
        std::error_code e;
        if (armed) fs::remove_all(stage, e);
      }
    } cleanup{stage};
    const int Vout = target.original.numVertices();
    std::unique_ptr<Pc2StreamWriter> pc2;
    std::unique_ptr<GltfAnimationWriter> gltf;
    if (cfg.outputs.pc2) pc2 = std::make_unique<Pc2StreamWriter>((stage / "animation.pc2").string(), Vout, T);
    if (cfg.outputs.gltf)
      gltf = std::make_unique<GltfAnimationWriter>((stage / "animation.glb").string(),
                                                   Mesh{target.original.V * toGlb.transpose(), target.original.F}, T, mo.fps);
    const int previewEvery = (T + 149) / 150;  // previews keep at most 150 frames in memory
    AnimatedMesh previewMesh;
    previewMesh.F = target.original.F;
    previewMesh.label = stem;

    auto ta = std::chrono::steady_clock::now();
    animate(model, features, poses, betas, 1.0 / mo.fps,
            [&](int64_t t, const Vertices& X) {
              Vertices placed = target.place(X);
              if (cfg.translation == "root_anchor") {
                Eigen::RowVector3d a = Eigen::RowVector3d::Zero();
                for (int v : anchor) a += placed.row(v);
                placed.rowwise() += anchorRest - a / double(anchor.size());
              }
              if (cfg.global_motion) {
                Eigen::Matrix3d R = axisAngleToMatrix(motion.poses.row(t).segment<3>(0).transpose());
                Eigen::RowVector3d shift = root + motion.trans.row(t);
                placed = ((placed.rowwise() - root) * R.transpose()).rowwise() + shift;
              }
              Vertices out = target.restore(placed);
              if (pc2) pc2->addFrame(out);
              if (gltf) gltf->addFrame(out * toGlb.transpose());
              if (cfg.outputs.obj_sequence) {
                char name[32];
                std::snprintf(name, sizeof name, "frame_%05d.obj", int(t));
                writeObj((stage / "obj" / name).string(), {out, target.original.F});
              }
              if (cfg.outputs.preview && t % previewEvery == 0) previewMesh.frames.push_back(yUp(out));
            },
            "retarget " + stem, meshProgress);
    double animateSeconds = seconds(ta);
    if (pc2) pc2->finish();
    if (gltf) gltf->finish();
    nlohmann::json previewJson = nullptr;
    if (cfg.outputs.preview && !previewMesh.frames.empty()) {
      AnimationStyle style;
      style.width = style.height = cfg.outputs.preview_size;
      AnimationRenderer renderer({previewMesh}, style);
      PreviewOptions po;
      po.outDir = (stage / "preview").string();
      po.pngFrames = false;
      po.contactSheet = cfg.outputs.preview_frames;
      po.gif = true;
      po.fps = mo.fps / previewEvery;
      po.progress = meshProgress;
      writePreviews(renderer, po);
      previewJson = {{"contact_sheet", (dir / "preview" / "contact_sheet.png").string()},
                     {"gif", (dir / "preview" / "preview.gif").string()}};
    }
    std::vector<float> b(betas.data_ptr<float>(), betas.data_ptr<float>() + betas.numel());
    nlohmann::json summary = {
        {"mesh", path},
        {"vertices", Vout},
        {"faces", target.original.numFaces()},
        {"motion", cfg.motion},
        {"frames", T},
        {"fps", mo.fps},
        {"units", nlohmann::json{
                      {"pc2_and_obj", "the input file's coordinates: " + input.units + ", up axis " + input.upAxis},
                      {"gltf", cfg.outputs.gltf_units == "metres" ? std::string("metres, Y up")
                                                                   : "the input's units (" + input.units + "), Y up"}}},
        {"input", {{"format", input.format},
                   {"units", input.units},
                   {"metres_per_unit", input.metresPerUnit},
                   {"units_assumed", input.unitsAssumed},
                   {"up_axis", input.upAxis},
                   {"up_axis_source", input.upAxisSource},
                   {"up_axis_assumed", input.upAxisAssumed},
                   {"turned_y_up", !input.toYUp.isIdentity()},
                   {"meshes", input.meshesUsed},
                   {"notes", input.notes},
                   {"welded_vertices", target.welded},
                   {"weld_distance", target.weldDistance}}},
        {"scale_to_training", target.scale},
        {"betas", b},
        {"betas_source", betaSource},
        {"warnings", target.warnings},
        {"outputs", {{"pc2", pc2 ? (dir / "animation.pc2").string() : ""},
                     {"gltf", gltf ? (dir / "animation.glb").string() : ""},
                     {"obj_sequence", cfg.outputs.obj_sequence ? (dir / "obj").string() : ""},
                     {"preview", previewJson}}},
        {"timings_seconds", {{"checkpoint_and_motion", setupSeconds},
                             {"mesh_preparation", prepSeconds},
                             {"animation", animateSeconds},
                             {"frames_per_second", T / std::max(1e-9, animateSeconds)},
                             {"total", seconds(tm)}}},
        {"checkpoint", cfg.checkpoint},
        {"checkpoint_choice", choice.reason},
        {"config", configToJson(cfg)}};
    writeFileAtomic((stage / "summary.json").string(), summary.dump(2) + "\n");
    replaceFolder(stage.string(), dir.string());
    cleanup.armed = false;
    spdlog::info("{}: {} frames in {:.1f} s ({:.1f} frames/s) -> {}", path, T, animateSeconds,
                 T / std::max(1e-9, animateSeconds), dir.string());
    return summary;
  };

  std::vector<nlohmann::json> summaries(meshPaths.size());
  const int jobs = int(std::min<size_t>(size_t(cfg.jobs), meshPaths.size()));
  if (jobs <= 1) {
    for (size_t i = 0; i < meshPaths.size(); ++i) summaries[i] = retargetOne(meshPaths[i], progress);
    return summaries;
  }
  // Several meshes at once, each worker on threads / jobs threads (small meshes use
  // one core better than two: their per-mesh preparation is serial and their
  // products are small). One bar counts meshes; the first error stops the workers
  // after their current mesh and is rethrown.
  const int allThreads = threadCount(), perJob = std::max(1, allThreads / jobs);
  setThreadCount(perJob);  // Eigen's and the Poisson solves' share too (process-wide)
  struct Restore {
    int n;
    ~Restore() { setThreadCount(n); }
  } restore{allThreads};
  spdlog::info("retarget: {} meshes, {} at a time on {} thread{} each", meshPaths.size(), jobs, perJob,
               perJob == 1 ? "" : "s");
  Progress bar("retarget", int64_t(meshPaths.size()), "meshes", progress);
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex mutex;
  std::vector<std::thread> workers;
  for (int k = 0; k < jobs; ++k)
    workers.emplace_back([&] {
      at::set_num_threads(perJob);  // this thread's own OpenMP (and so OpenBLAS) team size
      for (size_t i; !failed && (i = next++) < meshPaths.size();) {
        try {
          summaries[i] = retargetOne(meshPaths[i], false);
          std::lock_guard<std::mutex> lock(mutex);
          bar.tick(1);
        } catch (...) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!error) error = std::current_exception();
          failed = true;
        }
      }
    });
  for (auto& w : workers) w.join();
  if (error) std::rethrow_exception(error);
  return summaries;
}

}  // namespace trj
