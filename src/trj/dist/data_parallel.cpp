// c10d's Gloo headers are compiled only with USE_C10D_GLOO (Debian's libtorch-dev
// ships them and links ProcessGroupGloo into libtorch_cpu; the Gloo headers come
// from libgloo-dev).
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO 1
#endif
#include "trj/dist/data_parallel.hpp"

#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <c10/util/Logging.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <string>

#include "trj/core/error.hpp"

namespace trj {

namespace {

int envInt(const std::function<const char*(const char*)>& get, const char* name, int fallback, bool* present = nullptr) {
  const char* v = get(name);
  if (present) *present = v && *v;
  if (!v || !*v) return fallback;
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v, &end, 10);
  if (errno != 0 || end == v || *end != '\0' || x < 0 || x > 1 << 30)
    throw InputError(std::string("environment variable ") + name, std::string("'") + v + "' is not a non-negative integer");
  return int(x);
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

DistEnv distEnvFromEnvironment(const std::function<const char*(const char*)>& getIn) {
  const std::function<const char*(const char*)> get = getIn ? getIn : [](const char* n) { return std::getenv(n); };
  DistEnv e;
  e.worldSize = envInt(get, "WORLD_SIZE", 1);
  if (e.worldSize < 1) throw InputError("environment variable WORLD_SIZE", "must be at least 1");
  bool hasRank = false;
  e.rank = envInt(get, "RANK", 0, &hasRank);
  e.localRank = envInt(get, "LOCAL_RANK", e.rank);
  if (e.worldSize > 1 && !hasRank)
    throw InputError("environment variable RANK", "is not set, and WORLD_SIZE is " + std::to_string(e.worldSize) +
                                                      " (torchrun sets both)");
  if (e.rank >= e.worldSize)
    throw InputError("environment variable RANK", std::to_string(e.rank) + " is not below WORLD_SIZE " +
                                                      std::to_string(e.worldSize));
  if (const char* a = get("MASTER_ADDR"); a && *a) e.masterAddr = a;
  e.masterPort = envInt(get, "MASTER_PORT", e.masterPort);
  if (const char* a = get("TORCHELASTIC_USE_AGENT_STORE"); a && std::string(a) == "True") e.agentStore = true;
  e.restartCount = envInt(get, "TORCHELASTIC_RESTART_COUNT", 0);
  if (e.masterPort < 1 || e.masterPort > 65535)
    throw InputError("environment variable MASTER_PORT", std::to_string(e.masterPort) + " is not a port (1-65535)");
  return e;
}

struct DataParallel::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

DataParallel::DataParallel(const DistEnv& env, std::chrono::milliseconds timeout)
    : env_(env), timeout_(timeout), impl_(std::make_unique<Impl>()) {
  const std::string where = "rank " + std::to_string(env.rank) + " of " + std::to_string(env.worldSize);
  // c10d's own logging (glog, to stderr) would add its warnings and errors to trj's
  // one line about a port in use or a rank that is gone (each failure is thrown and
  // reported by trj): fatal messages only.
  FLAGS_caffe2_log_level = std::max(FLAGS_caffe2_log_level, 3);
  c10::UpdateLoggingLevelsFromFlags();
  c10d::TCPStoreOptions o;
  o.port = uint16_t(env.masterPort);
  o.isServer = env.rank == 0 && !env.agentStore;
  o.numWorkers = size_t(env.worldSize);
  o.waitWorkers = true;
  o.timeout = timeout;
  try {
    impl_->store = c10::make_intrusive<c10d::TCPStore>(env.masterAddr, o);
    if (env.agentStore)  // the prefix torch.distributed's workers use in the agent's store
      impl_->store = c10::make_intrusive<c10d::PrefixStore>("/worker/attempt_" + std::to_string(env.restartCount),
                                                            impl_->store);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    if (env.rank == 0 && what.find("in use") != std::string::npos)
      throw InputError("MASTER_PORT " + std::to_string(env.masterPort), "is in use on " + env.masterAddr +
                                                                            ": choose another port");
    throw RuntimeFailure(where + ": could not meet the other ranks at " + env.masterAddr + ":" +
                         std::to_string(env.masterPort) + " within " + std::to_string(timeout.count() / 1000) +
                         " s: " + what.substr(0, what.find('\n')));
  }
  try {
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(env.masterAddr));
    options->threads = 1;
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, env.rank, env.worldSize, options);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    throw RuntimeFailure(where + ": could not connect to the other ranks: " + what.substr(0, what.find('\n')));
  }
}

DataParallel::~DataParallel() = default;

namespace {

// Waits for a collective; a failure (a rank gone, a timeout) becomes one line
// naming this rank and the call.
void finish(const c10::intrusive_ptr<c10d::Work>& work, const DistEnv& env, const char* call,
            std::chrono::milliseconds timeout) {
  try {
    work->wait(timeout);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    const std::string other = env.worldSize == 2 ? "rank " + std::to_string(1 - env.rank) : "another rank";
    throw RuntimeFailure("rank " + std::to_string(env.rank) + " of " + std::to_string(env.worldSize) + ": " + call +
                         " failed (" + other + " stopped, or did not answer within " +
                         std::to_string(timeout.count() / 1000) + " s): " + what.substr(0, what.find('\n')));
  }
}

}  // namespace

