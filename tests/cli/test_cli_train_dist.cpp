// trj train as ranks of a data-parallel job, the ways a job goes wrong before it
// trains: each is one clear line and exit code 2, on every rank, never a hang.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "support/files.hpp"
#include "support/meshes.hpp"
#include "support/ranks.hpp"
#include "support/run.hpp"

using namespace trj::test;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A config that never gets as far as its dataset: every error here comes first.
std::string config(const std::filesystem::path& dir, int batch) {
  return writeTextFile(dir / "c.json", R"({"data": {"dataset": ")" + (dir / "no-data").string() +
                                           R"("}, "batch_sequences": )" + std::to_string(batch) +
                                           R"(, "distributed": {"timeout_seconds": 20}})");
}

}  // namespace

TEST(CliTrainDistributed, RankOutsideTheWorldSizeIsBadInput) {
  auto dir = tempDir("cli-dist-rank");
  // Set for the child only, through env(1).
  const std::string cmd = "env WORLD_SIZE=2 RANK=2 MASTER_PORT=" + std::to_string(freePort()) + " " +
                          std::string(TRJ_BINARY) + " train --config " + config(dir, 2) + " --out " +
                          (dir / "run").string() + " 2> " + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(slurp((dir / "err").string()).find("RANK: 2 is not below WORLD_SIZE 2"), std::string::npos)
      << slurp((dir / "err").string());
}

TEST(CliTrainDistributed, BatchSmallerThanTheRanksIsBadInput) {
  auto dir = tempDir("cli-dist-batch");
  RunResult r = runTrj("--threads 2 train --nproc 2 --config " + config(dir, 1) + " --out " + (dir / "run").string(), 60);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find("key 'batch_sequences': 1 sequences a step cannot be shared by 2 ranks"), std::string::npos)
      << r.err;
}

TEST(CliTrainDistributed, PortInUseIsBadInput) {
  auto dir = tempDir("cli-dist-port");
  // Hold a port the way another program would.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  const std::string log = (dir / "rank0.log").string();
  const int pid = startRank("train --config " + config(dir, 2) + " --out " + (dir / "run").string(), 0, 2, port, log);
  const std::optional<int> rc = waitFor(pid, 60);
  ::close(fd);
  ASSERT_TRUE(rc.has_value()) << "rank 0 did not stop";
  EXPECT_EQ(*rc, 2) << slurp(log);
  EXPECT_EQ(slurp(log), "trj: error: MASTER_PORT " + std::to_string(port) +
                            ": is in use on 127.0.0.1: choose another port\n");
  EXPECT_NE(slurp(log).find("MASTER_PORT " + std::to_string(port) + ": is in use"), std::string::npos) << slurp(log);
}

TEST(CliTrainDistributed, MismatchedConfigsStopEveryRank) {
  auto dir = tempDir("cli-dist-mismatch");
  const int port = freePort();
  const std::string c = config(dir, 2), out = " --out " + (dir / "run").string();
  const std::string log0 = (dir / "rank0.log").string(), log1 = (dir / "rank1.log").string();
  const int r0 = startRank("train --config " + c + out, 0, 2, port, log0);
  const int r1 = startRank("train --config " + c + " --set optim.lr=0.5" + out, 1, 2, port, log1);
  const std::optional<int> rc0 = waitFor(r0, 60), rc1 = waitFor(r1, 60);
  ASSERT_TRUE(rc0 && rc1) << "a rank did not stop";
  for (const auto& [rc, log] : {std::pair{*rc0, log0}, std::pair{*rc1, log1}}) {
    EXPECT_EQ(rc, 2) << slurp(log);
    EXPECT_NE(slurp(log).find("rank 1: its training config differs from rank 0's"), std::string::npos) << slurp(log);
  }
}

TEST(CliTrainDistributed, ARunFolderRank0CannotUseStopsEveryRank) {
  auto dir = tempDir("cli-dist-folder");
  std::filesystem::create_directories(dir / "run");
  writeTextFile(dir / "run" / "config.json", "{}\n");  // a run already there, no --overwrite
  const int port = freePort();
  const std::string args = "train --config " + config(dir, 2) + " --out " + (dir / "run").string();
  const std::string log0 = (dir / "rank0.log").string(), log1 = (dir / "rank1.log").string();
  const int r0 = startRank(args, 0, 2, port, log0), r1 = startRank(args, 1, 2, port, log1);
  const std::optional<int> rc0 = waitFor(r0, 60), rc1 = waitFor(r1, 60);
  ASSERT_TRUE(rc0 && rc1) << "a rank did not stop";
  EXPECT_EQ(*rc0, 1) << slurp(log0);  // an earlier output, not replaced without --overwrite
  EXPECT_NE(slurp(log0).find("already holds a run"), std::string::npos) << slurp(log0);
  EXPECT_EQ(*rc1, 1) << slurp(log1);
  EXPECT_NE(slurp(log1).find("rank 0: stopped: it could not use the run folder"), std::string::npos) << slurp(log1);
}
