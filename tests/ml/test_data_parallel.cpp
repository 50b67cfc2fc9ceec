// The data-parallel layer (dist/data_parallel.hpp) on loopback: torchrun's
// environment parsed and refused when malformed; two ranks (this test binary
// started twice as DataParallelRank.Worker) broadcast, average gradients in
// buckets, agree on a config hash or refuse a different one; a rank that dies
// makes the other fail within the timeout with a message naming it.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "support/meshes.hpp"
#include "trj/core/error.hpp"
#include "trj/core/subprocess.hpp"
#include "trj/dist/data_parallel.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

DistEnv parse(const std::map<std::string, std::string>& vars) {
  return distEnvFromEnvironment([&](const char* n) -> const char* {
    auto it = vars.find(n);
    return it == vars.end() ? nullptr : it->second.c_str();
  });
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Starts this binary's Worker test as ranks 0 and 1 of `scenario`; returns their
// exit codes and the seconds until both ended.
struct Ranks {
  int code[2];
  double seconds;
  std::string log[2];
};
Ranks runRanks(const fs::path& dir, const std::string& scenario) {
  static int port = 20000 + int(::getpid() % 20000);
  ++port;
  Ranks r{};
  int pid[2];
  const auto t0 = std::chrono::steady_clock::now();
  for (int rank = 0; rank < 2; ++rank) {
    ::setenv("TRJ_TEST_DIST_SCENARIO", scenario.c_str(), 1);
    ::setenv("RANK", std::to_string(rank).c_str(), 1);
    ::setenv("WORLD_SIZE", "2", 1);
    ::setenv("MASTER_ADDR", "127.0.0.1", 1);
    ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
    const std::string log = (dir / (scenario + "-rank" + std::to_string(rank) + ".log")).string();
    pid[rank] = startProcess({currentExecutable(), "--gtest_filter=DataParallelRank.Worker"}, log);
  }
  for (const char* v : {"TRJ_TEST_DIST_SCENARIO", "RANK", "WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT"}) ::unsetenv(v);
  for (int rank = 0; rank < 2; ++rank) r.code[rank] = waitProcess(pid[rank]);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (int rank = 0; rank < 2; ++rank) r.log[rank] = slurp(dir / (scenario + "-rank" + std::to_string(rank) + ".log"));
  return r;
}

}  // namespace

TEST(DistEnv, TorchrunVariablesAndTheirErrors) {
  DistEnv single = parse({});
  EXPECT_FALSE(single.distributed());
  EXPECT_EQ(single.rank, 0);
  DistEnv e = parse({{"RANK", "3"}, {"LOCAL_RANK", "1"}, {"WORLD_SIZE", "4"}, {"MASTER_ADDR", "node0"}, {"MASTER_PORT", "1234"}});
  EXPECT_TRUE(e.distributed());
  EXPECT_EQ(e.rank, 3);
  EXPECT_EQ(e.localRank, 1);
  EXPECT_EQ(e.masterAddr, "node0");
  EXPECT_EQ(e.masterPort, 1234);
  auto fails = [](const std::map<std::string, std::string>& v, const std::string& name) {
    try {
      parse(v);
      ADD_FAILURE() << "no error for " << name;
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find(name), std::string::npos) << err.what();
    }
  };
  fails({{"WORLD_SIZE", "two"}}, "WORLD_SIZE");
  fails({{"WORLD_SIZE", "0"}}, "WORLD_SIZE");
  fails({{"WORLD_SIZE", "2"}}, "RANK");  // torchrun always sets RANK
  fails({{"WORLD_SIZE", "2"}, {"RANK", "2"}}, "RANK");
  fails({{"WORLD_SIZE", "2"}, {"RANK", "-1"}}, "RANK");
  fails({{"WORLD_SIZE", "2"}, {"RANK", "0"}, {"MASTER_PORT", "70000"}}, "MASTER_PORT");
  fails({{"WORLD_SIZE", "2"}, {"RANK", "0"}, {"MASTER_PORT", "12a"}}, "MASTER_PORT");
}