void DataParallel::checkSame(const std::string& what, uint64_t hash) {
  // Each rank publishes its hash; every rank compares all of them with rank 0's.
  const auto bytes = [](uint64_t h) {
    std::vector<uint8_t> b(8);
    for (int i = 0; i < 8; ++i) b[size_t(i)] = uint8_t(h >> (8 * i));
    return b;
  };
  impl_->store->set("trj/check/" + what + "/" + std::to_string(env_.rank), bytes(hash));
  barrier();
  const std::vector<uint8_t> first = impl_->store->get("trj/check/" + what + "/0");
  for (int r = 1; r < env_.worldSize; ++r)
    if (impl_->store->get("trj/check/" + what + "/" + std::to_string(r)) != first)
      throw InputError("rank " + std::to_string(r), "its " + what + " differs from rank 0's (every rank must be started the same way)");
}

void DataParallel::broadcast(const std::vector<torch::Tensor>& tensors, int root) {
  TRJ_ASSERT(root >= 0 && root < env_.worldSize, "broadcast from a rank outside the job");
  torch::NoGradGuard g;
  c10d::BroadcastOptions options;
  options.rootRank = root;
  for (const auto& t : tensors) {
    std::vector<at::Tensor> one{t.detach()};
    finish(impl_->group->broadcast(one, options), env_, "broadcast", timeout_);
  }
}

AllReduceStats DataParallel::averageGradients(const std::vector<torch::Tensor>& parameters, int64_t bucketBytes) {
  return reduceGradients(parameters, bucketBytes, true);
}

AllReduceStats DataParallel::sumGradients(const std::vector<torch::Tensor>& parameters, int64_t bucketBytes) {
  return reduceGradients(parameters, bucketBytes, false);
}

AllReduceStats DataParallel::reduceGradients(const std::vector<torch::Tensor>& parameters, int64_t bucketBytes,
                                             bool mean) {
  torch::NoGradGuard g;
  AllReduceStats stats;
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t bucketFloats = std::max<int64_t>(1, bucketBytes / int64_t(sizeof(float)));
  size_t first = 0;
  while (first < parameters.size()) {
    // The next bucket: parameters in order until it is full (a parameter larger
    // than a bucket gets one of its own).
    size_t last = first;
    int64_t n = 0;
    while (last < parameters.size() && (last == first || n + parameters[last].numel() <= bucketFloats))
      n += parameters[last++].numel();
    // The gradients, then one flag per parameter: 1 where this rank has a gradient.
    const int64_t count = int64_t(last - first);
    torch::Tensor flat = torch::empty({n + count}, torch::kFloat);
    int64_t off = 0;
    for (size_t i = first; i < last; ++i) {
      const torch::Tensor& p = parameters[i];
      torch::Tensor dst = flat.narrow(0, off, p.numel());
      const bool has = p.grad().defined();
      if (has) dst.copy_(p.grad().reshape({-1}));
      else dst.zero_();
      flat[n + int64_t(i - first)] = has ? 1.0f : 0.0f;
      off += p.numel();
    }
    std::vector<at::Tensor> one{flat};
    finish(impl_->group->allreduce(one), env_, "all-reduce of the gradients", timeout_);
    if (mean) flat.narrow(0, 0, n).div_(double(env_.worldSize));
    const torch::Tensor flags = flat.narrow(0, n, count);
    off = 0;
    for (size_t i = first; i < last; ++i) {
      torch::Tensor p = parameters[i];
      torch::Tensor src = flat.narrow(0, off, p.numel()).view(p.sizes());
      off += p.numel();
      // A gradient no rank has stays undefined (Adam then leaves the parameter and
      // its moments alone, as in one process); one some rank lacks counts as zero.
      if (flags[int64_t(i - first)].item<float>() == 0.0f) continue;
      if (p.grad().defined()) p.mutable_grad().copy_(src);
      else p.mutable_grad() = src.clone();
    }
    stats.bytes += (n + count) * int64_t(sizeof(float));
    stats.calls++;
    first = last;
  }
  stats.seconds = seconds(t0);
  return stats;
}

double DataParallel::sum(double x) {
  std::vector<at::Tensor> one{torch::full({1}, x, torch::kDouble)};
  finish(impl_->group->allreduce(one), env_, "all-reduce", timeout_);
  return one[0].item<double>();
}

std::vector<double> DataParallel::sum(const std::vector<double>& x) {
  if (x.empty()) return {};
  std::vector<at::Tensor> one{torch::tensor(x, torch::kDouble)};
  finish(impl_->group->allreduce(one), env_, "all-reduce", timeout_);
  const torch::Tensor& r = one[0];
  return std::vector<double>(r.data_ptr<double>(), r.data_ptr<double>() + r.numel());
}

void DataParallel::barrier() { finish(impl_->group->barrier(), env_, "barrier", timeout_); }

}  // namespace trj
