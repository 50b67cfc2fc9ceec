// Typed errors and the exit codes the CLI maps them to.
//
// The library throws; it never exits. Every error that comes from outside input
// (a file, a config key, a flag) names where it came from, so the CLI can print
// one line such as
//   trj: error: mesh.obj:12: face index 40 is out of range (the file has 38 vertices)
#pragma once

#include <stdexcept>
#include <string>

namespace trj {

/// Exit codes of the `trj` binary, documented in `trj --help`.
enum class ExitCode : int {
  ok = 0,
  usage = 1,      ///< bad command line: unknown flag, missing argument
  bad_input = 2,  ///< a file, config or value the user gave is unreadable or invalid
  runtime = 3,    ///< a numerical or runtime failure (NaN loss, failed factorisation, I/O write)
  interrupted = 130,  ///< SIGINT; partial outputs are not left behind
};

/// Base of every trj error. `what()` is the full one-line message.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

/// The command line is wrong (exit 1).
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& m) : Error(ExitCode::usage, m) {}
};

/// An output the command would write exists already and the command line did not
/// say to replace it (exit 1, like any other missing flag). The message names the
/// file or folder and what to pass.
class OutputExists : public UsageError {
 public:
  OutputExists(const std::string& path, const std::string& what) : UsageError(path + ": " + what) {}
};

/// Input the user gave is unreadable or invalid (exit 2). Build the message with
/// `where` = "path", "path:line", "path: entry 'poses'" or "config key 'train.lr'".
class InputError : public Error {
 public:
  explicit InputError(const std::string& m) : Error(ExitCode::bad_input, m) {}
  InputError(const std::string& where, const std::string& what)
      : Error(ExitCode::bad_input, where + ": " + what) {}
};

/// A computation failed: singular system, non-finite loss, failed write (exit 3).
class RuntimeFailure : public Error {
 public:
  explicit RuntimeFailure(const std::string& m) : Error(ExitCode::runtime, m) {}
};

/// Internal invariant; a failure is a bug in trj, not in the input.
#define TRJ_ASSERT(cond, msg)                                                          \
  do {                                                                                 \
    if (!(cond))                                                                       \
      throw ::trj::RuntimeFailure(std::string("internal error: ") + (msg) + " (" +     \
                                  __FILE__ + ":" + std::to_string(__LINE__) + ")");    \
  } while (0)

}  // namespace trj
