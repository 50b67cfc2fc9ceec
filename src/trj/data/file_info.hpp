// `trj info`: what a file or dataset folder holds, by kind: a mesh (.obj), a body
// model or AMASS motion or any other archive (.npz), an array (.npy), a BVH clip, a
// PC2 point cache, or a dataset folder.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace trj {

/// A description of `path` as JSON: "kind" and the counts that matter for it
/// (frames, fps, joints, vertices, faces, entries...). The kind follows from the
/// extension (case-insensitive) and, for .npz, from the entries; anything else is
/// read as OBJ. Throws InputError naming the file for an unreadable or invalid one.
nlohmann::json describeFile(const std::string& path);

/// describeFile as indented "key: value" lines; an OBJ mesh gets its own fuller
/// report (geometry/mesh_info.hpp).
std::string describeFileText(const std::string& path);

}  // namespace trj
