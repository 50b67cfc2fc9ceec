// What a command may do with outputs that exist already: every trj command that
// writes refuses to replace an earlier result unless told (--overwrite, or
// --resume where a run can continue), so nothing a user had is lost by accident.
#pragma once

#include <string>

namespace trj {

/// True when `path` is a file, or a folder holding anything.
bool outputExists(const std::string& path);

/// Throws OutputExists (exit 1) naming `path` when outputExists(path) and not
/// `overwrite`; `what` says what is there ("holds an earlier retarget"), `how`
/// what to do instead.
void refuseToReplace(const std::string& path, bool overwrite, const std::string& what,
                     const std::string& how = "pass --overwrite to replace it, or choose another output");

/// Moves the finished folder `staged` to `final` (a staged output becomes visible at
/// once, complete): an existing `final` (allowed by the caller) is removed first.
/// Throws RuntimeFailure naming `final` when either step fails; `staged` is then
/// left for the caller to remove.
void replaceFolder(const std::string& staged, const std::string& final);

}  // namespace trj
