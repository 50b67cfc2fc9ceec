// trj's dataset format on disk (docs/dataset-format.md has the full description,
// enough to write one from Python). A dataset is a folder:
//   manifest.json        format "trj-dataset", version 1, the kinematic tree, and one
//                        record per sequence (file, name, category, subject, split,
//                        frames, fps, vertex and face counts)
//   sequences/<name>.npz one file per sequence:
//     rest_vertices (V,3) f4  the subject's rest mesh X0, metres, Y up
//     faces         (F,3) i4  shared by rest and every frame
//     vertices      (T,V,3) f4 ground truth, with the root orientation zeroed and no
//                             root translation (the networks' convention)
//     poses         (T,3J) f8 axis-angle of each joint relative to its parent;
//                             columns 0:3 are zero (see root_orient)
//     root_orient   (T,3) f8  the removed global root orientation (axis-angle)
//     trans         (T,3) f8  the removed root translation, metres
//     betas         (S,) f8   the subject's shape coefficients
//     parents       (J,) i4   the kinematic tree (root -1)
//     fps           () f8
//     category, subject, split  () <U strings
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "trj/core/matrix.hpp"
#include "trj/core/skeleton.hpp"
#include "trj/geometry/mesh.hpp"

namespace trj {

constexpr int kDatasetVersion = 1;

/// One sequence, in memory.
struct Sequence {
  std::string name, category, subject, split = "train";
  Mesh rest;                   ///< X0
  std::vector<float> vertices; ///< T * V * 3 ground-truth positions (canonical frame)
  RowMatrixXd poses;           ///< T x 3J, root columns zero
  RowMatrixXd rootOrient;      ///< T x 3
  RowMatrixXd trans;           ///< T x 3
  Eigen::VectorXd betas;
  std::vector<int> parents;    ///< J
  double fps = 30;
  int frames() const { return int(poses.rows()); }
  /// Frame t as #V by 3.
  Vertices frame(int t) const;
};

/// A manifest entry.
struct SequenceInfo {
  std::string file, name, category, subject, split;
  int frames = 0, vertices = 0, faces = 0;
  double fps = 0;
};

struct Dataset {
  std::string folder;
  Skeleton skeleton;
  std::vector<SequenceInfo> sequences;
  nlohmann::json manifest;  ///< everything, including "source" and "config"
  /// Indices of the sequences in `split` ("train", "test"), and of a `category` if non-empty.
  std::vector<int> select(const std::string& split, const std::string& category = "") const;
  std::vector<std::string> categories() const;
};

/// Reads folder/manifest.json and checks it (format, version, fields, files exist).
/// Throws InputError naming the manifest and the key at fault.
Dataset openDataset(const std::string& folder);
/// Loads one sequence; checks every entry's shape against the manifest and for
/// finite values. Throws InputError naming the file and entry.
Sequence loadSequence(const Dataset& dataset, int index);

/// Writes a dataset: sequences one by one, the manifest last (atomically), so an
/// interrupted write never leaves a folder that reads as complete. Refuses a
/// folder that already holds a dataset unless `overwrite` (then old sequence
/// files not rewritten are removed at finish()).
class DatasetWriter {
 public:
  DatasetWriter(std::string folder, Skeleton skeleton, nlohmann::json extra, bool overwrite = false);
  void add(const Sequence& sequence, bool compress = false);
  /// Writes the manifest. Returns its path.
  std::string finish();

 private:
  std::string folder_;
  Skeleton skeleton_;
  nlohmann::json extra_;
  std::vector<SequenceInfo> infos_;
  bool overwrite_;
};

/// Manifest summary for `trj info`: counts by split and category, frames, sizes.
nlohmann::json describeDataset(const Dataset& dataset);

}  // namespace trj