// One rank of a scenario (skipped unless started by the tests below).
TEST(DataParallelRank, Worker) {
  const char* scenario = std::getenv("TRJ_TEST_DIST_SCENARIO");
  if (!scenario) GTEST_SKIP() << "a rank of the tests below; runs only when they start it";
  const DistEnv env = distEnvFromEnvironment();
  const std::string s = scenario;
  DataParallel dp(env, std::chrono::seconds(s == "dies" ? 5 : 30));
  const int r = dp.rank();
  if (s == "average") {
    // Rank 0's values reach rank 1.
    torch::Tensor w = torch::full({3}, float(10 + r));
    dp.broadcast({w});
    EXPECT_TRUE(torch::equal(w, torch::full({3}, 10.0f)));
    // Gradients of 3 parameters; the tiny bucket size forces several all-reduces.
    std::vector<torch::Tensor> params{torch::zeros({5}, torch::requires_grad()), torch::zeros({2, 3}, torch::requires_grad()),
                                      torch::zeros({4}, torch::requires_grad()), torch::zeros({2}, torch::requires_grad())};
    params[0].mutable_grad() = torch::full({5}, float(r + 1));             // mean 1.5
    params[1].mutable_grad() = torch::arange(6, torch::kFloat).view({2, 3}) * float(r);  // mean 0.5 * i
    if (r == 1) params[2].mutable_grad() = torch::full({4}, 4.0f);          // only rank 1: mean 2
    // params[3]: no rank has a gradient
    AllReduceStats st = dp.averageGradients(params, 6 * 4);
    EXPECT_GE(st.calls, 3);
    EXPECT_EQ(st.bytes, (5 + 6 + 4 + 2 + 4) * 4);
    EXPECT_TRUE(torch::allclose(params[0].grad(), torch::full({5}, 1.5f)));
    EXPECT_TRUE(torch::allclose(params[1].grad(), torch::arange(6, torch::kFloat).view({2, 3}) * 0.5f));
    ASSERT_TRUE(params[2].grad().defined());
    EXPECT_TRUE(torch::allclose(params[2].grad(), torch::full({4}, 2.0f)));
    EXPECT_FALSE(params[3].grad().defined());
    EXPECT_DOUBLE_EQ(dp.sum(r + 0.5), 2.0);
    dp.checkSame("config", 0x1234abcdULL);
  } else if (s == "mismatch") {
    try {
      dp.checkSame("config", r == 1 ? 2 : 1);
      ADD_FAILURE() << "no error for different configs";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("rank 1"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("config differs from rank 0's"), std::string::npos) << e.what();
    }
  } else if (s == "dies") {
    dp.barrier();
    if (r == 1) std::_Exit(9);  // gone without a word, as a killed rank
    try {
      std::vector<torch::Tensor> params{torch::zeros({4}, torch::requires_grad())};
      params[0].mutable_grad() = torch::ones({4});
      dp.averageGradients(params);
      ADD_FAILURE() << "the all-reduce returned with rank 1 gone";
    } catch (const RuntimeFailure& e) {
      std::cerr << "rank 0's error: " << e.what() << "\n";  // in the rank's log
      EXPECT_NE(std::string(e.what()).find("rank 0 of 2"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("all-reduce"), std::string::npos) << e.what();
    }
  }
}

TEST(DataParallel, TwoRanksBroadcastAverageInBucketsAndAgree) {
  const fs::path dir = tempDir("dist-average");
  Ranks r = runRanks(dir, "average");
  EXPECT_EQ(r.code[0], 0) << r.log[0];
  EXPECT_EQ(r.code[1], 0) << r.log[1];
  EXPECT_NE(r.log[0].find("[  PASSED  ] 1 test"), std::string::npos) << r.log[0];
}

TEST(DataParallel, DifferentConfigsAreRefusedOnEveryRank) {
  const fs::path dir = tempDir("dist-mismatch");
  Ranks r = runRanks(dir, "mismatch");
  EXPECT_EQ(r.code[0], 0) << r.log[0];
  EXPECT_EQ(r.code[1], 0) << r.log[1];
}

TEST(DataParallel, ARankThatDiesMakesTheOtherFailWithinTheTimeout) {
  const fs::path dir = tempDir("dist-dies");
  Ranks r = runRanks(dir, "dies");
  EXPECT_EQ(r.code[1], 9);
  EXPECT_EQ(r.code[0], 0) << r.log[0];  // its Worker test expected the failure
  EXPECT_NE(r.log[0].find("[  PASSED  ] 1 test"), std::string::npos) << r.log[0];
  EXPECT_LT(r.seconds, 25.0) << "the surviving rank took too long to give up (timeout 5 s)";
}

TEST(DataParallel, APortInUseIsOneInputErrorNamingIt) {
  // Hold a port, then ask rank 0 to listen on it.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  a.sin_port = 0;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  DistEnv env;
  env.worldSize = 2;
  env.masterPort = ntohs(a.sin_port);
  try {
    DataParallel dp(env, std::chrono::seconds(2));
    ADD_FAILURE() << "rank 0 listened on a port in use";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("MASTER_PORT " + std::to_string(env.masterPort)), std::string::npos) << e.what();
  }
  ::close(fd);
}
