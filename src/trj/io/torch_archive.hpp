// Checks on a LibTorch archive (a checkpoint trj wrote with torch::serialize) before
// LibTorch reads it. LibTorch's reader trusts the length fields of the pickles inside:
// a string length of 1.7 GB in a 128 KB file makes it allocate 1.7 GB before it finds
// the data missing (found by fuzzing, docs/fuzzing.md). Free of LibTorch, like all of
// trj/io: this walks the zip container and the pickles' opcodes, it builds nothing.
#pragma once

#include <string>
#include <string_view>

namespace trj {

/// Throws InputError(`where`, ...) unless `bytes` is a zip archive whose members are
/// stored or deflated with sizes the archive can hold (ZipReader::checkMember: at most
/// deflate's 1032:1 expansion), and every pickle in
/// it (members named *.pkl or *.debug_pkl) is a well-formed opcode sequence (protocol
/// 0 to 5) ending in STOP, whose length fields (strings, bytes, long integers, frames)
/// stay within the pickle and whose memo indices are smaller than the pickle is long.
/// What the pickles mean (the objects they build) is left to LibTorch.
void checkTorchArchive(std::string_view bytes, const std::string& where);

/// The opcode walk of checkTorchArchive on one pickle; `where` names it in errors
/// ("x.pt: archive/data.pkl").
void checkPickle(std::string_view pickle, const std::string& where);

}  // namespace trj
