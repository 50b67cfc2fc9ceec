#include "trj/config/model_config.hpp"

namespace trj {

namespace {
constexpr Method kMethods[] = {Method::trj, Method::njf, Method::vertex_ode};
}

const char* methodName(Method m) {
  switch (m) {
    case Method::trj: return "trj";
    case Method::njf: return "njf";
    case Method::vertex_ode: return "vertex_ode";
  }
  return "?";
}

const char* methodDisplayName(Method m) {
  switch (m) {
    case Method::trj: return "TRJ";
    case Method::njf: return "NJF(M_t)";
    case Method::vertex_ode: return "VertexODE";
  }
  return "?";
}

void FeatureConfig::visit(ConfigVisitor& v) {
  v.field("face_mlp", face_mlp, "hidden widths of the per-face centroid/normal MLP");
  v.field("face_out", face_out, "output width of that MLP", Range{1, 4096});
  v.field("use_wks", use_wks, "append Wave Kernel Signatures to the per-face features");
  v.field("wks_eigenpairs", wks_eigenpairs, "Laplacian eigenpairs for WKS", Range{4, 500});
  v.field("wks_energies", wks_energies, "WKS energy samples", Range{1, 1000});
  v.field("wks_scale", wks_scale, "factor applied to WKS at the network input", positive());
}

void AttentionConfig::visit(ConfigVisitor& v) {
  v.field("heads", heads, "attention heads", Range{1, 64});
  v.field("head_dim", head_dim, "key/value width per head", Range{1, 1024});
  v.field("feedforward", feedforward, "feed-forward width", Range{1, 4096});
  v.field("time_frequencies", time_frequencies, "sinusoidal time encoding frequencies", Range{1, 64});
  v.field("dropout", dropout, "dropout on attention weights", Range{0.0, 0.9});
  v.field("dropout_at_inference", dropout_at_inference, "keep dropout on at inference (release)");
  v.field("detach", detach, "detach the encodings (release): encoders then get no gradient");
  v.field("shared", shared, "one encoder for A^P and A^R (release)");
  v.field("residual_input", residual_input, "what A^R reads after the first window", {"residual", "full"});
  v.field("first_window", first_window, "what A^R reads before the first window", {"rest", "zeros"});
  v.field("residual_token_scale", residual_token_scale, "factor on J^R in A^R's tokens", positive());
}

void ModelConfig::visit(ConfigVisitor& v) {
  std::string name = methodName(method);
  v.field("method", name, "trj, njf or vertex_ode", {"trj", "njf", "vertex_ode"});
  for (Method m : kMethods)  // the field has already refused any other name
    if (name == methodName(m)) method = m;
  v.field("window", window, "frames per window", Range{2, 1024});
  v.field("pose", pose, "joint-angle representation", {"euler", "axis_angle", "rotation_6d", "global_rotation_6d"});
  v.field("jac_hidden", jac_hidden, "JacFC hidden width", Range{1, 4096});
  v.field("jac_out", jac_out, "JacFC output width", Range{1, 4096});
  v.field("posing_hidden", posing_hidden, "posing network hidden widths");
  v.field("posing_head", posing_head, "f_P's form: mlp (paper) or bone_blend (a departure)", {"mlp", "bone_blend"});
  v.field("blend_hidden", blend_hidden, "bone_blend's weight MLP hidden widths");
  v.field("residual_hidden", residual_hidden, "residual network hidden widths");
  v.field("vertex_ode_hidden", vertex_ode_hidden, "VertexODE hidden widths");
  v.field("beta_dims", beta_dims, "betas read by BetaFC", Range{1, 400});
  v.field("beta_frequencies", beta_frequencies, "BetaFC sin/cos frequencies", Range{0, 16});
  v.field("beta_hidden", beta_hidden, "BetaFC hidden width", Range{1, 4096});
  v.field("beta_out", beta_out, "BetaFC output width", Range{1, 4096});
  v.field("time_frequencies", time_frequencies, "time encoding frequencies", Range{0, 32});
  v.field("rest_anchor", rest_anchor, "f_P predicts Delta(pose) - Delta(rest): the rest pose gives J0 exactly");
  v.field("beta_predictor", beta_predictor, "train the beta-predictor");
  v.field("beta_predictor_hidden", beta_predictor_hidden, "beta-predictor widths");
  v.field("output_init_gain", output_init_gain, "xavier gain of the last layers", positive());
  v.field("residual_init_gain", residual_init_gain, "xavier gain of f_R's last layer", positive());
  v.field("residual_frame_input", residual_frame_input, "per-frame input to f_R besides t (a departure from eq. 8)",
          {"none", "pose", "posing"});
  v.section("features", features);
  v.section("attention", attention);
  auto checkWidths = [&](const char* key, const std::vector<int>& w) {
    if (!v.reading()) return;
    if (w.empty()) throw InputError(v.origin(), "key '" + v.fullKey(key) + "': needs at least one layer");
    for (int x : w)
      if (x < 1 || x > 16384)
        throw InputError(v.origin(), "key '" + v.fullKey(key) + "': width " + std::to_string(x) + " is out of range");
  };
  checkWidths("features.face_mlp", features.face_mlp);
  checkWidths("posing_hidden", posing_hidden);
  checkWidths("blend_hidden", blend_hidden);
  if (v.reading() && posing_head == "bone_blend" && pose != "global_rotation_6d")
    throw InputError(v.origin(), "key '" + v.fullKey("posing_head") + "': bone_blend reads each joint's rotation from "
                                 "the pose and needs pose \"global_rotation_6d\", not \"" + pose + "\"");
  checkWidths("residual_hidden", residual_hidden);
  checkWidths("vertex_ode_hidden", vertex_ode_hidden);
  checkWidths("beta_predictor_hidden", beta_predictor_hidden);
}

}  // namespace trj
