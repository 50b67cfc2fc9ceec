// Child processes (trj/core/subprocess.hpp): exit codes, output to the log, the
// last error line, signals, and errors that name the program or the log.
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <sstream>

#include "support/meshes.hpp"
#include "trj/core/error.hpp"
#include "trj/core/subprocess.hpp"

using namespace trj;
namespace fs = std::filesystem;

TEST(Subprocess, ExitCodeAndOutputGoToTheLog) {
  const fs::path dir = test::tempDir("subprocess");
  const std::string log = (dir / "child.log").string();
  std::ofstream(log) << "kept\n";  // appended to, not replaced
  const int pid = startProcess({"/bin/sh", "-c", "echo out; echo 'trj: error: first' >&2; echo 'trj: error: last' >&2; exit 3"}, log);
  EXPECT_EQ(waitProcess(pid), 3);
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), "kept\nout\ntrj: error: first\ntrj: error: last\n");
  EXPECT_EQ(lastLineStartingWith(log, "trj: error: "), "trj: error: last");
  EXPECT_EQ(lastLineStartingWith(log, "nothing"), "");
  EXPECT_EQ(lastLineStartingWith((dir / "missing.log").string(), "trj"), "");
}

TEST(Subprocess, PollDoesNotBlockAndSignalsEndTheChild) {
  const fs::path dir = test::tempDir("subprocess-signal");
  const int pid = startProcess({"/bin/sleep", "30"}, (dir / "sleep.log").string());
  EXPECT_FALSE(pollProcess(pid).has_value());
  signalProcess(pid, SIGTERM);
  EXPECT_EQ(waitProcess(pid), 128 + SIGTERM);
  // A child that reads stdin sees /dev/null, not the test's terminal.
  const int cat = startProcess({"/bin/cat"}, (dir / "cat.log").string());
  EXPECT_EQ(waitProcess(cat), 0);
}

TEST(Subprocess, ErrorsNameTheProgramOrTheLog) {
  const fs::path dir = test::tempDir("subprocess-bad");
  auto runtimeErrorOf = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const RuntimeFailure& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(runtimeErrorOf([&] { startProcess({"/no/such/program"}, (dir / "a.log").string()); })
                .find("/no/such/program: cannot start"),
            std::string::npos);
  EXPECT_NE(runtimeErrorOf([&] { startProcess({"/bin/true"}, (dir / "no-dir" / "a.log").string()); })
                .find("no-dir/a.log: cannot open for writing"),
            std::string::npos);
  EXPECT_FALSE(currentExecutable().empty());
  EXPECT_TRUE(fs::exists(currentExecutable()));
}
