// SMPL-family body models (SMPL, SMPL-H, the built-in body, any kinematic tree):
// linear shape blend shapes, joint regression, pose blend shapes, linear blend
// skinning and optional DMPL soft-tissue components (Loper et al. 2015).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <functional>
#include <string>
#include <vector>

#include "trj/body/motion.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/geometry/mesh.hpp"
#include "trj/io/npy.hpp"

namespace trj {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The arrays of a body-model .npz, in their file layout (V vertices, J joints,
/// S shape components, P = 9 (J - 1) pose blend components, D DMPL components).
struct BodyModel {
  Skeleton skeleton;         ///< J joints; names default to SMPL/SMPL-H names by J
  Vertices v_template;       ///< V x 3, metres, rest (T) pose
  Faces faces;               ///< F x 3
  RowMatrixXd shapedirs;     ///< (3V) x S: row 3v + c is coordinate c of vertex v
  RowMatrixXd posedirs;      ///< (3V) x P, same row layout; may be all zero
  RowMatrixXd J_regressor;   ///< J x V (stored dense, as in the files)
  RowMatrixXd weights;       ///< V x J skinning weights, rows sum to 1
  RowMatrixXd dmpl_eigvec;   ///< (3V) x D soft-tissue components, or empty
  std::string gender = "neutral";

  int numVertices() const { return int(v_template.rows()); }
  int numJoints() const { return skeleton.numJoints(); }
  int numShapes() const { return int(shapedirs.cols()); }
  Mesh restMesh() const { return {v_template, faces}; }
};

/// Which dtypes saveBodyModel writes (all combinations load back identically, up to
/// float32 rounding).
struct BodyModelFileOptions {
  bool float32 = false;        ///< float arrays as '<f4' (else '<f8')
  DType index_dtype = DType::i8;  ///< 'f' and 'kintree_table': i4, i8 or u4 (u4 writes
                                  ///< the root's parent as 4294967295, as some files do)
  bool compress = true;        ///< deflate entries (np.savez_compressed)
};

/// Reads a body model .npz in the SMPL/SMPL-H layout (docs/method.md section 7):
///   v_template (V,3)  f (F,3)  shapedirs (V,3,S)  posedirs (V,3,9(J-1))
///   J_regressor (J,V) dense    weights (V,J)      kintree_table (2,J)
/// Row 0 of kintree_table holds the parents (the root's is -1 or 4294967295), row 1
/// the joint ids 0..J-1. Float entries may be f4 or f8, integer entries i4, i8, u4 or
/// u8. J_regressor must be a dense array: the scipy.sparse matrix of SMPL's original
/// .pkl files is not supported (convert it with .toarray() before saving). Optional
/// entries: 'eigvec' (V,3,D) DMPL components in the same file (a trj extension, see
/// loadDmpl) and 'gender' (string). Other entries (J, bs_style, ...) are ignored,
/// but readNpz must be able to parse them (a pickled object array fails the load).
/// Joint names: SMPL's for J = 24, SMPL-H's for J = 52, "joint<i>" otherwise.
/// Throws InputError naming the file and the entry for a missing entry, a wrong
/// dtype, an inconsistent shape, a non-finite value, a face index out of range or a
/// kintree_table that is not a topologically ordered tree.
BodyModel loadBodyModel(const std::string& npzPath);

/// Reads DMPL soft-tissue components from their own .npz ('eigvec' (V,3,D), f4/f8)
/// into model.dmpl_eigvec. Throws InputError if the entry is missing, mis-shaped or
/// its V differs from the model's.
void loadDmpl(BodyModel& model, const std::string& npzPath);

/// Writes `model` in the layout loadBodyModel reads (plus 'eigvec' when
/// dmpl_eigvec is not empty, and 'gender'), atomically. Throws InputError (from
/// validateBodyModel) for an inconsistent model, RuntimeFailure if the file cannot be
/// written.
void saveBodyModel(const BodyModel& model, const std::string& npzPath,
                   const BodyModelFileOptions& options = {});
/// Writes model.dmpl_eigvec as a DMPL file ('eigvec' (V,3,D)).
void saveDmpl(const BodyModel& model, const std::string& npzPath, bool compress = true);

/// Throws InputError(where) unless the arrays of `model` have consistent shapes
/// (the checks loadBodyModel does), all values are finite and faces index vertices.
void validateBodyModel(const BodyModel& model, const std::string& where);

/// One posed body.
struct BodyOutput {
  Vertices verts;                          ///< V x 3 posed vertices, metres
  RowMatrixXd joints;                      ///< J x 3 posed joint positions, metres
  std::vector<Eigen::Matrix4d> transforms; ///< J global joint transforms: world =
                                           ///< transforms[j] * (joint-local point); the
                                           ///< rotation is the joint's global orientation
                                           ///< and the translation its posed position
};

/// The SMPL forward pass (Loper et al. 2015, eq. 1-4), with the parts that do not
/// depend on the pose (shaped template, rest joints, sparse skinning weights)
/// computed once. For betas b, dmpl coefficients d and axis-angle pose theta:
///   v_shaped = T + shapedirs b + eigvec d,        J = J_regressor v_shaped
///   v_posed  = v_shaped + posedirs vec(R_j - I, j >= 1, each row-major 3x3)
///   G_j = G_parent(j) [R_j, J_j - J_parent(j)],   A_j = G_j [I, -J_j]
///   v = sum_j w_vj A_j v_posed + trans
/// DMPL components act as extra shape components (they also enter J), as in
/// AMASS's reference body model. The pose blend term is skipped when posedirs is
/// all zero. `model` must outlive the poser. pose() and poseSequence() are const and
/// may run concurrently on one instance.
class BodyPoser {
 public:
  /// `betas`: any length; the first min(len, S) are used, missing ones are zero.
  /// Throws InputError if a beta is not finite.
  BodyPoser(const BodyModel& model, const Eigen::VectorXd& betas);

  /// Poses one frame. `pose`: J x 3 axis-angle (radians), row 0 the root's global
  /// orientation, other rows relative to the parent; or 1 x 3J (one AMASS row).
  /// `trans`: metres. `dmpls`: up to D coefficients (empty = none; ignored when the
  /// model has no DMPL components). Throws InputError on a wrong pose size or
  /// non-finite input.
  BodyOutput pose(const RowMatrixXd& pose, const Eigen::Vector3d& trans,
                  const Eigen::VectorXd& dmpls = Eigen::VectorXd()) const;

  /// Poses N frames: poses N x 3J, trans N x 3, dmpls N x D' or empty. Calls
  /// sink(frame, output) in frame order; the pose blend term is one matrix product
  /// per block of frames. Throws InputError on mismatched sizes or non-finite input.
  void poseSequence(const RowMatrixXd& poses, const RowMatrixXd& trans, const RowMatrixXd& dmpls,
                    const std::function<void(int, const BodyOutput&)>& sink) const;
  /// Same, collecting the vertices of every frame.
  std::vector<Vertices> poseSequence(const RowMatrixXd& poses, const RowMatrixXd& trans,
                                     const RowMatrixXd& dmpls = RowMatrixXd()) const;

  const Vertices& shapedVertices() const { return v_shaped_; }  ///< V x 3, zero dmpls
  const RowMatrixXd& restJoints() const { return joints_; }     ///< J x 3, zero dmpls

 private:
  void poseBlock(const double* poses, const double* trans, const double* dmpls, int count,
                 int dmplCols, const std::function<void(int, const BodyOutput&)>& sink,
                 int firstFrame) const;

  const BodyModel* model_;
  Vertices v_shaped_;
  RowMatrixXd joints_;
  RowMatrixXd dmpl_joints_;    ///< (3J) x D: J_regressor applied to the DMPL components
  bool use_posedirs_ = false;
  std::vector<int> w_start_;   ///< CSR of the non-zero skinning weights, per vertex
  std::vector<int> w_joint_;
  std::vector<double> w_value_;
};

/// One frame through BodyPoser (convenience; build a BodyPoser to pose many frames).
BodyOutput forward(const BodyModel& model, const Eigen::VectorXd& betas, const RowMatrixXd& pose,
                   const Eigen::Vector3d& trans, const Eigen::VectorXd& dmpls = Eigen::VectorXd());

/// Rest joints J x 3 (metres) of `model` shaped by `betas` (same rules as BodyPoser).
RowMatrixXd restJoints(const BodyModel& model, const Eigen::VectorXd& betas);

/// Converts N x 3J_from axis-angle poses of tree `from` to tree `to` (N x 3J_to):
///  - same number of joints and the same parents: unchanged;
///  - SMPL-H (52) -> SMPL (24): joints 0-21 are copied; SMPL's 22/23 (left_hand,
///    right_hand, below the wrists) are set to zero, since SMPL-H's finger joints
///    have no SMPL counterpart;
///  - SMPL (24) -> SMPL-H (52): joints 0-21 are copied; the 30 finger joints are zero
///    and SMPL's 22/23 are dropped.
/// Throws InputError(where) for any other pair or if poses.cols() != 3 J_from.
RowMatrixXd mapPoses(const RowMatrixXd& poses, const Skeleton& from, const Skeleton& to,
                     const std::string& where = "motion");
/// mapPoses(motion.poses, motion.skeleton, model.skeleton): the motion's N x 3J poses
/// for posing `model` (e.g. an AMASS SMPL-H clip on an SMPL body).
RowMatrixXd posesForModel(const Motion& motion, const BodyModel& model);

}  // namespace trj
