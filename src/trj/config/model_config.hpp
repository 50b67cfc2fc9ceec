// The model's configuration: every size of the networks (docs/method.md section 4: the authors'
// release by default) and every switch between the paper and the release.
// Plain data without LibTorch, so configs parse anywhere.
#pragma once

#include <string>
#include <vector>

#include "trj/config/json_config.hpp"

namespace trj {

struct FeatureConfig {
  std::vector<int> face_mlp{128, 128, 128};  ///< hidden widths of the centroid/normal MLP
  int face_out = 32;                         ///< its output width
  bool use_wks = true;
  int wks_eigenpairs = 50;
  int wks_energies = 100;
  /// Factor on WKS at the network input. NJF multiplies its WKS by 1000 to bring
  /// them to O(1); trj's WKS are computed on the unit-area mesh and are already
  /// O(1) (mean about 1), so the default is 1.
  double wks_scale = 1.0;
  void visit(ConfigVisitor& v);
};

struct AttentionConfig {
  int heads = 2;
  int head_dim = 32;        ///< key/value width per head
  int feedforward = 32;     ///< width of the feed-forward layer
  int time_frequencies = 4; ///< sinusoidal time encoding: 2 x this many values, projected to 9
  double dropout = 0.1;
  bool dropout_at_inference = false;  ///< release: true (it never switches to eval mode)
  bool detach = false;      ///< release: true, the encoders then receive no gradient
  bool shared = false;      ///< release: true, one encoder serves both A^P and A^R
  std::string residual_input = "residual";  ///< "residual" (paper) or "full" (release: J^P + J^R)
  /// What A^R reads before a sequence's first window: "rest" (the paper: J0, about 1
  /// in size, where later windows give J^R, about 1e-2) or "zeros" (J^R_0, eq. 6).
  std::string first_window = "rest";
  /// Factor on J^R in A^R's tokens (1: the paper). J^R is about 1e-2 in size beside a
  /// time embedding of about 0.7 the same for every face, so that the encodings can
  /// hardly tell faces apart; a factor near 1 / |J^R| brings it to the time's scale.
  double residual_token_scale = 1.0;
  void visit(ConfigVisitor& v);
};

/// Which network the model is: the paper's method or one of its two baselines
/// (docs/method.md sections 4 and 5). Parsed once from the config's "method".
enum class Method {
  trj,        ///< J = J^P + J^R: f_P plus the temporal residual f_R (paper eq. 7)
  njf,        ///< NJF(M_t): f_P alone, every frame independent
  vertex_ode  ///< VertexODE: per-vertex velocities Euler-integrated, no Jacobians
};
/// The config spelling: "trj", "njf", "vertex_ode".
const char* methodName(Method m);
/// The name tables and figures use: "TRJ", "NJF(M_t)", "VertexODE".
const char* methodDisplayName(Method m);

struct ModelConfig {
  Method method = Method::trj;
  int window = 32;             ///< frames per window
  std::string pose = "euler";  ///< joint angles fed to the networks: "euler" (paper, XYZ
                               ///< relative to the parent), "axis_angle" (release) or
                               ///< "rotation_6d" (continuous), "global_rotation_6d"
                               ///< (relative to the root; body/pose_features.hpp)
  /// f_P predicts Delta(pose) - Delta(rest pose) instead of Delta(pose), so the rest
  /// pose gives the rest mesh's J0 exactly, whatever the body. Off in the paper and
  /// the release, and off by default: measured on the general model's data
  /// (docs/motions.md), it trained far more slowly (mean vertex loss 0.012 against
  /// 0.003 after 20,000 steps; validation L2-V on coverage 9.3 against 4.1 cm),
  /// while the plain network already keeps the rest pose within 0.6 cm.
  bool rest_anchor = false;
  int jac_hidden = 64, jac_out = 32;           ///< JacFC 9 -> 64 -> 32
  std::vector<int> posing_hidden{512, 256, 128};
  /// f_P's form: "mlp" (the paper and the release: J^P = J0 + MLP(J0, M_t, C)) or
  /// "bone_blend", a departure from the paper: J^P = (sum_j w_j G_j) J0 + MLP(J0, M_t, C),
  /// with G_j joint j's rotation relative to the root in frame t (read back from the
  /// pose, so it needs pose "global_rotation_6d"; the root's G is I) and w a softmax
  /// over the J joints per face, computed from the face's inputs [JacFC(J0) | C] by an
  /// MLP of blend_hidden widths. Nothing is given but the mesh: the weights are learned,
  /// as the MLP is. A face that turns with one bone then needs no MLP at all, whatever
  /// the other joints do (docs/method.md section 4).
  std::string posing_head = "mlp";
  std::vector<int> blend_hidden{128};  ///< hidden widths of bone_blend's weight MLP
  std::vector<int> residual_hidden{512, 256};
  std::vector<int> vertex_ode_hidden{512, 256, 128};
  int beta_dims = 16;          ///< betas read by BetaFC (zero-padded or cut)
  int beta_frequencies = 2;    ///< BetaFC sin/cos encoding frequencies
  int beta_hidden = 64, beta_out = 32;
  int time_frequencies = 6;    ///< sinusoidal encoding of t for f_R and VertexODE
  bool beta_predictor = true;  ///< train the geometry -> beta' network (L_beta)
  std::vector<int> beta_predictor_hidden{128, 64};
  double output_init_gain = 0.1;  ///< xavier gain of each network's last layer
  /// Xavier gain of f_R's last layer: small, so that TRJ starts as NJF(M_t) plus a
  /// small residual and the ODE grows only as far as training asks.
  double residual_init_gain = 0.01;
  /// A per-frame input to f_R besides t, a departure from the paper's eq. 8 (whose
  /// only per-frame input is t, so that inside a window J^R cannot follow the
  /// motion frame by frame): "none" (the paper), "pose" (the frame's M_t, as f_P reads
  /// it) or "posing" (the frame's J^P through JacFC).
  std::string residual_frame_input = "none";
  FeatureConfig features;
  AttentionConfig attention;
  void visit(ConfigVisitor& v);
};

}  // namespace trj
