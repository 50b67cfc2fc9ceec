#include "trj/train/checkpoint.hpp"

#include <filesystem>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/torch_archive.hpp"

namespace fs = std::filesystem;

namespace trj {

void saveCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer* optimizer,
                    const nlohmann::json& meta, const std::map<std::string, torch::Tensor>& tensors) {
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive modelArchive;
  model->save(modelArchive);
  archive.write("model", modelArchive);
  if (optimizer) {
    torch::serialize::OutputArchive opt;
    optimizer->save(opt);
    archive.write("optimizer", opt);
  }
  nlohmann::json stamped = meta;
  if (!stamped.contains("format")) stamped["format"] = "trj-checkpoint";
  if (!stamped.contains("version")) stamped["version"] = kCheckpointVersion;
  archive.write("meta", c10::IValue(stamped.dump()));
  for (const auto& [k, t] : tensors)
    if (t.defined()) archive.write("tensor." + k, t);
  // Serialised in memory first: LibTorch's zip writer aborts the process (it throws
  // from a destructor) when the disk fills mid-write, and it never syncs. The bytes
  // then go to disk through writeFileAtomic: a temporary, fsync, rename, so that
  // `path` is the previous checkpoint or the new one, whole, whatever happens.
  std::string bytes;
  try {
    archive.save_to([&bytes](const void* data, size_t n) {
      bytes.append(static_cast<const char*>(data), n);
      return n;
    });
  } catch (const c10::Error& e) {
    throw RuntimeFailure(path + ": cannot write checkpoint: " + e.what_without_backtrace());
  }
  writeFileAtomic(path, bytes);
}

LoadedCheckpoint loadCheckpoint(const std::string& path,
                                const std::function<torch::optim::Optimizer*(TrjModel&)>& makeOptimizer) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such checkpoint");
  LoadedCheckpoint c;
  // Read and checked by trj first: LibTorch allocates whatever the length fields of
  // the archive's pickles claim (torch_archive.hpp).
  const std::string bytes = readFile(path);
  checkTorchArchive(bytes, path);
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(bytes.data(), bytes.size());
    c10::IValue meta;
    archive.read("meta", meta);
    c.meta = nlohmann::json::parse(meta.toStringRef());
  } catch (const std::exception& e) {
    throw InputError(path, "not a trj checkpoint or corrupt");
  }
  if (!c.meta.is_object() || c.meta.value("format", nlohmann::json()) != "trj-checkpoint")
    throw InputError(path, "not a trj checkpoint (its meta record has no format 'trj-checkpoint')");
  {
    const nlohmann::json v = c.meta.value("version", nlohmann::json());
    if (!v.is_number_integer())
      throw InputError(path, "checkpoint meta has no integer format 'version' (this trj reads version " +
                                 std::to_string(kCheckpointVersion) + ")");
    const int64_t version = v.get<int64_t>();
    if (version > kCheckpointVersion)
      throw InputError(path, "checkpoint format version " + std::to_string(version) + " is newer than this trj reads (" +
                                 std::to_string(kCheckpointVersion) + "): update trj");
    if (version < kCheckpointVersion)
      throw InputError(path, "checkpoint format version " + std::to_string(version) + " is older than this trj reads (" +
                                 std::to_string(kCheckpointVersion) + "): retrain it, or convert it with the trj that wrote it");
  }
  try {
    c.config = parseConfig<TrainConfig>(c.meta.at("config"), path + ": stored config");
    c.poseDim = c.meta.at("pose_dim").get<int64_t>();
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, "checkpoint meta lacks 'config' or 'pose_dim'");
  }
  c.model = TrjModel(c.config.model, c.poseDim);
  try {
    torch::serialize::InputArchive modelArchive;
    archive.read("model", modelArchive);
    c.model->load(modelArchive);
    if (makeOptimizer) {
      torch::optim::Optimizer* opt = makeOptimizer(c.model);
      torch::serialize::InputArchive optArchive;
      if (archive.try_read("optimizer", optArchive)) opt->load(optArchive);
    }
    for (const auto& key : archive.keys()) {
      if (key.rfind("tensor.", 0) != 0) continue;
      torch::Tensor t;
      archive.read(key, t);
      c.tensors[key.substr(7)] = t;
    }
  } catch (const Error&) {
    throw;  // trj's own, e.g. from makeOptimizer
  } catch (const c10::Error& e) {
    throw InputError(path, std::string("checkpoint does not match its model: ") + e.what_without_backtrace());
  } catch (const std::exception& e) {
    // LibTorch's TorchScript reader throws others too, e.g. torch::jit::ObjectAttributeError
    // for a parameter the archive's module lacks (found by fuzzing:
    // tests/data/fuzz/checkpoint/missing-field.pt).
    const std::string what = e.what();
    throw InputError(path, "checkpoint does not match its model: " + what.substr(0, what.find('\n')));
  }
  return c;
}

std::vector<std::string> warmStart(TrjModel& model, const std::string& path, const std::string& pose) {
  LoadedCheckpoint source = loadCheckpoint(path);
  if (source.config.model.pose != pose)
    throw InputError(path, "warm start: the checkpoint reads poses as '" + source.config.model.pose + "', the config as '" +
                               pose + "' (key 'model.pose')");
  torch::NoGradGuard noGrad;
  std::vector<std::string> copied;
  auto copy = [&](const torch::OrderedDict<std::string, torch::Tensor>& from,
                  torch::OrderedDict<std::string, torch::Tensor> to) {
    for (const auto& item : from) {
      torch::Tensor* target = to.find(item.key());
      if (!target || target->sizes() != item.value().sizes()) continue;
      target->copy_(item.value());
      copied.push_back(item.key());
    }
  };
  copy(source.model->named_parameters(), model->named_parameters());
  copy(source.model->named_buffers(), model->named_buffers());
  if (copied.empty())
    throw InputError(path, "warm start: no parameter of this checkpoint (method '" + std::string(methodName(source.config.model.method)) +
                               "') matches the model being trained in name and shape");
  return copied;
}

}  // namespace trj
